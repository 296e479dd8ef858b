"""Piecewise-linear ZMP references that can be sampled, previewed and spliced."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hrpstop.errors import PlanError

__all__ = ["ZmpReference"]

_SPLICE_EPS = 1e-9  # [s], far below any control period


@dataclass(frozen=True, eq=False)
class ZmpReference:
    """A ZMP reference in the world frame, linear between knots, constant outside.

    Attributes:
        times: Knot times [s], strictly increasing, (K,).
        points_in_world: Knot ZMP positions (x, y) [m], (K, 2).
    """

    times: np.ndarray
    points_in_world: np.ndarray

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float)
        points = np.asarray(self.points_in_world, dtype=float).reshape(-1, 2)
        if times.ndim != 1 or times.size == 0 or times.size != points.shape[0]:
            raise PlanError(
                f"a ZMP reference needs as many knot times as points; got {times.shape} times "
                f"and {points.shape[0]} points"
            )
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(points))):
            raise PlanError("ZMP reference knots must be finite numbers")
        if np.any(np.diff(times) <= 0.0):
            bad = int(np.argmax(np.diff(times) <= 0.0))
            raise PlanError(
                f"ZMP reference knot times must strictly increase; knot {bad + 1} at "
                f"t={times[bad + 1]:.6g} s does not come after t={times[bad]:.6g} s"
            )
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "points_in_world", points)

    @classmethod
    def constant(cls, point_in_world: np.ndarray, time: float = 0.0) -> ZmpReference:
        """A reference that stays at one point [m]."""
        return cls(np.array([time]), np.asarray(point_in_world, dtype=float)[None, :2])

    @property
    def end_time(self) -> float:
        """Time of the last knot [s]; the reference is constant afterwards."""
        return float(self.times[-1])

    def sample(self, t: np.ndarray | float) -> np.ndarray:
        """ZMP reference at times ``t`` [s]: (2,) for a scalar, (T, 2) for an array."""
        t_arr = np.asarray(t, dtype=float)
        out = np.stack(
            [
                np.interp(t_arr, self.times, self.points_in_world[:, 0]),
                np.interp(t_arr, self.times, self.points_in_world[:, 1]),
            ],
            axis=-1,
        )
        return out

    def sample_ticks(self, start_tick: int, n: int, dt: float) -> np.ndarray:
        """Samples at ticks start_tick .. start_tick+n-1 of period ``dt``, (n, 2)."""
        return self.sample((start_tick + np.arange(n)) * dt)

    def spliced(self, time: float, future: ZmpReference) -> ZmpReference:
        """This reference up to ``time``, then ``future`` from ``time`` on.

        The value at ``time`` is the future's (a swap takes effect at that
        instant); knots of ``self`` before it are kept, so the past is unchanged.
        """
        before = time - _SPLICE_EPS
        keep = self.times < before
        fut = future.times > time
        old_now, new_now = self.sample(before), future.sample(time)
        # A knot just before the swap keeps the past exactly as it was even when
        # the swap makes the reference jump.
        times = np.concatenate([self.times[keep], [before, time], future.times[fut]])
        points = np.concatenate(
            [self.points_in_world[keep], old_now[None], new_now[None], future.points_in_world[fut]]
        )
        return ZmpReference(times, points)
