"""Stop injectors: when the stop command comes.

* By time: :func:`command_time` turns ``--at S`` (seconds on the plan clock) or
  ``--tc T --step n`` (phase clock of step n: [0, SS) its single support,
  [SS, SS + DS) the double support after it) into the command tick, and
  :class:`TimeTrigger` fires there.
* By event: :class:`RangeTrigger` fires when a MuJoCo rangefinder reads a range
  below a threshold (an obstacle ahead, see :mod:`hrpstop.stopping.obstacle`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from hrpstop.errors import ConfigError, PlanError, check_finite
from hrpstop.pattern.gait import FootstepPlan

__all__ = ["RangeTrigger", "TimeTrigger", "command_time"]


def command_time(
    plan: FootstepPlan,
    dt: float,
    tc: float | None = None,
    step: int | None = None,
    at: float | None = None,
) -> float:
    """Plan-clock time [s] of the command tick, from ``at`` or from (``tc``, ``step``).

    Args:
        plan: The plan being walked.
        dt: Control period [s]; the command comes on the first tick at or after the time.
        tc: Phase-clock time [s] of step ``step``: [0, SS + DS) where SS and DS are that
            step's single support and the double support after it.
        step: Step index for ``tc``; valid 0..len(plan.steps) - 2 (the last step has no
            double support after it).
        at: Seconds on the plan clock (exclusive with ``tc``), within the walk.

    Raises:
        ConfigError: Both or neither of ``tc`` and ``at``, or a time out of range.
        PlanError: A step index out of range.
    """
    if (tc is None) == (at is None):
        raise ConfigError(
            f"give exactly one of tc (phase clock of a step) and at (plan clock); got {tc=}, {at=}"
        )
    if at is not None:
        check_finite("at", at)
        first, last = plan.start_transfer_time, plan.steps[-1].landing_time if plan.steps else 0.0
        if not 0.0 <= at < last:
            raise ConfigError(
                f"at={at} s is outside the walk; valid: [0, {last:.6g}) s "
                f"(the ZMP starts moving at {first:.6g} s, the last step lands at {last:.6g} s)"
            )
        t = at
    else:
        assert tc is not None
        check_finite("tc", tc)
        n = len(plan.steps)
        i = 0 if step is None else step
        if not isinstance(i, int) or not 0 <= i < n - 1:
            raise PlanError(f"step={step!r}; valid: 0..{n - 2} for this {n}-step plan")
        s = plan.steps[i]
        ss = s.landing_time - s.liftoff_time
        cycle = plan.steps[i + 1].liftoff_time - s.liftoff_time
        if not 0.0 <= tc < cycle - 1e-9:
            raise ConfigError(
                f"tc={tc} s is outside step {i}'s phase clock; valid: [0, {cycle:.6g}) s "
                f"([0, {ss:.6g}) single support, [{ss:.6g}, {cycle:.6g}) double support)"
            )
        t = plan.time_at(i, tc)
    k = math.ceil(t / dt - 1e-6)
    return k * dt


@dataclass(frozen=True)
class TimeTrigger:
    """Fires on the first tick at or after ``time`` [s] (plan clock)."""

    time: float  # [s]

    def __call__(self, session: Any, out: Any, meas: Any) -> bool:
        """Whether the command comes at this tick."""
        return out.time + 1e-9 >= self.time


@dataclass
class RangeTrigger:
    """Fires when the rangefinder ``sensor`` reads a range below ``threshold``.

    A reading of -1 (nothing within the sensor's cutoff) never fires.

    Attributes:
        sensor: MuJoCo sensor name of the rangefinder.
        threshold: Range below which the stop is commanded [m].
        last_range: The latest reading [m] (-1: nothing seen).
    """

    sensor: str
    threshold: float  # [m]
    last_range: float = -1.0  # [m]
    fired_range: float | None = None  # [m] the reading that fired

    def __post_init__(self) -> None:
        check_finite("range threshold", self.threshold)
        if self.threshold <= 0:
            raise ConfigError(f"range threshold={self.threshold} m must be > 0")

    def __call__(self, session: Any, out: Any, meas: Any) -> bool:
        """Whether the measured range dropped below the threshold at this tick."""
        sim = session.sim
        adr = sim.model.sensor(self.sensor).adr[0]
        self.last_range = float(sim.data.sensordata[adr])
        if 0.0 <= self.last_range < self.threshold:
            self.fired_range = self.last_range
            return True
        return False
