"""The emergent-stop controller (paper Fig. 11): one command, any tick, one decision.

A stop command can arrive at any tick of the walk:

* **Single support** of step i: the method (:mod:`hrpstop.stopping.methods`)
  picks (s1, T_s1); the step is modified (:meth:`FootstepPlan.with_stop`) and the
  plan installed (:meth:`WalkingController.replace_plan`: new ZMP reference in the
  preview window, cubic re-plan of the swing foot).
* **Landing soon**: if the new landing comes less than the re-plan time
  (:data:`hrpstop.constants.PAPER_REPLAN_TIME`, 0.1 s: the paper's re-planned swing
  "stops after 0.1 s") after the command, or the swing foot cannot reach it within
  the joint velocity limits (:meth:`WalkingController.replan_speed_ratio` > 1), the
  original step length and landing time are kept (paper Sec. III-A: "the next step
  length is limited to the original step length") and the robot stops after it; the
  outcome says so. The re-plan time is the paper's, and measured it is also where a
  re-plan starts to hurt: in kairo's and TALOS's stop sweeps a swing re-targeted
  25-60 ms before its landing put the ZMP on the sole edge (docs/balance.md).
* **Double support** (or the start transfer, before the first lift-off): stop in
  place, no new step; the ZMP reference moves from where it is, along its path,
  to the midpoint of the feet at the nominal ZMP speed.
* **Repeated commands**: a command while already stopping or stopped (also once
  the plan itself is ending, in its final transfer or at rest) is accepted and
  changes nothing; the outcome has ``changed=False`` and ``rule="repeated"`` (or
  ``"already_ending"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from hrpstop.constants import PAPER_REPLAN_TIME
from hrpstop.errors import ConfigError
from hrpstop.pattern.gait import FootPose, FootstepPlan
from hrpstop.pattern.reference import ZmpReference
from hrpstop.stopping.methods import StepChoice, StopMethod, original_step

__all__ = ["MIN_LEAD", "StopController", "StopOutcome"]

MIN_LEAD = 0.01  # [s] below this (2 ticks) the re-plan's joint speed is not even computed
SPEED_LIMIT = 1.0  # [1] joint-rate / velocity-limit ratio a re-plan may need at most

State = Literal["walking", "stopping"]


@dataclass(frozen=True)
class StopOutcome:
    """What a stop command did.

    Attributes:
        time: Command tick [s] (plan clock).
        changed: Whether the plan was modified (False for repeated commands).
        rule: How the stop was chosen: the method's rule (``max_ts1``, ``min_ts1``,
            ``constant_ts1`` (map2d, constant-timing), ``finish_step``, ``fallback``),
            ``landing_soon``,
            ``stop_in_place``, ``none_admissible``, ``repeated`` or ``already_ending``.
        phase: Gait phase at the command (``single``, ``double``, ``transfer``, ``rest``).
        step_index: The step whose phase clock ran (None outside steps).
        tc: Phase-clock time of the command [s] (None outside steps).
        s1: Length of the step that lands after the command [m] (None: no step modified).
        ts1: Its landing time on the phase clock [s] (None: no step modified).
        landing_soon: The landing-soon rule kept the original step.
        speed_ratio: Joint-speed ratio of the method's re-plan (> 1 is over the limit).
        choice: The method's choice, before the landing-soon rule (None outside single support).
        landing: Where the modified step lands (None when no step lands).
        plan: The plan followed from the command on.
    """

    time: float
    changed: bool
    rule: str
    phase: str
    step_index: int | None
    tc: float | None
    s1: float | None
    ts1: float | None
    landing_soon: bool
    speed_ratio: float | None
    choice: StepChoice | None
    landing: FootPose | None
    plan: FootstepPlan
    details: dict[str, Any] = field(default_factory=dict)

    def event_text(self) -> str:
        """One line for the recording's ``events`` log."""
        head = f"stop command ({self.phase}"
        if self.tc is not None:
            head += f", step {self.step_index}, t_c={self.tc:.3f} s"
        head += f"): {self.rule}"
        if not self.changed:
            return head + ", nothing changed"
        if self.s1 is None:
            return head + ", no new step, ZMP to the feet midpoint"
        text = f"{head}, s1={self.s1:.3f} m, T_s1={self.ts1:.3f} s"
        if self.landing_soon:
            text += f" (original step kept: re-plan needs {self.speed_ratio:.2f} x joint limit)"
        return text


class StopController:
    """Stops one walking controller on command, with one method.

    Args:
        controller: The :class:`hrpstop.control.walking.WalkingController` to stop.
        method: The stop method (from :func:`hrpstop.stopping.methods.get_method`).
        speed_limit: Largest joint-speed ratio a swing re-plan may need [1].
        replan_time: A changed step must land at least this long after the command [s]
            (default the paper's 0.1 s; :data:`MIN_LEAD` gives the rule of joint speed
            alone, for comparison).
    """

    def __init__(
        self,
        controller: Any,
        method: StopMethod,
        speed_limit: float = SPEED_LIMIT,
        replan_time: float = PAPER_REPLAN_TIME,
    ):
        if not (math.isfinite(replan_time) and replan_time >= MIN_LEAD):
            raise ConfigError(
                f"replan_time={replan_time!r} s; valid: a time >= {MIN_LEAD} s (two ticks)"
            )
        self.controller = controller
        self.method = method
        self.speed_limit = speed_limit
        self.replan_time = replan_time
        self.state: State = "walking"
        self.outcome: StopOutcome | None = None

    def command(self, s1_request: float | None = None) -> StopOutcome:
        """Handle a stop command at the controller's current tick.

        Args:
            s1_request: A wished foothold [m] (the admissible s1 nearest it is taken).
        """
        c = self.controller
        t = c.generator.time
        phase = c.phase()
        if self.state != "walking":
            return self._unchanged(t, phase, "repeated")
        if phase.kind == "rest" or (phase.kind == "transfer" and t >= c.plan.steps[0].liftoff_time):
            # At rest already, or the plan's own final transfer: it is stopping anyway.
            out = self._unchanged(t, phase, "already_ending")
        elif phase.kind == "single":
            out = self._single(t, phase.step_index, phase.tc, s1_request)
        else:
            index = -1 if phase.kind == "transfer" else phase.step_index
            out = self._in_place(t, phase, index)
        self.state = "stopping"
        self.outcome = out
        return out

    # ---- cases -------------------------------------------------------------------------------
    def _unchanged(self, t: float, phase: Any, rule: str) -> StopOutcome:
        prev = self.outcome
        return StopOutcome(
            time=t,
            changed=False,
            rule=rule,
            phase=phase.kind,
            step_index=phase.step_index,
            tc=phase.tc,
            s1=None if prev is None else prev.s1,
            ts1=None if prev is None else prev.ts1,
            landing_soon=False,
            speed_ratio=None,
            choice=None,
            landing=None if prev is None else prev.landing,
            plan=self.controller.plan,
        )

    def _with_stop(self, plan: FootstepPlan, i: int, s1: float, ts1: float) -> FootstepPlan:
        return plan.with_stop(i, s1, ts1, self.method.ending)

    def _single(self, t: float, i: int, tc: float, s1_request: float | None) -> StopOutcome:
        c = self.controller
        plan = c.plan
        choice = self.method.choose(c, i, s1_request)
        s0, ts0 = original_step(c, i)
        rule = choice.rule
        s1, ts1 = choice.s1, choice.ts1
        if not (math.isfinite(s1) and math.isfinite(ts1)):
            s1, ts1, rule = s0, ts0, "none_admissible"
        new = self._with_stop(plan, i, s1, ts1)
        lead = plan.steps[i].liftoff_time + ts1 - t
        ratio = math.inf if lead < MIN_LEAD - 1e-9 else c.replan_speed_ratio(new)
        soon = False
        details = dict(choice.details)
        why = []
        if lead < self.replan_time - 1e-9:
            why.append("re-plan time")
        if ratio > self.speed_limit:
            why.append("joint speed")
        if why and (s1, ts1) != (s0, ts0):
            # The method's own step stays in ``choice``, the ratio in ``speed_ratio``.
            soon = True
            details["landing_soon"] = {
                "why": why,
                "lead": lead,  # [s] from the command to the method's landing
                "replan_time": self.replan_time,
                "speed_limit": self.speed_limit,
            }
            s1, ts1, rule = s0, ts0, "landing_soon"
            new = self._with_stop(plan, i, s1, ts1)
        c.replace_plan(new)
        if (s1, ts1) == (s0, ts0):
            self._keep_nominal_swing(new.steps[i])
        return StopOutcome(
            time=t,
            changed=True,
            rule=rule,
            phase="single",
            step_index=i,
            tc=tc,
            s1=float(s1),
            ts1=float(ts1),
            landing_soon=soon,
            speed_ratio=float(ratio),
            choice=choice,
            landing=new.steps[i].target,
            plan=new,
            details=details,
        )

    def _keep_nominal_swing(self, step: Any) -> None:
        """Put back the planned swing of an unchanged step.

        :meth:`WalkingController.replace_plan` re-plans a swinging foot with a cubic
        even when its landing did not change; right after lift-off that cubic starts
        on the floor at rest and ends there, so the foot would slide to the target
        instead of stepping. An unchanged step keeps its nominal swing.
        """
        c = self.controller
        target = np.array([step.target.x, step.target.y, 0.0, step.target.yaw])
        c.feet[step.foot].add_swing(
            step.liftoff_time, step.landing_time, target, c.config.lift_height
        )

    def _in_place(self, t: float, phase: Any, last_kept: int) -> StopOutcome:
        c = self.controller
        new = c.plan.with_steps(last_kept + 1, [])
        feet = new.feet_before_step(len(new.steps))
        rest = 0.5 * (feet["left"].xy + feet["right"].xy)
        now = c.generator.window()[0].copy()  # the reference at this tick [m]
        gap = float(np.linalg.norm(feet["left"].xy - feet["right"].xy))
        # Move at the nominal double-support ZMP speed (one foot to the other in DS).
        ds = self.method.ending.double_support
        duration = max(c.dt, ds * float(np.linalg.norm(rest - now)) / max(gap, 1e-6))
        c.replace_plan(new)
        c.generator.replace_reference(
            ZmpReference(np.array([t, t + duration]), np.stack([now, rest]))
        )
        return StopOutcome(
            time=t,
            changed=True,
            rule="stop_in_place",
            phase=phase.kind,
            step_index=phase.step_index,
            tc=phase.tc,
            s1=None,
            ts1=None,
            landing_soon=False,
            speed_ratio=None,
            choice=None,
            landing=None,
            plan=new,
            details={"rest_zmp": rest.tolist(), "zmp_transfer_s": duration},
        )
