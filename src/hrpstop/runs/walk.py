"""Walks without a stop: a plan walked in MuJoCo on the one closed loop.

:func:`run_plan` walks any plan (optionally disturbed, with observers such as a
Rerun recorder) and reports what the simulated sensors saw; :func:`run_walk` is
a straight walk from standing to standing at the robot's suggested gait.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from hrpstop.control.hip_strategy import summary_of as hip_strategy_summary
from hrpstop.control.step_adjustment import summary_of as step_adjustment_summary
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.pattern.gait import FootstepPlan, WalkParams
from hrpstop.provenance import provenance
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.loading import robot_digest
from hrpstop.runs.judge import BalanceJudge, FailureRules
from hrpstop.runs.loop import FallJudge, Loop, Observer
from hrpstop.runs.momentum import MomentumObserver
from hrpstop.runs.session import Session
from hrpstop.runs.spec import TrialSpec
from hrpstop.runs.trace import Trace, TraceObserver
from hrpstop.sim.disturbances import Disturbance

__all__ = ["REST_AFTER", "run_plan", "run_walk", "walk_params_for"]

# [s] simulated after the plan ends: the failure rule's rest check is due then.
REST_AFTER = FailureRules().rest_delay + 0.01


def walk_params_for(
    robot: str | RobotDescription | None, n_steps: int, step_width: float | None = None
) -> WalkParams:
    """The robot's suggested gait as :class:`WalkParams` for ``n_steps`` steps."""
    return TrialSpec(robot, n_steps, step_width, method=None).walk


def run_plan(
    robot: RobotDescription,
    plan: FootstepPlan,
    config: WalkingConfig | None = None,
    duration: float | None = None,
    observers: Sequence[Observer] = (),
    disturbance: Disturbance | None = None,
    push_reference_time: float = 0.0,
) -> tuple[dict[str, Any], Trace]:
    """Walk ``plan`` in MuJoCo; return a summary and the per-tick trace.

    Args:
        robot: The robot.
        plan: The plan (its clock starts after a short settle under servo control).
        config: Walking-controller parameters.
        duration: Simulated time after the settle [s]; default until the plan's end
            plus :data:`REST_AFTER`.
        observers: Watch the run (e.g. :class:`hrpstop.viz.rerun_observer.RerunObserver`).
        disturbance: Pushes, model error, sensor noise/delay and floor changes. The
            controller sees the noisy, delayed measurement; the summary and the
            trace report the true one.
        push_reference_time: Plan time [s] the push timing counts from.
    """
    session = Session(
        robot, plan, config, disturbance=disturbance, push_reference_time=push_reference_time
    )
    controller = session.controller
    digest = robot_digest(robot)  # before the run, as the source digest is taken at import
    duration = (plan.end_time + REST_AFTER) if duration is None else duration
    tracer, balance, judge = TraceObserver(), BalanceJudge(), FallJudge()
    momentum = MomentumObserver()
    wall = time.perf_counter()
    loop = Loop(session, [tracer, *observers, momentum, balance, judge])
    loop.run(max_ticks=round(duration / controller.dt))
    wall = time.perf_counter() - wall
    trace = tracer.trace
    arr = trace.arrays()
    zmp_err = np.linalg.norm(arr["zmp_measured"] - arr["zmp_ref"], axis=1)
    start = plan.feet_before_step(0)
    start_mid = 0.5 * (start["left"].xy + start["right"].xy)
    summary = {
        "robot": robot.name,
        "robot_digest": digest,
        "fell": judge.fell,
        "fall_reason": judge.reason,
        "fall_time": judge.time,
        "distance": float(arr["com_measured"][-1, 0] - start_mid[0]),
        "max_zmp_tracking_error": float(np.nanmax(zmp_err)),
        "min_support_margin": float(np.nanmin(arr["support_margin"])),
        "simulated_time": float(len(trace.time) * controller.dt),
        "realtime_factor": float(len(trace.time) * controller.dt / wall),
        "stabilizer": controller.stabilizer is not None,
        "ramp_feedforward": controller.config.ramp_feedforward,
        "deflection": controller.config.deflection_mode,
        **step_adjustment_summary(controller.step_adjustment),
        **hip_strategy_summary(controller.hip),
        "disturbance": None if disturbance is None else disturbance.to_dict(),
        "com_height": controller.com_height,
        "provenance": provenance(),
    }
    judged = balance.summary()
    judged.pop("failure_rules")
    summary.update(judged)  # min_support_margin: against the hull of the loaded soles
    summary.update(momentum.summary())
    return summary, trace


def run_walk(
    robot: str | RobotDescription | None = None,
    n_steps: int = 10,
    config: WalkingConfig | None = None,
    step_width: float | None = None,
    observers: Sequence[Observer] = (),
    disturbance: Disturbance | None = None,
) -> tuple[dict[str, Any], Trace]:
    """A straight walk of ``n_steps`` at the robot's suggested gait, standing to standing.

    A ``disturbance``'s push is timed from the plan's start (its clock, after the settle).
    """
    spec = TrialSpec(
        robot,
        n_steps,
        step_width,
        method=None,
        controller=WalkingConfig() if config is None else config,
    )
    summary, trace = run_plan(
        spec.robot_description, spec.plan, spec.controller, None, observers, disturbance
    )
    summary["steps"] = n_steps
    summary["step_length"] = spec.walk.step_length
    return summary, trace
