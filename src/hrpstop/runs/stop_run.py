"""Closed-loop stop runs in MuJoCo: a session that can be snapshotted, and the stop run.

The closed loop itself is :class:`hrpstop.runs.session.Session` (re-exported here):
the robot's walking controller and simulator ticking together, on any scene
model (e.g. one with an obstacle), with snapshots so a sweep walks once and
starts every trial from the command tick.

:func:`stop_run` runs one stop: it ticks until the trigger fires, commands the
stop, and goes on until the robot rests (the ZMP reference at its rest point and
the measured CoM slower than :data:`REST_SPEED` for :data:`REST_HOLD`), falls, or
times out; :class:`StopMetrics` is what it measured.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hrpstop.control.walking import TickOutput
from hrpstop.robots.measurement import Measurement
from hrpstop.runs.session import Session, SessionSnapshot
from hrpstop.runs.walk import Trace
from hrpstop.stopping.controller import StopController, StopOutcome

__all__ = [
    "MAX_AFTER_END",
    "REST_HOLD",
    "REST_SPEED",
    "Session",
    "SessionSnapshot",
    "StopMetrics",
    "StopRun",
    "stop_run",
]

REST_SPEED = 0.01  # [m/s] measured CoM speed (horizontal) below which the robot is at rest
REST_HOLD = 0.2  # [s] it must stay below that this long after the reference came to rest
MAX_AFTER_END = 2.0  # [s] longest run after the reference came to rest

Trigger = Callable[["Session", TickOutput, Measurement], bool]
Hook = Callable[["Session", TickOutput, Measurement], str | None]


@dataclass(frozen=True)
class StopMetrics:
    """What a stop run measured, from the command on (SI units).

    Attributes:
        fell: The robot fell (waist low or tilted, or a non-sole geom on the floor).
        fall_reason: Why, if it fell.
        fall_time: When [s] (plan clock), if it fell.
        commanded: The stop command came (False if the trigger never fired).
        command_time: When [s] (plan clock).
        steps_after_command: Steps of the new plan that land after the command.
        com_travel_after_command: Measured CoM travel along the walking heading, from
            the command to the end of the run [m].
        time_to_rest: From the command until the measured CoM speed stays below
            :data:`REST_SPEED` [s].
        max_zmp_error: Largest |cart-table ZMP - modified reference| per axis [m].
        min_support_margin: Smallest signed distance of the measured ZMP inside the
            support polygon [m] (negative: outside).
        at_rest: The run ended at rest (not by a fall or a timeout).
        duration: Simulated time of the run after the command [s].
    """

    fell: bool
    fall_reason: str | None
    fall_time: float | None
    commanded: bool
    command_time: float | None
    steps_after_command: int
    com_travel_after_command: float
    time_to_rest: float
    max_zmp_error: float
    min_support_margin: float
    at_rest: bool
    duration: float


@dataclass
class StopRun:
    """A finished stop run: the outcome of the command, the metrics, the trace, the events."""

    outcome: StopOutcome | None
    metrics: StopMetrics
    trace: Trace
    events: list[tuple[float, str]] = field(default_factory=list)


def _log_stop(recorder: Any, out: StopOutcome) -> None:
    import rerun as rr

    rec = recorder.rec
    rec.set_time("sim_time", duration=out.time)
    rec.log("stop/command", rr.TextLog(out.event_text()))
    if out.s1 is not None and out.ts1 is not None:
        rec.log("stop/s1", rr.Scalars(out.s1))
        rec.log("stop/ts1", rr.Scalars(out.ts1))
    if out.landing is not None:
        rec.log(
            "world/stop/landing",
            rr.Points3D(
                [[out.landing.x, out.landing.y, 0.003]], colors=[[200, 0, 200]], radii=0.02
            ),
        )


def stop_run(
    session: Session,
    stopper: StopController,
    trigger: Trigger | None,
    *,
    timeout: float,
    recorder: Any = None,
    hooks: tuple[Hook, ...] = (),
    s1_request: float | None = None,
    record_trace: bool = True,
) -> StopRun:
    """Run until a stop is commanded and the robot rests (or falls, or ``timeout``).

    Args:
        session: The running session.
        stopper: The stop controller of the session's walking controller.
        trigger: Fires the command (checked after every tick); None commands at once.
        timeout: Latest plan-clock time [s] to wait for the trigger.
        recorder: A :class:`hrpstop.viz.recording.TrialRecorder`, or None.
        hooks: Called after every tick; a string they return is logged as an event.
        s1_request: Wished foothold of the command [m].
        record_trace: Keep the per-tick trace of the whole run (metrics need the
            ticks after the command only, which are always kept).
    """
    trace = Trace()
    events: list[tuple[float, str]] = []
    outcome: StopOutcome | None = None
    k_cmd = 0
    com_cmd = None
    rest_end = math.inf
    quiet_since = None
    prev_com = None
    fell, reason, fall_time = False, None, None

    def event(t: float, text: str) -> None:
        events.append((t, text))
        if recorder is not None:
            recorder.event(t, text)

    def command() -> None:
        nonlocal outcome, k_cmd, com_cmd, rest_end
        outcome = stopper.command(s1_request)
        k_cmd = len(trace.time)
        assert session.last_meas is not None
        com_cmd = session.last_meas.com_in_world.copy()
        rest_end = session.controller.generator.reference.end_time
        event(outcome.time, outcome.event_text())
        if recorder is not None:
            _log_stop(recorder, outcome)

    if trigger is None:
        command()
    while True:
        out, meas = session.tick()
        if record_trace or outcome is not None:
            trace.add(out, meas, session.sim.data.qpos)
        if recorder is not None:
            recorder.log_tick(
                out.time,
                session.sim.data,
                meas.zmp_in_world,
                out.pattern.zmp_ref_in_world,
                out.pattern.zmp_in_world,
                meas.com_in_world,
                out.com_target_in_world,
                meas.support_polygon_in_world,
                trace.feet_targets[-1] if trace.feet_targets else np.zeros((2, 4)),
            )
        for hook in hooks:
            text = hook(session, out, meas)
            if text:
                event(out.time, text)
        if meas.fell:
            fell, reason, fall_time = True, meas.fall_reason, out.time
            event(out.time, f"fall: {reason}")
            break
        if outcome is None:
            if trigger is not None and trigger(session, out, meas):
                command()
                prev_com = meas.com_in_world[:2].copy()
            elif out.time >= timeout:
                break
            continue
        com = meas.com_in_world[:2]
        speed = math.inf if prev_com is None else float(np.linalg.norm(com - prev_com)) / session.dt
        prev_com = com.copy()
        if out.time >= rest_end - 1e-9 and speed < REST_SPEED:
            quiet_since = out.time if quiet_since is None else quiet_since
            if out.time - quiet_since >= REST_HOLD - 1e-9:
                break
        else:
            quiet_since = None
        if out.time >= rest_end + MAX_AFTER_END:
            break
    metrics = _metrics(session, trace, outcome, k_cmd, com_cmd, fell, reason, fall_time)
    return StopRun(outcome, metrics, trace, events)


def _metrics(
    session: Session,
    trace: Trace,
    outcome: StopOutcome | None,
    k: int,
    com_cmd: np.ndarray | None,
    fell: bool,
    reason: str | None,
    fall_time: float | None,
) -> StopMetrics:
    nan = math.nan
    if outcome is None or com_cmd is None or len(trace.time) <= k:
        return StopMetrics(fell, reason, fall_time, outcome is not None,
                           None if outcome is None else outcome.time,
                           0, nan, nan, nan, nan, False, 0.0)  # fmt: skip
    arr = trace.arrays()
    after = slice(k, None)
    plan = outcome.plan
    if outcome.step_index is not None and 0 <= outcome.step_index < len(plan.steps):
        heading = plan.support_pose(outcome.step_index).yaw
    else:
        heading = 0.5 * (plan.left_start.yaw + plan.right_start.yaw)
    direction = np.array([math.cos(heading), math.sin(heading)])
    com = arr["com_measured"][after, :2]
    travel = float((com[-1] - com_cmd[:2]) @ direction)
    path = np.vstack([com_cmd[:2], com])
    speed = np.linalg.norm(np.diff(path, axis=0), axis=1) / session.dt
    moving = np.flatnonzero(speed > REST_SPEED)
    t = arr["time"][after]
    rest = float(t[moving[-1]] - outcome.time) if moving.size else 0.0
    err = np.abs(arr["zmp_cart"][after] - arr["zmp_ref"][after])
    margin = arr["support_margin"][after]
    steps_after = sum(1 for s in plan.steps if s.landing_time > outcome.time + 1e-9)
    ended = t[-1] - outcome.time
    at_rest = (not fell) and bool(moving.size == 0 or moving[-1] < len(t) - 1)
    return StopMetrics(
        fell=fell,
        fall_reason=reason,
        fall_time=fall_time,
        commanded=True,
        command_time=outcome.time,
        steps_after_command=steps_after,
        com_travel_after_command=travel,
        time_to_rest=rest,
        max_zmp_error=float(err.max()),
        min_support_margin=float(np.nanmin(margin)) if np.any(np.isfinite(margin)) else nan,
        at_rest=at_rest,
        duration=float(ended),
    )
