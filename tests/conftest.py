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


def standing_ik(robot, model, gains=None, dt=0.005):
    """A whole-body IK converged to standing on its current feet, and those targets."""
    import numpy as np

    from hrpstop.control.ik_interface import FootTarget, WholeBodyTargets
    from hrpstop.control.walking_config import half_sitting_configuration
    from hrpstop.control.wholebody import WholeBodyIK

    ik = WholeBodyIK(robot, model, half_sitting_configuration(robot, model), gains)
    ik.update()
    feet = {}
    for side in ("left", "right"):
        pose = ik.foot_pose(side)
        yaw = float(np.arctan2(pose.rotation[1, 0], pose.rotation[0, 0]))
        feet[side] = FootTarget(np.array([*pose.translation[:2], 0.0, yaw]), np.zeros(4))
    mid = 0.5 * (feet["left"].pose_xyz_yaw[:2] + feet["right"].pose_xyz_yaw[:2])
    targets = WholeBodyTargets(np.array([*mid, ik.com()[2]]), np.zeros(3), feet)
    ik.converge(targets, dt, 200)
    return ik, targets
