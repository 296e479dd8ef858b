"""Benchmarks of the closed loop: the control tick and the real-time factor in MuJoCo.

The control tick is everything the controller does in one 5 ms period: the feedback
step (``WalkingController.feedback``: state estimation, contact detection, the
stabilizer) on the latest measurement, then ``WalkingController.tick`` (pattern
generator, momentum feed-forward, swing feet, landing, the whole-body IK). Both parts
are also reported alone; the simulator's step and measurement are not part of it.
"""

from __future__ import annotations

import time

import numpy as np


def run(quick: bool = False) -> dict[str, float]:
    """``control_tick_ms`` (feedback + tick, median), its parts, and ``realtime_factor``."""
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
    tick_ns = np.empty(n)  # WalkingController.tick
    feedback_ns = np.empty(n)  # WalkingController.feedback
    sim_ns = np.empty(n)  # Simulator.step + Simulator.measure
    clock = time.perf_counter_ns
    wall = time.perf_counter()
    for k in range(n):
        t0 = clock()
        out = controller.tick()
        t1 = clock()
        sim.step(out.ik.joint_angles, out.ik.joint_velocities)
        meas = sim.measure()
        t2 = clock()
        controller.feedback(meas)
        t3 = clock()
        tick_ns[k], sim_ns[k], feedback_ns[k] = t1 - t0, t2 - t1, t3 - t2
    wall = time.perf_counter() - wall
    cycle_ns = tick_ns + feedback_ns  # feedback k-1 and tick k: one controller period each
    return {
        "control_tick_ms": float(np.median(cycle_ns)) / 1e6,
        "control_tick_ms_tick_only": float(np.median(tick_ns)) / 1e6,
        "control_tick_ms_feedback_only": float(np.median(feedback_ns)) / 1e6,
        "sim_step_and_measure_ms": float(np.median(sim_ns)) / 1e6,
        "realtime_factor": float(n * controller.dt / wall),
    }
