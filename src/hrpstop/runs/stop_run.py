"""The stop run: tick until the trigger fires, command the stop, go on until the robot rests.

:class:`StopCommander` is the :class:`~hrpstop.runs.loop.Observer` that does it
on the one closed loop: it commands the stop when its trigger fires (at once
without a trigger), starts the disturbance's push clock at the command, and ends
the run when the robot rests (the ZMP reference at its rest point and the
measured CoM slower than :data:`REST_SPEED` for :data:`REST_HOLD`), or after
:data:`MAX_AFTER_END`, or when no command came by ``timeout``.
:func:`run_stop` puts it on a loop with a trace and a fall judge;
:class:`StopMetrics` is what it measured.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from hrpstop.control.walking import TickOutput
from hrpstop.robots.measurement import Measurement
from hrpstop.runs.judge import BalanceJudge, FailureRules
from hrpstop.runs.loop import FallJudge, Loop, Observer
from hrpstop.runs.momentum import MomentumObserver
from hrpstop.runs.session import Session
from hrpstop.runs.trace import Trace, TraceObserver
from hrpstop.stopping.controller import StopController, StopOutcome

__all__ = [
    "MAX_AFTER_END",
    "REST_HOLD",
    "REST_SPEED",
    "StopCommander",
    "StopMetrics",
    "StopRun",
    "run_stop",
]

REST_SPEED = 0.01  # [m/s] measured CoM speed (horizontal) below which the robot is at rest
REST_HOLD = 0.2  # [s] it must stay below that this long after the reference came to rest
# [s] longest run after the reference came to rest: the failure rule's rest delay (a
# robot not at rest by then has failed).
MAX_AFTER_END = FailureRules().rest_delay

Trigger = Callable[[Session, TickOutput, Measurement], bool]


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
        steps_moved: Moves of a step by the push recovery (``WalkingConfig.step_adjustment``)
            from the command on: the stop's steps are then not all the method's.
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
    steps_moved: int = 0


@dataclass
class StopRun:
    """A finished stop run: the outcome of the command, the metrics, the trace, the events."""

    outcome: StopOutcome | None
    metrics: StopMetrics
    trace: Trace
    events: list[tuple[float, str]] = field(default_factory=list)
    balance: dict = field(default_factory=dict)  # BalanceJudge.summary() of the run


class StopCommander(Observer):
    """Commands the stop when ``trigger`` fires (None: before the first tick) and ends the run.

    Args:
        stopper: The stop controller of the session's walking controller.
        trigger: Fires the command (checked after every tick).
        timeout: Latest plan-clock time [s] to wait for the trigger.
        s1_request: Wished foothold of the command [m].
    """

    def __init__(
        self,
        stopper: StopController,
        trigger: Trigger | None,
        timeout: float,
        s1_request: float | None = None,
    ) -> None:
        self.stopper, self.trigger, self.timeout = stopper, trigger, timeout
        self.s1_request = s1_request
        self.outcome: StopOutcome | None = None
        self.com_at_command: np.ndarray | None = None
        self._rest_end = math.inf
        self._quiet_since: float | None = None
        self._prev_com: np.ndarray | None = None

    def _command(self, loop: Loop) -> None:
        session = loop.session
        self.outcome = outcome = self.stopper.command(self.s1_request)
        if session.disturbance is not None:
            session.disturbance.reference_time = session.time  # the push counts from here
        assert session.last_meas is not None
        self.com_at_command = session.last_meas.com_in_world.copy()
        self._rest_end = session.controller.generator.reference.end_time
        loop.event(outcome.time, outcome.event_text())
        loop.command(outcome)

    def on_start(self, loop: Loop) -> None:
        """Command at once when there is no trigger."""
        if self.trigger is None:
            self._command(loop)

    def on_tick(self, loop: Loop, out: TickOutput, meas: Measurement) -> None:
        """Fire the trigger, or watch for rest."""
        if self.outcome is None:
            if self.trigger is not None and self.trigger(loop.session, out, meas):
                self._command(loop)
                self._prev_com = meas.com_in_world[:2].copy()
            elif out.time >= self.timeout:
                loop.end("timeout")
            return
        com = meas.com_in_world[:2]
        prev = self._prev_com
        speed = math.inf if prev is None else float(np.linalg.norm(com - prev)) / loop.session.dt
        self._prev_com = com.copy()
        if out.time >= self._rest_end - 1e-9 and speed < REST_SPEED:
            self._quiet_since = out.time if self._quiet_since is None else self._quiet_since
            if out.time - self._quiet_since >= REST_HOLD - 1e-9:
                loop.end("rest")
                return
        else:
            self._quiet_since = None
        if out.time >= self._rest_end + MAX_AFTER_END:
            loop.end("timeout")


def run_stop(
    session: Session,
    stopper: StopController,
    trigger: Trigger | None,
    *,
    timeout: float,
    observers: Sequence[Observer] = (),
    s1_request: float | None = None,
    record_trace: bool = True,
) -> StopRun:
    """Run until a stop is commanded and the robot rests (or falls, or ``timeout``).

    Args:
        session: The running session.
        stopper: The stop controller of the session's walking controller.
        trigger: Fires the command (checked after every tick); None commands at once.
        timeout: Latest plan-clock time [s] to wait for the trigger.
        observers: More observers (a recorder, hooks), called after the trace and
            before the balance judge, the fall judge and the commander.

    The balance judge (:class:`hrpstop.runs.judge.BalanceJudge`) sees the whole run,
    from its first tick (a trial from standing: the walk too; a sweep's trial: from
    the command).
        s1_request: Wished foothold of the command [m].
        record_trace: Keep the per-tick trace of the whole run (metrics need the
            ticks after the command only, which are always kept).
    """
    tracer = TraceObserver(record=record_trace)
    balance = BalanceJudge()
    momentum = MomentumObserver()
    judge = FallJudge()
    commander = StopCommander(stopper, trigger, timeout, s1_request)
    loop = Loop(session, [tracer, *observers, momentum, balance, judge, commander]).run()
    metrics = _metrics(
        session,
        tracer.trace,
        commander.outcome,
        tracer.command_index or 0,
        commander.com_at_command,
        judge.fell,
        judge.reason,
        judge.time,
    )
    judged = {**balance.summary(), **momentum.summary()}
    return StopRun(commander.outcome, metrics, tracer.trace, list(loop.events), judged)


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
        steps_moved=_steps_moved(session, outcome.time),
    )


def _steps_moved(session: Session, command_time: float) -> int:
    """The push recovery's moves of a step at or after ``command_time`` [s]."""
    adjuster = session.controller.step_adjustment
    moves = [] if adjuster is None else adjuster.adjustments
    return sum(1 for a in moves if a.time >= command_time - 1e-9)
