"""The one result record of a stop trial, and its flat row."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from hrpstop.runs.stop_run import MAX_AFTER_END, StopMetrics
from hrpstop.sim.disturbances import DisturbanceState
from hrpstop.stopping.controller import StopOutcome

__all__ = ["BALANCE_KEYS", "TrialResult"]

#: The balance judge's figures a row carries (``min_support_margin`` replaces the
#: simulator-polygon margin of :class:`StopMetrics`: it is against the hull of the soles
#: bearing load).
BALANCE_KEYS = (
    "min_support_margin",
    "edge_time",
    "max_foot_tilt",
    "max_slip",
    "zmp_error_rms",
    "touchdown_error",
    # the landings behind touchdown_error (runs/landings.py): per landing actual − planned
    # [s] in the plan's order, how many, missed, bounces, in-air F/T spikes
    "touchdown_errors",
    "touchdowns",
    "missed_touchdowns",
    "touchdown_bounces",
    "airborne_touchdown_spikes",
    "com_estimation_error_rms",
    "angular_momentum_rms",
    "max_foot_task_residual",
    "swing_yield_time",
    "ik_limited_ticks",
)


@dataclass(frozen=True)
class TrialResult:
    """The report of one stop trial (seconds, metres).

    Attributes:
        robot: Robot name.
        method: Stop method.
        tc: Phase-clock time of the command [s] (None outside steps).
        step: Step whose phase clock ran at the command.
        command_time: Command tick on the plan clock [s] (None: never commanded).
        phase: Gait phase at the command (``single``, ``double``, ``transfer``, ``rest``).
        s1: Step length after the command [m] (None when no step was modified).
        ts1: Its landing time on the phase clock [s] (None when no step was modified).
        rule: The decision rule (see :class:`hrpstop.stopping.controller.StopOutcome`).
        landing_soon: The landing-soon rule kept the original step.
        speed_ratio: Joint-speed ratio of the method's swing re-plan.
        method_s1: The method's own choice of s1 before the landing-soon rule [m].
        method_ts1: Its T_s1 [s].
        metrics: What the run measured (fall, travel, rest, ZMP error, margin).
        decision: Method-specific decision details (t_f, interval, ...).
        obstacle: Obstacle facts (clearance, touched), when there was one.
        rrd: Recording path, if one was written.
        disturbance: The trial's disturbance parameters
            (:meth:`hrpstop.sim.disturbances.Disturbance.to_dict`), None when undisturbed.
        push_applied: Impulse actually applied at the waist [N s] (less than asked
            when the run ended first).
        ending: The stop ending that followed the modified step (``close``, ``direct``).
        balance: The balance judge's summary of the run
            (:meth:`hrpstop.runs.judge.BalanceJudge.summary`).
    """

    robot: str
    method: str
    tc: float | None
    step: int | None
    command_time: float | None
    phase: str | None
    s1: float | None
    ts1: float | None
    rule: str | None
    landing_soon: bool
    speed_ratio: float | None
    method_s1: float | None
    method_ts1: float | None
    metrics: StopMetrics
    decision: dict[str, Any] = field(default_factory=dict)
    obstacle: dict[str, Any] | None = None
    rrd: str | None = None
    disturbance: dict[str, Any] | None = None
    push_applied: float | None = None
    ending: str | None = None
    balance: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def of(
        cls,
        robot: str,
        method: str,
        outcome: StopOutcome | None,
        metrics: StopMetrics,
        *,
        ending: str | None = None,
        balance: dict[str, Any] | None = None,
        disturbance: DisturbanceState | None = None,
        obstacle: dict[str, Any] | None = None,
        rrd: str | None = None,
    ) -> TrialResult:
        """The record of a run whose command had ``outcome`` and which measured ``metrics``."""
        o = outcome
        choice = None if o is None else o.choice
        finite = choice is not None and math.isfinite(choice.s1)
        return cls(
            robot=robot,
            method=method,
            tc=None if o is None or o.tc is None else round(o.tc, 9),
            step=None if o is None else o.step_index,
            command_time=None if o is None else round(o.time, 9),
            phase=None if o is None else o.phase,
            s1=None if o is None else o.s1,
            ts1=None if o is None else o.ts1,
            rule=None if o is None else o.rule,
            landing_soon=bool(o is not None and o.landing_soon),
            speed_ratio=None if o is None else o.speed_ratio,
            method_s1=choice.s1 if finite else None,
            method_ts1=choice.ts1 if finite else None,
            metrics=metrics,
            decision={} if o is None else dict(o.details),
            obstacle=obstacle,
            rrd=rrd,
            disturbance=None if disturbance is None else disturbance.d.to_dict(),
            push_applied=None if disturbance is None else float(disturbance.pushed),
            ending=ending,
            balance={} if balance is None else dict(balance),
        )

    def to_row(self) -> dict[str, Any]:
        """The one flat record (the metrics at the top level) every output takes its keys from.

        ``hrpstop stop --json`` prints it whole; sweep rows, Monte Carlo lines and
        experiment data select their columns from it.
        """
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out.pop("metrics")
        out.pop("balance")
        out["decision_rule"] = self.rule
        out.update(dataclasses.asdict(self.metrics))
        out.update({k: v for k, v in self.balance.items() if k in BALANCE_KEYS})
        out["failed"], out["failure_reason"] = self.failure()
        return out

    def failure(self) -> tuple[bool, str | None]:
        """Whether the trial failed, and why (the balance judge's rule, or no rest in time).

        A stop run ends at rest or :data:`~hrpstop.runs.stop_run.MAX_AFTER_END` (the
        rule's rest delay) after its reference ends; one that was not at rest then
        has failed.
        """
        reasons = []
        if self.balance.get("failure_reason"):
            reasons.append(self.balance["failure_reason"])
        elif self.metrics.fell:
            reasons.append(f"fall: {self.metrics.fall_reason}")
        m = self.metrics
        if m.commanded and not m.fell and not m.at_rest:
            reasons.append(f"not at rest {MAX_AFTER_END:g} s after the reference ended")
        return bool(reasons), "; ".join(reasons) or None
