"""Swing-foot trajectories: nominal min-jerk swings and mid-swing re-planning.

A foot trajectory is a chain of segments in time. The nominal swing from lift-off
to landing moves x, y and yaw with a quintic (zero velocity and acceleration at
both ends) and lifts the foot with ``h · 64 τ³ (1-τ)³``, which peaks at ``h`` at
mid-swing and also starts and ends with zero velocity and acceleration: the foot
lands flat and softly.

Re-planning (paper Sec. III-A) appends a cubic Hermite segment from the current
position and velocity to the new landing pose with zero velocity, so position and
velocity stay continuous at the switch.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hrpstop.errors import PlanError, check_finite

if TYPE_CHECKING:
    from hrpstop.pattern.gait import FootPose

__all__ = ["CubicSegment", "FootTrajectory", "MinJerkSwing", "Stance", "pose4"]


def pose4(pose: FootPose, z: float = 0.0) -> np.ndarray:
    """A footstep pose as the (x, y, z, yaw) [m, m, m, rad] that the trajectories use."""
    return np.array([pose.x, pose.y, z, pose.yaw])


@dataclass(frozen=True)
class Stance:
    """The foot rests at ``pose_xyz_yaw`` = (x, y, z, yaw) [m, m, m, rad]."""

    pose_xyz_yaw: np.ndarray  # (4,)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Pose (x, y, z, yaw) and its rate at ``t``."""
        return self.pose_xyz_yaw.copy(), np.zeros(4)


@dataclass(frozen=True)
class MinJerkSwing:
    """Nominal swing from ``start`` at ``t0`` to ``end`` at ``t1``, lifting ``height``."""

    start: np.ndarray  # (x, y, z, yaw) at lift-off
    end: np.ndarray  # (x, y, z, yaw) at landing
    t0: float  # [s]
    t1: float  # [s]
    height: float  # [m] lift above the straight line between start and end

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Pose (x, y, z, yaw) and its rate at ``t`` (clamped to [t0, t1])."""
        duration = self.t1 - self.t0
        tau = min(max((t - self.t0) / duration, 0.0), 1.0)
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
        ds = 30.0 * tau**2 * (1.0 - tau) ** 2 / duration
        lift = 64.0 * self.height * tau**3 * (1.0 - tau) ** 3
        dlift = 192.0 * self.height * tau**2 * (1.0 - tau) ** 2 * (1.0 - 2.0 * tau) / duration
        delta = self.end - self.start
        pose = self.start + s * delta
        rate = ds * delta
        pose[2] += lift
        rate[2] += dlift
        return pose, rate


@dataclass(frozen=True)
class CubicSegment:
    """Cubic Hermite from (``p0``, ``v0``) at ``t0`` to (``p1``, 0) at ``t1``, per coordinate.

    ``lift`` adds ``lift · 64 τ³ (1-τ)³`` to the height: zero value and velocity at
    both ends, so continuity is kept, while a foot re-planned just after lift-off
    still clears the floor instead of sliding to its new landing.
    """

    p0: np.ndarray  # (4,)
    v0: np.ndarray  # (4,) per second
    p1: np.ndarray  # (4,)
    t0: float  # [s]
    t1: float  # [s]
    lift: float = 0.0  # [m]

    @classmethod
    def toward(
        cls,
        p0: np.ndarray,
        v0: np.ndarray,
        p1: np.ndarray,
        t0: float,
        t1: float,
        lift_height: float,
    ) -> CubicSegment:
        """The re-plan segment whose height peaks near ``lift_height`` above the landing.

        Only a foot still rising (or at rest) gets the lift; one already coming down
        lands along the plain cubic.
        """
        rising = float(v0[2]) >= 0.0
        lift = max(0.0, lift_height - max(0.0, float(p0[2] - p1[2]))) if rising else 0.0
        return cls(p0, v0, p1, t0, t1, lift)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Pose (x, y, z, yaw) and its rate at ``t`` (clamped to [t0, t1])."""
        duration = self.t1 - self.t0
        tau = min(max((t - self.t0) / duration, 0.0), 1.0)
        h00 = 2 * tau**3 - 3 * tau**2 + 1
        h10 = tau**3 - 2 * tau**2 + tau
        h01 = -2 * tau**3 + 3 * tau**2
        dh00 = (6 * tau**2 - 6 * tau) / duration
        dh10 = (3 * tau**2 - 4 * tau + 1) / duration
        dh01 = (-6 * tau**2 + 6 * tau) / duration
        pose = h00 * self.p0 + h10 * duration * self.v0 + h01 * self.p1
        rate = dh00 * self.p0 + dh10 * duration * self.v0 + dh01 * self.p1
        if self.lift:
            pose[2] += 64.0 * self.lift * tau**3 * (1.0 - tau) ** 3
            rate[2] += 192.0 * self.lift * tau**2 * (1.0 - tau) ** 2 * (1.0 - 2.0 * tau) / duration
        if pose[2] < self.p1[2]:  # never below the landing height (no digging into the floor)
            pose[2], rate[2] = self.p1[2], 0.0
        return pose, rate


class FootTrajectory:
    """A foot's (x, y, z, yaw) over time: a chain of segments, each valid from its start time.

    Args:
        pose_xyz_yaw: The initial resting pose (x, y, z, yaw) [m, rad].
    """

    def __init__(self, pose_xyz_yaw: np.ndarray) -> None:
        self._starts: list[float] = [-np.inf]
        self._segments: list[Stance | MinJerkSwing | CubicSegment] = [
            Stance(np.asarray(pose_xyz_yaw, dtype=float))
        ]

    def _append(self, t: float, segment: Stance | MinJerkSwing | CubicSegment) -> None:
        while self._starts and self._starts[-1] >= t and len(self._starts) > 1:
            self._starts.pop()
            self._segments.pop()
        self._starts.append(t)
        self._segments.append(segment)

    def add_swing(self, t0: float, t1: float, end_xyz_yaw: np.ndarray, height: float) -> None:
        """Swing from the pose at ``t0`` to ``end_xyz_yaw`` at ``t1``, then rest there."""
        check_finite("swing times", (t0, t1))
        if t1 <= t0:
            raise PlanError(f"a swing must land after it lifts off; got t0={t0}, t1={t1}")
        start, _ = self.sample(t0)
        end = np.asarray(end_xyz_yaw, dtype=float)
        self._append(t0, MinJerkSwing(start, end, t0, t1, height))
        self._append(t1, Stance(end))

    def replan(
        self, t: float, t_land: float, end_xyz_yaw: np.ndarray, lift_height: float = 0.0
    ) -> CubicSegment:
        """From ``t`` on, go to ``end_xyz_yaw`` landing at ``t_land`` with a cubic spline.

        Position and velocity are continuous at ``t``; segments after ``t`` are dropped.
        With ``lift_height`` [m] the foot clears the floor by about that much on its
        way (see :class:`CubicSegment`).

        Returns:
            The new cubic segment (for checking its speed).
        """
        check_finite("replan times", (t, t_land))
        if t_land <= t:
            raise PlanError(
                f"a re-planned swing must land after the re-plan time; got t={t}, t_land={t_land}"
            )
        p0, v0 = self.sample(t)
        end = np.asarray(end_xyz_yaw, dtype=float)
        seg = CubicSegment.toward(p0, v0, end, t, t_land, lift_height)
        self._append(t, seg)
        self._append(t_land, Stance(end))
        return seg

    def hold(self, t: float) -> None:
        """From ``t`` on, rest where the foot is at ``t`` (drops later segments)."""
        pose, _ = self.sample(t)
        self._append(t, Stance(pose))

    def segment_at(self, t: float) -> Stance | MinJerkSwing | CubicSegment:
        """The segment in force at ``t``."""
        i = bisect.bisect_right(self._starts, t) - 1
        return self._segments[i]

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Pose (x, y, z, yaw) and its rate at ``t``."""
        return self.segment_at(t).sample(t)

    def last_swing(self, t: float) -> tuple[float, float] | None:
        """(lift-off, landing) times [s] of the latest swing begun by ``t``; None if none.

        A swing re-planned in the air (a cubic segment right after a swing) counts
        from the original lift-off.
        """
        i = bisect.bisect_right(self._starts, t) - 1
        while i >= 0 and isinstance(self._segments[i], Stance):
            i -= 1
        if i < 0:
            return None
        t1 = self._segments[i].t1
        while i > 0 and not isinstance(self._segments[i - 1], Stance):
            i -= 1
        return self._segments[i].t0, t1

    def distance_to_landing(self, t1: float, xy: np.ndarray) -> float:
        """Horizontal distance [m] from ``xy`` [m] to where the foot lands at ``t1`` [s]."""
        land = self.sample(t1 + 1e-9)[0]
        return math.hypot(float(xy[0] - land[0]), float(xy[1] - land[1]))

    def is_swinging(self, t: float) -> bool:
        """Whether the foot is off its rest pose at ``t``."""
        return not isinstance(self.segment_at(t), Stance)

    def peak_rate(self, t0: float, t1: float, n: int = 50) -> np.ndarray:
        """Largest |rate| per coordinate over [t0, t1] (sampled), (4,)."""
        ts = np.linspace(t0, t1, n)
        return np.max(np.abs([self.sample(t)[1] for t in ts]), axis=0)
