"""Closed-loop runs in MuJoCo: a plan walked by :class:`hrpstop.runs.session.Session`.

:func:`run_plan` walks a plan (optionally disturbed, recorded, with a per-tick
hook) and reports what the simulated sensors saw; :func:`run_walk` is a straight
walk from standing to standing at the robot's suggested gait.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hrpstop.control.walking import TickOutput, WalkingConfig, WalkingController
from hrpstop.pattern.gait import FootstepPlan, WalkParams, straight_walk
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.measurement import Measurement
from hrpstop.runs.session import Session
from hrpstop.sim.disturbances import Disturbance

__all__ = ["Trace", "run_plan", "run_walk", "walk_params_for"]

REST_AFTER = 1.5  # [s] simulated after the plan ends, to see the robot at rest


@dataclass
class Trace:
    """Per-tick record of a run (lists of arrays, stacked on demand)."""

    time: list[float] = field(default_factory=list)
    zmp_ref: list[np.ndarray] = field(default_factory=list)
    zmp_cart: list[np.ndarray] = field(default_factory=list)
    zmp_measured: list[np.ndarray] = field(default_factory=list)
    com_ref: list[np.ndarray] = field(default_factory=list)
    com_measured: list[np.ndarray] = field(default_factory=list)
    support_margin: list[float] = field(default_factory=list)
    polygons: list[np.ndarray] = field(default_factory=list)
    feet_targets: list[np.ndarray] = field(default_factory=list)  # (2, 4) per tick
    qpos: list[np.ndarray] = field(default_factory=list)
    events: list[tuple[float, str]] = field(default_factory=list)  # (time [s], text)
    limited_ticks: int = 0

    def add(self, out: TickOutput, meas: Measurement, qpos: np.ndarray) -> None:
        """Record one tick."""
        self.time.append(out.time)
        self.zmp_ref.append(out.pattern.zmp_ref_in_world)
        self.zmp_cart.append(out.pattern.zmp_in_world)
        self.zmp_measured.append(meas.zmp_in_world)
        self.com_ref.append(out.com_target_in_world)
        self.com_measured.append(meas.com_in_world)
        self.support_margin.append(meas.support_margin)
        self.polygons.append(meas.support_polygon_in_world)
        self.feet_targets.append(np.stack([out.feet[s].pose_xyz_yaw for s in ("left", "right")]))
        self.qpos.append(qpos.copy())
        self.limited_ticks += bool(out.ik.limited_joints)

    def arrays(self) -> dict[str, np.ndarray]:
        """The per-tick series as arrays."""
        keys = (
            "time",
            "zmp_ref",
            "zmp_cart",
            "zmp_measured",
            "com_ref",
            "com_measured",
            "support_margin",
            "feet_targets",
            "qpos",
        )
        return {k: np.asarray(getattr(self, k)) for k in keys}


def walk_params_for(
    robot: RobotDescription, n_steps: int, step_width: float | None = None
) -> WalkParams:
    """The robot's suggested gait as :class:`WalkParams` for ``n_steps`` steps."""
    g = robot.gait
    return WalkParams(
        step_length=g.step_length,
        step_width=g.step_width if step_width is None else step_width,
        single_support=g.single_support,
        double_support=g.double_support,
        n_steps=n_steps,
    )


def run_plan(
    robot: RobotDescription,
    plan: FootstepPlan,
    config: WalkingConfig | None = None,
    on_tick: Callable[[WalkingController, TickOutput, Measurement], str | None] | None = None,
    duration: float | None = None,
    rrd_path: str | None = None,
    disturbance: Disturbance | None = None,
    push_reference_time: float = 0.0,
) -> tuple[dict[str, Any], Trace]:
    """Walk ``plan`` in MuJoCo; return a summary and the per-tick trace.

    Args:
        robot: The robot.
        plan: The plan (its clock starts after a short settle under servo control).
        config: Walking-controller parameters.
        on_tick: Called after every tick (e.g. to inject a stop command); a string it
            returns is recorded as an event (``trace.events`` and the Rerun ``events`` log).
        duration: Simulated time after the settle [s]; default until the plan's end
            plus :data:`REST_AFTER`.
        rrd_path: Write a Rerun recording of the run there.
        disturbance: Pushes, model error, sensor noise/delay and floor changes. The
            controller sees the noisy, delayed measurement; the summary and the
            trace report the true one.
        push_reference_time: Plan time [s] the push timing counts from (e.g. the
            stop command).
    """
    session = Session(
        robot, plan, config, disturbance=disturbance, push_reference_time=push_reference_time
    )
    controller = session.controller
    trace = Trace()
    duration = (plan.end_time + REST_AFTER) if duration is None else duration
    n_ticks = round(duration / controller.dt)
    fell, reason, fall_time = False, None, None
    recorder = None
    if rrd_path is not None:
        from hrpstop.viz.recording import TrialRecorder

        recorder = TrialRecorder(rrd_path, session.sim.model)
    wall = time.perf_counter()
    try:
        for _ in range(n_ticks):
            out, meas = session.tick()
            trace.add(out, meas, session.sim.data.qpos)
            if recorder is not None:
                recorder.log_tick(
                    out.time, session.sim.data, meas.zmp_in_world,
                    out.pattern.zmp_ref_in_world, out.pattern.zmp_in_world, meas.com_in_world,
                    out.com_target_in_world, meas.support_polygon_in_world,
                    trace.feet_targets[-1],
                )
            if on_tick is not None:
                event = on_tick(controller, out, meas)
                if event:
                    trace.events.append((out.time, event))
                    if recorder is not None:
                        recorder.event(out.time, event)
            if meas.fell:
                fell, reason, fall_time = True, meas.fall_reason, out.time
                if recorder is not None:
                    recorder.event(out.time, f"fall: {reason}")
                break
    except BaseException:
        if recorder is not None:
            recorder.abort()
        raise
    wall = time.perf_counter() - wall
    if recorder is not None:
        recorder.close()
    arr = trace.arrays()
    zmp_err = np.linalg.norm(arr["zmp_measured"] - arr["zmp_ref"], axis=1)
    start = plan.feet_before_step(0)
    start_mid = 0.5 * (start["left"].xy + start["right"].xy)
    summary = {
        "robot": robot.name,
        "fell": fell,
        "fall_reason": reason,
        "fall_time": fall_time,
        "distance": float(arr["com_measured"][-1, 0] - start_mid[0]),
        "max_zmp_tracking_error": float(np.nanmax(zmp_err)),
        "min_support_margin": float(np.nanmin(arr["support_margin"])),
        "simulated_time": float(len(trace.time) * controller.dt),
        "realtime_factor": float(len(trace.time) * controller.dt / wall),
        "ik_limited_ticks": trace.limited_ticks,
        "stabilizer": controller.stabilizer is not None,
        "disturbance": None if disturbance is None else disturbance.to_dict(),
        "com_height": controller.com_height,
    }
    return summary, trace


def run_walk(
    robot_name: str | None = None,
    n_steps: int = 10,
    config: WalkingConfig | None = None,
    step_width: float | None = None,
    rrd_path: str | None = None,
) -> tuple[dict[str, Any], Trace]:
    """A straight walk of ``n_steps`` at the robot's suggested gait, standing to standing."""
    from hrpstop.robots.registry import get_robot

    robot = get_robot(robot_name)
    plan = straight_walk(walk_params_for(robot, n_steps, step_width))
    summary, trace = run_plan(robot, plan, config, rrd_path=rrd_path)
    summary["steps"] = n_steps
    summary["rrd"] = rrd_path
    summary["step_length"] = robot.gait.step_length
    return summary, trace
