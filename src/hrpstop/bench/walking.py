"""Benchmarks of the closed loop: the control tick and the real-time factor in MuJoCo."""

from __future__ import annotations

import time

import numpy as np


def run(quick: bool = False) -> dict[str, float]:
    """``control_tick_ms`` (preview + swing + IK, median) and ``realtime_factor`` (full loop)."""
    from hrpstop.control.walking import WalkingController
    from hrpstop.pattern.gait import straight_walk
    from hrpstop.robots import loading
    from hrpstop.robots.registry import get_robot
    from hrpstop.runs.walk import walk_params_for
    from hrpstop.sim.simulator import Simulator

    robot = get_robot("kairo")
    plan = straight_walk(walk_params_for(robot, 2 if quick else 6))
    controller = WalkingController(robot, loading.pinocchio_model(robot), plan)
    sim = Simulator(robot, control_dt=controller.dt)
    sim.reset(controller.initial_q)
    n = round(plan.end_time / controller.dt)
    tick_ns = np.empty(n)
    wall = time.perf_counter()
    for k in range(n):
        t0 = time.perf_counter_ns()
        out = controller.tick()
        tick_ns[k] = time.perf_counter_ns() - t0
        sim.step(out.ik.joint_angles, out.ik.joint_velocities)
        controller.feedback(sim.measure())
    wall = time.perf_counter() - wall
    return {
        "control_tick_ms": float(np.median(tick_ns)) / 1e6,
        "realtime_factor": float(n * controller.dt / wall),
    }
