"""The balance judge's landings: touchdowns from the F/T force, checked against MuJoCo's contacts.

:class:`LandingLog` detects each foot's touchdowns with the controller's own hysteresis
(:class:`~hrpstop.control.contact.ContactHysteresis`, at the judge's thresholds). A
touchdown counts only while MuJoCo has a contact between that foot and the environment (any
geom not of the robot: the floor, a platform, an obstacle); an F/T reading without one is
the swinging foot's own inertia, counted as an airborne spike. It then dates each landing
of the plan against its planned time.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from hrpstop.control.contact import ContactHysteresis
from hrpstop.sim.environment import environment_geoms, foot_of_geom

if TYPE_CHECKING:
    from hrpstop.runs.judge import FailureRules

__all__ = ["SIDES", "LandingLog", "planned_step"]

SIDES = ("left", "right")


class LandingLog:
    """Touchdowns of one judged run, dated against the plan's landings.

    Args:
        model: The simulated MuJoCo model.
        robot: The robot description (its feet's body names).
        rules: The judge's thresholds (``touchdown_on``, ``touchdown_off`` [1] of the
            weight, ``min_flight`` [s], ``touchdown_contact``).
        plan: The footstep plan when judging starts.
        t0: Plan time when judging starts [s].
        normal_force: Each foot's F/T vertical force then (2,) [N], or None.
    """

    def __init__(
        self,
        model: Any,
        robot: Any,
        rules: FailureRules,
        plan: Any,
        t0: float,
        normal_force: np.ndarray | None,
    ) -> None:
        self.rules = rules
        feet = [model.body(f.foot_body).id for f in robot.feet]
        self._foot_of_geom = foot_of_geom(model, feet)
        self._environment_geom = environment_geoms(model, feet[0])
        weight = float(robot.mass) * float(np.linalg.norm(model.opt.gravity))
        self.contact = ContactHysteresis(rules.touchdown_on * weight, rules.touchdown_off * weight)
        self.contact.reset(normal_force)
        self.touchdowns: list[tuple[str, float, float]] = []  # (side, actual, planned) [s]
        self.bounces = 0
        self.airborne_spikes = 0  # F/T touchdowns with the foot touching nothing
        self._in_air_spike = [False, False]  # that foot's F/T reads "down", it touches nothing
        # [s] when each foot last lifted off. A foot already in the air when judging starts
        # (a sweep judges from the command) lifted off at its planned step's lift-off, so
        # that its lift-off chatter is a bounce, not that step's landing.
        self.off_since = [-math.inf, -math.inf]
        for k, (side, on) in enumerate(zip(SIDES, self.contact.state, strict=True)):
            if not on:
                step = planned_step(plan, side, t0 + 1e-9)
                self.off_since[k] = t0 if step is None else min(t0, step.liftoff_time)
        # [s] when each foot last came down (a foot on the floor at the start: then).
        self._down_since = [t0 if on else -math.inf for on in self.contact.state]
        self._start_time = t0

    def feet_touching(self, data: Any) -> np.ndarray:
        """(2,) bool: whether MuJoCo has a contact between each foot and the environment."""
        con = data.contact
        g1, g2 = con.geom1, con.geom2
        env1, env2 = self._environment_geom[g1], self._environment_geom[g2]
        foot1, foot2 = self._foot_of_geom[g1], self._foot_of_geom[g2]
        return np.array(
            [bool(np.any(((foot1 == k) & env2) | ((foot2 == k) & env1))) for k in range(2)]
        )

    def update(self, data: Any, t: float, normal_force: np.ndarray, plan: Any) -> None:
        """This tick's F/T forces (2,) [N] at plan time ``t`` [s] under ``plan``."""
        events = self.contact.update(normal_force)
        touching = None  # the contacts are read only when an event or a spike needs them
        if "touchdown" in events or any(self._in_air_spike):
            touching = self.feet_touching(data) if self.rules.touchdown_contact else [True] * 2
        for k, (side, event) in enumerate(zip(SIDES, events, strict=True)):
            if event == "liftoff":
                if self._in_air_spike[k]:
                    self._in_air_spike[k] = False  # the spike ended; the foot never landed
                else:
                    self.off_since[k] = t
            elif touching is None:
                continue
            elif event == "touchdown" and not touching[k]:
                self._in_air_spike[k] = True
                self.airborne_spikes += 1
            elif event == "touchdown" or (self._in_air_spike[k] and touching[k]):
                self._in_air_spike[k] = False
                self._touch_down(k, side, t, plan)

    def _touch_down(self, k: int, side: str, t: float, plan: Any) -> None:
        """Count foot ``k``'s touchdown at ``t`` [s] as its step's landing, if it is one."""
        # A touchdown counts once the foot was off for min_flight (shorter gaps are
        # chatter at lift-off or bounces after landing).
        if t - self.off_since[k] < self.rules.min_flight:
            self.bounces += 1
            return
        step = planned_step(plan, side, t)
        down_since, self._down_since[k] = self._down_since[k], t
        # A landing only if the plan lifted this foot since it last came down; otherwise
        # a standing foot was unloaded and loaded again (stopping in place shifts the
        # weight onto one foot).
        if step is None or step.liftoff_time < down_since:
            return
        planned = step.landing_time
        if not any(s == side and p == planned for s, _, p in self.touchdowns):
            self.touchdowns.append((side, t, planned))

    def missed(self, plan: Any, last_time: float) -> list[tuple[str, float]]:
        """Planned landings of swings begun while judging, not detected by ``last_time`` [s].

        Only those that should have landed 0.2 s before it count.
        """
        missed = []
        for step in plan.steps:
            if step.landing_time + 0.2 > last_time or step.liftoff_time < self._start_time:
                continue
            hit = any(
                s == step.foot and abs(p - step.landing_time) < 1e-9 for s, _, p in self.touchdowns
            )
            if not hit:
                missed.append((step.foot, step.landing_time))
        return missed

    def summary(self, plan: Any, last_time: float) -> dict[str, Any]:
        """The landing figures of the judge's summary (JSON-ready)."""
        errors = [abs(a - p) for _, a, p in self.touchdowns]
        missed = self.missed(plan, last_time)
        errors += [last_time - p for _, p in missed]
        return {
            "touchdown_error": max(errors) if errors else None,
            # [s] actual − planned, per detected landing in the order planned (+ 0.0: no -0.0)
            "touchdown_errors": [
                round(a - p, 6) + 0.0 for _, a, p in sorted(self.touchdowns, key=lambda x: x[2])
            ],
            "touchdowns": len(self.touchdowns),
            "touchdown_bounces": self.bounces,
            "airborne_touchdown_spikes": self.airborne_spikes,
            "missed_touchdowns": len(missed),
        }


def planned_step(plan: Any, side: str, t: float) -> Any:
    """``side``'s latest planned step that lifted off before ``t`` (None if none)."""
    best = None
    for step in plan.steps:
        if step.foot == side and step.liftoff_time < t:
            best = step if best is None or step.landing_time > best.landing_time else best
    return best
