"""Benchmark of the whole-body IK: ``ik_solve_ms``, the median time of one solve.

The targets of a kinematic walk (pattern generator and swing feet, no physics)
are recorded once, then replayed tick by tick into one IK per solver variant.
The variants are interleaved tick by tick, so that load on the machine hits all
of them alike and their ratios are fair.
"""

from __future__ import annotations

import time

import numpy as np

VARIANTS = {
    "daqp": {"qp_backend": "daqp"},
    "proxsuite": {"qp_backend": "proxsuite"},
    "qpsolvers_daqp": {"qp_backend": "qpsolvers:daqp"},
    "qpsolvers_proxqp": {"qp_backend": "qpsolvers:proxqp"},
    "pinv": {"solver": "pinv"},
}


def solve_times(
    robot_name: str = "kairo", n_steps: int = 4, variants: dict | None = None
) -> dict[str, np.ndarray]:
    """Per-tick solve times [ns] of each IK variant on the same recorded targets."""
    from hrpstop.control.walking import WalkingController
    from hrpstop.control.wholebody import IkGains, WholeBodyIK
    from hrpstop.pattern.gait import straight_walk
    from hrpstop.robots import loading
    from hrpstop.robots.registry import get_robot
    from hrpstop.runs.walk import walk_params_for

    variants = VARIANTS if variants is None else variants
    robot = get_robot(robot_name)
    model = loading.pinocchio_model(robot)
    plan = straight_walk(walk_params_for(robot, n_steps))
    wc = WalkingController(robot, model, plan, WalkingConfigNoStab())
    targets = []
    solve = wc.ik.solve

    def record(t, dt):  # the controller's own targets, one per tick
        targets.append(t)
        return solve(t, dt)

    wc.ik.solve = record
    for _ in range(round(plan.end_time / wc.dt)):
        wc.tick()
    iks = {
        name: WholeBodyIK(robot, model, wc.initial_q, IkGains(**kw))
        for name, kw in variants.items()
    }
    times = {name: np.empty(len(targets)) for name in iks}
    for k, tgt in enumerate(targets):
        for name, ik in iks.items():
            t0 = time.perf_counter_ns()
            ik.solve(tgt, wc.dt)
            times[name][k] = time.perf_counter_ns() - t0
    return times


def WalkingConfigNoStab():
    """Walking config without the stabilizer (no measurement in a kinematic replay)."""
    from hrpstop.control.walking import WalkingConfig

    return WalkingConfig(stabilizer=False)


def run(quick: bool = False) -> dict[str, float]:
    """``ik_solve_ms`` (default solver, median) and the other variants' medians, same run."""
    times = solve_times(n_steps=2 if quick else 4)
    out = {"ik_solve_ms": float(np.median(times["daqp"])) / 1e6}
    for name, t in times.items():
        out[f"ik_solve_ms_{name}"] = float(np.median(t)) / 1e6
    return out
