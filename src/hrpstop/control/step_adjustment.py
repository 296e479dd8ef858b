r"""Push recovery by stepping: the swing foot lands where the measured DCM will be.

The stabilizer's DCM loop moves the CoP inside the standing sole. That absorbs a DCM
error :math:`e = \xi - \xi^{ref}` (:math:`\xi = c + \dot c/\omega`) only while the CoP
it needs stays inside the sole: with the reference ZMP :math:`p^{ref}` and the sole
(``reach_margin`` inside its edges, 0 by default), the reach along an axis of the sole
frame is :math:`b^+ = p_{max} - p^{ref}` ahead and :math:`b^- = p^{ref} - p_{min}`
behind. It is the sole's reach, not the stabilizer's box (``cop_margin``, 20 mm inside
the edges): on a 6 cm sole that box leaves 10 mm either side, less than the DCM error
of an undisturbed walk (up to 18 mm sideways on G1, 11 mm on iCub, 16-18 mm on kairo
and TALOS, whose soles are twice as wide), which the CoP carries by going past the
box. Beyond the reach, with the CoP held at the edge, the linear inverted pendulum gives

.. math::

    e(t + \tau) = b + (e - b)\, e^{\omega \tau} \qquad (e > b = b^+;
    \text{likewise behind})

so the error keeps growing until the swing foot lands. When :math:`|e|` exceeds
``reach_fraction`` of the reach on an axis (0.75: a foot rolls onto its edge before
the CoP reaches the box's), this module moves the swinging step: it lands
:math:`\tau' = \min(\tau, T_{rec})` from now (sooner, when the planned landing is
further off than the recovery time), displaced from its planned target by
:math:`e(t + \tau')` in the sole frame, within the leg's reach and never across the
standing foot. A foot that cannot go toward the error (a push toward the standing
foot) keeps its target and only lands sooner, so that the next step comes sooner.
The move is made again every ``min_interval`` while the error is beyond the reach
(a push lasts 0.1 s; the first look sees part of it), always from the step's original
target: the error is measured against the pattern's reference, which the move leaves
alone. By default the robot then stops: the other foot closes alongside the moved one
at the gait's width (``after="stop"``), and that closing step may move in turn.

It acts only in single support; an undisturbed walk, whose DCM error stays inside
three quarters of the reach, is unchanged (the 10-step walks of kairo, TALOS, G1 and iCub).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hrpstop.errors import ConfigError, check_positive
from hrpstop.pattern.gait import FootPose, FootstepPlan, Step
from hrpstop.robots.description import SoleGeometry

__all__ = ["AFTER", "StepAdjustment", "StepAdjustmentParams", "recovery_offset", "summary_of"]

AFTER = ("stop", "continue")


@dataclass(frozen=True)
class StepAdjustmentParams:
    """When and how far a swinging step moves to catch the DCM.

    Reach limits are in the standing foot's frame, from its sole point to the landing's.
    """

    # [1] act when |e| exceeds this part of the CoP's reach. Measured on kairo's pushes
    # (docs/balance.md): at 1 a 40 N s forward push never triggers (the foot rolls onto
    # its toe first); at 0.5 the 10 N s side pushes the ankle absorbs trigger moves that
    # make them worse.
    reach_fraction: float = 0.75
    # [m] the CoP's reach is the sole this far inside its edges (0: the edges). Until
    # 2026-12-18 it was the stabilizer's cop_margin (20 mm), which made the option move
    # steps in the undisturbed walks of G1 and iCub (docs/balance.md).
    reach_margin: float = 0.0
    recovery_time: float = 0.3  # [s] the moved step lands at most this long after the push
    min_time: float = 0.1  # [s] no change with less than this left of the swing
    max_forward: float = 0.35  # [m] landing ahead of the standing foot
    max_backward: float = 0.25  # [m] landing behind it
    min_width: float | None = None  # [m] lateral distance; None: sole width + 30 mm
    max_width: float = 0.40  # [m]
    min_change: float = 0.01  # [m] smaller moves are not made (nor the landing made sooner)
    min_interval: float = 0.05  # [s] between two moves (a push lasts; the DCM estimate is noisy)
    # What follows a moved step: "stop" (the other foot closes alongside it, at the gait's
    # width, then the robot stands) or "continue" (the rest of the plan, shifted with it).
    after: str = "stop"

    def __post_init__(self) -> None:
        for name in (
            "reach_fraction", "recovery_time", "min_time", "max_width", "min_change",
            "min_interval",
        ):  # fmt: skip
            check_positive(name, getattr(self, name))
        for name in ("max_forward", "max_backward", "reach_margin"):
            if not getattr(self, name) >= 0.0:
                raise ConfigError(f"{name}={getattr(self, name)} m; valid: >= 0")
        if self.min_width is not None and not 0.0 < self.min_width < self.max_width:
            raise ConfigError(
                f"min_width={self.min_width} m; valid: (0, max_width={self.max_width}) m or None"
            )
        if self.after not in AFTER:
            raise ConfigError(f"after={self.after!r}; valid: {list(AFTER)}")
        if self.min_time > self.recovery_time:
            raise ConfigError(
                f"min_time={self.min_time} s is longer than recovery_time={self.recovery_time} s"
            )


def recovery_offset(e: float, reach_ahead: float, reach_behind: float, growth: float) -> float:
    r"""Where the DCM error ``e`` [m] will be, with the CoP held at the edge it needs.

    ``growth`` is :math:`e^{\omega\tau}`; 0 when ``e`` is within
    [-``reach_behind``, ``reach_ahead``] (the ankle absorbs it).
    """
    if e > reach_ahead:
        return reach_ahead + (e - reach_ahead) * growth
    if e < -reach_behind:
        return -reach_behind + (e + reach_behind) * growth
    return 0.0


def _part_of_reach(e: float, reach_ahead: float, reach_behind: float) -> float:
    """|e| over the reach on its side [1] (inf when the reference ZMP is at that edge)."""
    reach = reach_ahead if e > 0 else reach_behind
    return abs(e) / reach if reach > 0 else math.inf


def summary_of(adjuster: StepAdjustment | None) -> dict[str, object]:
    """The run summary's step-adjustment keys (None each when the option is off).

    ``step_adjustments``: every move (:meth:`Adjustment.to_dict`);
    ``step_adjustment_peak_reach``: :attr:`StepAdjustment.peak_reach_fraction` [1].
    """
    if adjuster is None:
        return {"step_adjustments": None, "step_adjustment_peak_reach": None}
    return {
        "step_adjustments": [a.to_dict() for a in adjuster.adjustments],
        "step_adjustment_peak_reach": adjuster.peak_reach_fraction,
    }


@dataclass(frozen=True)
class Adjustment:
    """One step moved: when, which, by how much."""

    time: float  # [s]
    step_index: int
    offset_in_world: tuple[float, float]  # [m] landing moved by (x, y)
    landing_time: float  # [s] the new landing (plan clock)
    planned_landing_time: float  # [s] the one before
    dcm_error_in_sole: tuple[float, float]  # [m] e in the standing sole's frame

    def to_dict(self) -> dict[str, float | int | list[float]]:
        """Plain JSON types."""
        return {
            "time": self.time,
            "step_index": self.step_index,
            "offset_in_world": list(self.offset_in_world),
            "landing_time": self.landing_time,
            "planned_landing_time": self.planned_landing_time,
            "dcm_error_in_sole": list(self.dcm_error_in_sole),
        }


class StepAdjustment:
    """Decides, each single-support tick, whether the swinging step must move.

    Args:
        sole: The robot's sole (less ``params.reach_margin``, it is the CoP's reach).
        omega: LIPM natural frequency sqrt(g / z_c) [1/s].
        params: Thresholds and reach limits.
    """

    def __init__(
        self,
        sole: SoleGeometry,
        omega: float,
        params: StepAdjustmentParams | None = None,
    ) -> None:
        self.params = StepAdjustmentParams() if params is None else params
        check_positive("omega", omega)
        self.omega = omega
        margin = self.params.reach_margin
        self.back = -sole.ankle_to_heel + margin  # [m] the reach, in the sole frame
        self.front = sole.ankle_to_toe - margin
        self.half = 0.5 * sole.width - margin
        if not (self.back < 0.0 < self.front and self.half > 0.0):
            raise ConfigError(
                f"reach_margin={margin} m leaves no sole to reach: valid below "
                f"{min(sole.ankle_to_heel, sole.ankle_to_toe, 0.5 * sole.width):.4g} m"
            )
        p = self.params
        self.min_width = sole.width + 0.03 if p.min_width is None else p.min_width
        self.adjustments: list[Adjustment] = []
        # The largest |e| seen, as a part of the reach on its side of its axis [1]: how
        # close the run came to the trigger (reach_fraction), over the ticks it looked.
        self.peak_reach_fraction = 0.0
        # Each moved step's target before its first move, by (foot, lift-off time): the
        # error is against the pattern's reference, which the move does not change, so
        # every move of a step starts from its original target.
        self._original: dict[tuple[str, float], FootPose] = {}

    def check(
        self,
        plan: FootstepPlan,
        t: float,
        swinging: dict[str, bool],
        com_in_world: np.ndarray,
        com_velocity_in_world: np.ndarray,
        com_ref_in_world: np.ndarray,
        com_velocity_ref_in_world: np.ndarray,
        zmp_ref_in_world: np.ndarray,
    ) -> FootstepPlan | None:
        """The plan with the swinging step moved, or None when the ankle can absorb the error.

        Args:
            plan: The plan being followed.
            t: Now [s] (plan clock).
            swinging: Which feet are in the air for the stabilizer (an early touchdown is not).
            com_in_world: Measured (estimated) CoM (x, y) [m].
            com_velocity_in_world: Its velocity (x, y) [m/s].
            com_ref_in_world: Reference CoM (x, y) [m].
            com_velocity_ref_in_world: Its velocity (x, y) [m/s].
            zmp_ref_in_world: Reference ZMP (x, y) [m].
        """
        p = self.params
        if self.adjustments and t - self.adjustments[-1].time < p.min_interval - 1e-9:
            return None
        found = next(
            (
                (i, s)
                for i, s in enumerate(plan.steps)
                if s.liftoff_time < t < s.landing_time and swinging.get(s.foot, False)
            ),
            None,
        )
        if found is None:
            return None
        index, step = found
        tau = step.landing_time - t
        if tau < p.min_time:
            return None
        support = plan.support_pose(index)
        c, s_ = math.cos(support.yaw), math.sin(support.yaw)
        w = self.omega
        dcm = np.asarray(com_in_world[:2]) + np.asarray(com_velocity_in_world[:2]) / w
        dcm_ref = np.asarray(com_ref_in_world[:2]) + np.asarray(com_velocity_ref_in_world[:2]) / w
        ex, ey = (float(v) for v in dcm - dcm_ref)
        e_fwd, e_left = c * ex + s_ * ey, -s_ * ex + c * ey
        rx, ry = float(zmp_ref_in_world[0]) - support.x, float(zmp_ref_in_world[1]) - support.y
        p_fwd, p_left = c * rx + s_ * ry, -s_ * rx + c * ry
        # The CoP's reach from the reference ZMP on each side of each axis [m].
        reach_ahead, reach_behind = self.front - p_fwd, p_fwd - self.back
        reach_left, reach_right = self.half - p_left, p_left + self.half
        self.peak_reach_fraction = max(
            self.peak_reach_fraction,
            _part_of_reach(e_fwd, reach_ahead, reach_behind),
            _part_of_reach(e_left, reach_left, reach_right),
        )
        k = p.reach_fraction
        ahead, behind = k * reach_ahead, k * reach_behind
        left, right = k * reach_left, k * reach_right
        if -behind <= e_fwd <= ahead and -right <= e_left <= left:
            return None
        tau_new = max(min(tau, p.recovery_time), p.min_time)
        growth = math.exp(self.omega * tau_new)
        d_fwd = recovery_offset(e_fwd, ahead, behind, growth)
        d_left = recovery_offset(e_left, left, right, growth)
        key = (step.foot, step.liftoff_time)
        original = self._original.get(key, step.target)
        fwd, lat = support.relative(original)
        new_fwd = min(max(fwd + d_fwd, -p.max_backward), p.max_forward)
        # Lateral: out to max_width, but never narrower than the planned step or min_width,
        # whichever is narrower (the swing leg does not cross toward the standing foot).
        if step.foot == "left":
            new_lat = min(max(lat + d_left, min(lat, self.min_width)), max(lat, p.max_width))
        else:
            new_lat = max(min(lat + d_left, max(lat, -self.min_width)), min(lat, -p.max_width))
        target = support.offset(new_fwd, new_lat, step.target.yaw - support.yaw)
        dx, dy = target.x - step.target.x, target.y - step.target.y
        if math.hypot(dx, dy) < p.min_change:
            # The leg cannot go toward the error (it would cross the standing foot) or the
            # move is too small: land where planned, but sooner, so the next step comes
            # sooner (when the landing is further off than the recovery time).
            target, dx, dy = step.target, 0.0, 0.0
        landing = t + tau_new
        if dx == 0.0 and dy == 0.0 and landing > step.landing_time - 1e-9:
            return None
        self._original.setdefault(key, step.target)
        moved = [Step(step.foot, target, step.liftoff_time, landing)]
        later = plan.steps[index + 1 :]
        if p.after == "stop" and later:
            # The other foot closes alongside the moved one at the gait's width, with the
            # plan's own double support and next single-support duration.
            double_support = later[0].liftoff_time - step.landing_time
            single_support = later[0].landing_time - later[0].liftoff_time
            closing = target.offset(0.0, -lat)
            lift = landing + double_support
            moved.append(Step(later[0].foot, closing, lift, lift + single_support))
        else:
            shift = landing - step.landing_time  # [s] <= 0
            for s_ in later:
                pose = FootPose(s_.target.x + dx, s_.target.y + dy, s_.target.yaw)
                moved.append(Step(s_.foot, pose, s_.liftoff_time + shift, s_.landing_time + shift))
        self.adjustments.append(
            Adjustment(t, index, (dx, dy), landing, step.landing_time, (e_fwd, e_left))
        )
        return plan.with_steps(index, moved)
