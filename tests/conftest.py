"""Test session set-up: offscreen MuJoCo rendering when there is no display."""

import os

if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")  # read by mujoco at import, so set it first


def stop_row(
    tc=None,
    *,
    step=4,
    method="map3d",
    n_steps=8,
    at=None,
    obstacle=None,
    disturbance=None,
    rrd=None,
    ending=None,
    s1=None,
    map_path=None,
):
    """One stop trial through the trial builder; its flat record (what ``hrpstop stop`` prints)."""
    from hrpstop.runs.spec import StopTrigger, TrialSpec
    from hrpstop.runs.trial import run_trial

    spec = TrialSpec(
        n_steps=n_steps,
        method=method,
        trigger=StopTrigger(tc=tc, step=step, at=at, obstacle=obstacle),
        disturbance=disturbance,
        s1_request=s1,
        ending=ending,
        map_path=map_path,
    )
    observers = []
    if rrd is not None:
        from hrpstop.viz.rerun_observer import RerunObserver

        observers.append(RerunObserver(rrd))
    return run_trial(spec, observers).result.to_row()
