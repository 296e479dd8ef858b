"""Footstep plans, the ZMP reference they imply, the phase clock and stop edits.

A plan starts with both feet on the ground and the ZMP at their midpoint. The
ZMP moves to the first support foot, then each step lifts its foot at
``liftoff_time`` and lands it at ``landing_time``; in single support the ZMP
reference stays on the support foot, in double support it moves linearly to the
next support foot. After the last landing it moves to the midpoint of the feet
and the robot stays at rest.

Step length is measured as the paper does: from the support foot to the landing
foot along the support foot's heading (x forward, y left, yaw about z).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

import numpy as np

from hrpstop.constants import PAPER_DOUBLE_SUPPORT, PAPER_SINGLE_SUPPORT, PAPER_STEP_LENGTH
from hrpstop.errors import ConfigError, PlanError, check_finite, check_positive
from hrpstop.pattern.ending import StopEnding
from hrpstop.pattern.reference import ZmpReference

__all__ = [
    "FOOT_SIDES",
    "FootPose",
    "FootstepPlan",
    "Phase",
    "Step",
    "WalkParams",
    "other_foot",
    "straight_walk",
]

Foot = Literal["left", "right"]
FOOT_SIDES: tuple[Foot, Foot] = ("left", "right")


def other_foot(foot: Foot) -> Foot:
    """The other foot."""
    return "right" if foot == "left" else "left"


@dataclass(frozen=True)
class FootPose:
    """A foot's ground pose: the sole point below the ankle and its heading."""

    x: float  # [m] in world
    y: float  # [m] in world
    yaw: float = 0.0  # [rad] about world z

    def __post_init__(self) -> None:
        check_finite("foot pose", (self.x, self.y, self.yaw))

    @property
    def xy(self) -> np.ndarray:
        """Position (x, y) [m] in world."""
        return np.array([self.x, self.y])

    def offset(self, forward: float, left: float, yaw: float = 0.0) -> FootPose:
        """The pose ``forward``/``left`` [m] away in this foot's frame, turned by ``yaw``."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return FootPose(
            float(self.x + c * forward - s * left),
            float(self.y + s * forward + c * left),
            float(self.yaw + yaw),
        )

    def relative(self, other: FootPose) -> tuple[float, float]:
        """``other``'s position in this foot's frame: (forward, left) [m]."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        dx, dy = other.x - self.x, other.y - self.y
        return float(c * dx + s * dy), float(-s * dx + c * dy)


@dataclass(frozen=True)
class Step:
    """One step: ``foot`` lifts at ``liftoff_time`` and lands on ``target`` at ``landing_time``."""

    foot: Foot
    target: FootPose
    liftoff_time: float  # [s]
    landing_time: float  # [s]

    def __post_init__(self) -> None:
        if self.foot not in FOOT_SIDES:
            raise PlanError(f"step foot={self.foot!r}; valid: {FOOT_SIDES}")
        check_finite("step times", (self.liftoff_time, self.landing_time))
        if self.landing_time <= self.liftoff_time:
            raise PlanError(
                f"a step must land after it lifts off; got liftoff_time={self.liftoff_time} s "
                f"and landing_time={self.landing_time} s"
            )


@dataclass(frozen=True)
class WalkParams:
    """A straight walk from standing to standing (defaults: the paper's gait on HRP-2).

    A robot's own gait is :attr:`hrpstop.robots.description.RobotDescription.gait`;
    :attr:`hrpstop.runs.spec.TrialSpec.walk` turns it into these parameters.
    """

    step_length: float = PAPER_STEP_LENGTH  # [m], support foot to landing foot
    step_width: float = 0.19  # [m], lateral distance between the feet (HRP-2's)
    single_support: float = PAPER_SINGLE_SUPPORT  # [s]
    double_support: float = PAPER_DOUBLE_SUPPORT  # [s]
    n_steps: int = 4  # full-length steps; a closing step is added to end at rest
    first_swing: Foot = "right"
    initial_rest: float = 0.5  # [s] standing before the ZMP starts moving
    start_transfer: float = 0.4  # [s] ZMP from the feet midpoint to the first support foot
    final_transfer: float = PAPER_DOUBLE_SUPPORT  # [s] ZMP from the last support to the midpoint

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if f.name not in ("n_steps", "first_swing"):
                check_finite(f.name, getattr(self, f.name))
        check_positive("step_width", self.step_width)
        check_positive("single_support", self.single_support)
        check_positive("double_support", self.double_support)
        check_positive("start_transfer", self.start_transfer)
        check_positive("final_transfer", self.final_transfer)
        if self.initial_rest < 0:
            raise ConfigError(f"initial_rest={self.initial_rest} must be >= 0")
        if not isinstance(self.n_steps, int) or isinstance(self.n_steps, bool) or self.n_steps < 0:
            raise ConfigError(f"n_steps={self.n_steps!r} must be an integer >= 0")
        if self.first_swing not in FOOT_SIDES:
            raise ConfigError(f"first_swing={self.first_swing!r}; valid: {FOOT_SIDES}")
        if abs(self.step_length) > 1.0:
            raise ConfigError(f"step_length={self.step_length} m; valid: [-1, 1] m")

    @property
    def cycle(self) -> float:
        """Duration of one step (single + double support) [s]."""
        return self.single_support + self.double_support


@dataclass(frozen=True)
class Phase:
    """Where the gait is at one instant.

    Attributes:
        kind: ``"rest"`` (before walking or after it ended), ``"transfer"`` (the
            start or final ZMP move), ``"single"`` or ``"double"`` (after step
            ``step_index`` landed, before the next lifts off).
        step_index: The step whose phase clock runs (None at rest/transfer).
        support_foot: The foot bearing the robot in single support, else None.
        tc: Phase clock: time since step ``step_index`` lifted off [s], i.e.
            since its single support began, running on through the following
            double support (None outside steps).
    """

    kind: Literal["rest", "transfer", "single", "double"]
    step_index: int | None
    support_foot: Foot | None
    tc: float | None


@dataclass(frozen=True)
class FootstepPlan:
    """Initial feet, a sequence of steps and the final ZMP transfer.

    Attributes:
        left_start: Initial left foot pose.
        right_start: Initial right foot pose.
        steps: Steps in time order.
        start_transfer_time: When the ZMP starts leaving the initial midpoint [s].
        final_transfer: Duration of the last ZMP move to the feet midpoint [s].
    """

    left_start: FootPose
    right_start: FootPose
    steps: tuple[Step, ...]
    start_transfer_time: float = 0.5  # [s]
    final_transfer: float = PAPER_DOUBLE_SUPPORT  # [s]

    def __post_init__(self) -> None:
        object.__setattr__(self, "steps", tuple(self.steps))
        check_finite("start_transfer_time", self.start_transfer_time)
        check_positive("final_transfer", self.final_transfer)
        prev_end = self.start_transfer_time
        for i, step in enumerate(self.steps):
            if step.liftoff_time <= prev_end:
                what = "the start transfer begins" if i == 0 else f"step {i - 1} lands"
                raise PlanError(
                    f"step {i} lifts off at {step.liftoff_time:.6g} s, not after {what} at "
                    f"{prev_end:.6g} s: step times must not overlap or go backwards"
                )
            prev_end = step.landing_time

    # ---- feet ----------------------------------------------------------------------------
    def feet_before_step(self, index: int) -> dict[Foot, FootPose]:
        """Both feet's poses just before step ``index`` lifts off (index = len for the end)."""
        if not 0 <= index <= len(self.steps):
            raise PlanError(f"step index {index} is outside 0..{len(self.steps)}")
        feet: dict[Foot, FootPose] = {"left": self.left_start, "right": self.right_start}
        for step in self.steps[:index]:
            feet[step.foot] = step.target
        return feet

    def support_pose(self, index: int) -> FootPose:
        """Pose of the support foot during step ``index``."""
        return self.feet_before_step(index)[other_foot(self.steps[index].foot)]

    @property
    def end_time(self) -> float:
        """Time the ZMP reaches its final rest point [s]."""
        last = self.steps[-1].landing_time if self.steps else self.start_transfer_time
        return last + self.final_transfer

    # ---- ZMP reference -------------------------------------------------------------------
    def zmp_reference(self) -> ZmpReference:
        """The piecewise-linear ZMP reference this plan implies (world frame)."""
        feet = self.feet_before_step(0)
        mid = 0.5 * (feet["left"].xy + feet["right"].xy)
        times = [self.start_transfer_time]
        points = [mid]
        for step in self.steps:
            support = feet[other_foot(step.foot)].xy
            times += [step.liftoff_time, step.landing_time]
            points += [support, support]
            feet[step.foot] = step.target
        end_mid = 0.5 * (feet["left"].xy + feet["right"].xy)
        if not self.steps:
            times.append(self.start_transfer_time + self.final_transfer)
            points.append(end_mid)
        else:
            times.append(self.steps[-1].landing_time + self.final_transfer)
            points.append(end_mid)
        return ZmpReference(np.array(times), np.array(points))

    # ---- phase clock ---------------------------------------------------------------------
    def phase_at(self, t: float) -> Phase:
        """The gait phase at time ``t`` [s]."""
        if not self.steps or t < self.start_transfer_time:
            return Phase("rest", None, None, None)
        if t < self.steps[0].liftoff_time:
            return Phase("transfer", None, None, None)
        for i, step in enumerate(self.steps):
            nxt = self.steps[i + 1].liftoff_time if i + 1 < len(self.steps) else None
            if t < step.landing_time:
                return Phase("single", i, other_foot(step.foot), t - step.liftoff_time)
            if nxt is not None and t < nxt:
                return Phase("double", i, None, t - step.liftoff_time)
        if t < self.end_time:
            return Phase("transfer", None, None, None)
        return Phase("rest", None, None, None)

    def time_at(self, step_index: int, tc: float) -> float:
        """Absolute time [s] of phase-clock time ``tc`` [s] of step ``step_index``."""
        if not 0 <= step_index < len(self.steps):
            raise PlanError(f"step index {step_index} is outside 0..{len(self.steps) - 1}")
        check_finite("tc", tc)
        return self.steps[step_index].liftoff_time + tc

    # ---- edits -----------------------------------------------------------------------------
    def with_steps(self, from_index: int, new_steps: tuple[Step, ...] | list[Step]) -> FootstepPlan:
        """Replace steps ``from_index`` onwards by ``new_steps`` (continuous gait change)."""
        if not 0 <= from_index <= len(self.steps):
            raise PlanError(f"from_index={from_index} is outside 0..{len(self.steps)}")
        return dataclasses.replace(self, steps=self.steps[:from_index] + tuple(new_steps))

    def with_stop(
        self,
        step_index: int,
        s1: float,
        ts1: float,
        ending: StopEnding | str | None = None,
    ) -> FootstepPlan:
        """The paper's stop: step ``step_index`` lands at ``s1`` [m] at phase time ``ts1`` [s].

        The modified step keeps the original lateral offset from the support foot
        (the step width is fixed) and lands ``s1`` ahead of it along its heading.

        Args:
            step_index: The step in single support when the command came.
            s1: Modified step length from the support foot [m].
            ts1: Modified landing time on that step's phase clock [s].
            ending: What follows the modified step
                (:class:`~hrpstop.pattern.ending.StopEnding`, or its kind name;
                default: ``close`` with 0.1 s double supports and a 0.8 s closing step).
        """
        ending = StopEnding.of(ending)
        double_support = ending.double_support
        check_finite("s1", s1)
        check_finite("ts1", ts1)
        if not 0 <= step_index < len(self.steps):
            raise PlanError(f"step index {step_index} is outside 0..{len(self.steps) - 1}")
        step = self.steps[step_index]
        support = self.support_pose(step_index)
        _, lateral = support.relative(step.target)
        target = support.offset(s1, lateral, step.target.yaw - support.yaw)
        landing = step.liftoff_time + ts1
        modified = Step(step.foot, target, step.liftoff_time, landing)
        if ending.kind == "direct":
            new = dataclasses.replace(
                self, steps=(*self.steps[:step_index], modified), final_transfer=double_support
            )
            return new
        closing_target = target.offset(0.0, -lateral)
        closing = Step(
            other_foot(step.foot),
            closing_target,
            landing + double_support,
            landing + double_support + ending.closing_single_support,
        )
        return dataclasses.replace(
            self,
            steps=(*self.steps[:step_index], modified, closing),
            final_transfer=double_support,
        )


def straight_walk(params: WalkParams | None = None, start: FootPose | None = None) -> FootstepPlan:
    """A straight walk of ``params.n_steps`` steps plus a closing step, standing to standing."""
    params = WalkParams() if params is None else params
    start = FootPose(0.0, 0.0) if start is None else start
    half = params.step_width / 2.0
    feet: dict[Foot, FootPose] = {"left": start.offset(0, half), "right": start.offset(0, -half)}
    left_start, right_start = feet["left"], feet["right"]
    t0 = params.initial_rest
    t = t0 + params.start_transfer
    foot: Foot = params.first_swing
    steps = []
    for i in range(params.n_steps + (1 if params.n_steps > 0 else 0)):
        support = feet[other_foot(foot)]
        length = params.step_length if i < params.n_steps else 0.0
        lateral = half * 2.0 if foot == "left" else -half * 2.0
        target = support.offset(length, lateral)
        steps.append(Step(foot, target, t, t + params.single_support))
        feet[foot] = target
        t += params.cycle
        foot = other_foot(foot)
    return FootstepPlan(
        left_start=left_start,
        right_start=right_start,
        steps=tuple(steps),
        start_transfer_time=t0,
        final_transfer=params.final_transfer,
    )
