"""Benchmarks of the stop trials: one trial from a snapshot, and sweep throughput."""

from __future__ import annotations

import time


def run(quick: bool = False) -> dict[str, float]:
    """Stop-trial time and sweep throughput, measured in one run.

    ``stop_trial_s``: median wall time of one map3d trial from a command-tick
    snapshot; ``sweep_trials_per_s``: a small four-method sweep on two workers.
    """
    import numpy as np

    from hrpstop.runs.spec import TrialSpec
    from hrpstop.runs.stop_run import MAX_AFTER_END, run_stop
    from hrpstop.runs.sweep import SweepConfig, run_sweep
    from hrpstop.runs.trial import build_trial
    from hrpstop.stopping.injector import command_time

    trial = build_trial(TrialSpec(robot="kairo", n_steps=8, method="map3d"))
    session, plan = trial.session, trial.plan
    session.advance_to(command_time(plan, session.dt, tc=0.3, step=4))
    snap = session.snapshot()
    times = []
    for _ in range(1 if quick else 3):
        session.restore(snap)
        t0 = time.perf_counter()
        run_ = run_stop(
            session, trial.stopper(), None, timeout=plan.end_time + MAX_AFTER_END,
            record_trace=False,
        )  # fmt: skip
        times.append(time.perf_counter() - t0)
    sim_s = run_.metrics.duration
    ticks = tuple(range(0, 360, 60 if quick else 20))
    t0 = time.perf_counter()
    sweep = run_sweep(SweepConfig(ticks=ticks, chunk=3), progress=False)
    wall = time.perf_counter() - t0
    return {
        "stop_trial_s": float(np.median(times)),
        "stop_trial_realtime_factor": float(sim_s / np.median(times)),
        "sweep_trials_per_s": len(sweep["rows"]) / wall,
        "sweep_simulated_trials_per_s": sweep["summary"]["trials_simulated"] / wall,
    }
