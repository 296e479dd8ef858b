"""Benchmark of the whole-body IK: ``ik_solve_ms``, the median time of one solve.

The targets of a kinematic walk (pattern generator and swing feet, no physics)
are recorded once, then replayed tick by tick into one IK per solver variant.
The variants are interleaved tick by tick, so that load on the machine hits all
of them alike and their ratios are fair. Wall time and the process's CPU time are
both kept: on a shared machine the wall time also counts the time the process
waited for a core, the CPU time does not.
"""

from __future__ import annotations

import time

import numpy as np

VARIANTS = {
    "daqp": {"qp_backend": "daqp"},
    "daqp_L": {"qp_backend": "daqp", "free_angular_momentum": False},
    "proxsuite": {"qp_backend": "proxsuite"},
    "qpsolvers_daqp": {"qp_backend": "qpsolvers:daqp"},
    "qpsolvers_proxqp": {"qp_backend": "qpsolvers:proxqp"},
    "pinv": {"solver": "pinv"},
}


def solve_times(
    robot_name: str = "kairo", n_steps: int = 4, variants: dict | None = None
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Per-tick wall and CPU times [ns] of each IK variant on the same recorded targets."""
    from hrpstop.control.ik_interface import IkGains
    from hrpstop.control.walking import WalkingController
    from hrpstop.control.walking_config import WalkingConfig
    from hrpstop.control.wholebody import WholeBodyIK
    from hrpstop.pattern.gait import straight_walk
    from hrpstop.robots import loading
    from hrpstop.robots.registry import get_robot
    from hrpstop.runs.walk import walk_params_for

    variants = VARIANTS if variants is None else variants
    robot = get_robot(robot_name)
    model = loading.pinocchio_model(robot)
    plan = straight_walk(walk_params_for(robot, n_steps))
    # No stabilizer: a kinematic replay has no measurement to feed back.
    wc = WalkingController(robot, model, plan, WalkingConfig(stabilizer=False))
    targets = []
    solve = wc.ik.solve

    def record(t: object, dt: float) -> object:  # the controller's own targets, per tick
        targets.append(t)
        return solve(t, dt)

    wc.ik.solve = record
    for _ in range(round(plan.end_time / wc.dt)):
        wc.tick()
    iks = {
        name: WholeBodyIK(robot, model, wc.initial_q, IkGains(**kw))
        for name, kw in variants.items()
    }
    wall = {name: np.empty(len(targets)) for name in iks}
    cpu = {name: np.empty(len(targets)) for name in iks}
    for k, tgt in enumerate(targets):
        for name, ik in iks.items():
            c0, t0 = time.process_time_ns(), time.perf_counter_ns()
            ik.solve(tgt, wc.dt)
            wall[name][k] = time.perf_counter_ns() - t0
            cpu[name][k] = time.process_time_ns() - c0
    return wall, cpu


def run(quick: bool = False) -> dict[str, float]:
    """``ik_solve_ms`` (default solver, median wall time), its CPU time, and every variant's."""
    wall, cpu = solve_times(n_steps=2 if quick else 4)
    out = {
        "ik_solve_ms": float(np.median(wall["daqp"])) / 1e6,
        "ik_solve_cpu_ms": float(np.median(cpu["daqp"])) / 1e6,
    }
    for name in wall:
        out[f"ik_solve_ms_{name}"] = float(np.median(wall[name])) / 1e6
        out[f"ik_solve_cpu_ms_{name}"] = float(np.median(cpu[name])) / 1e6
    return out
