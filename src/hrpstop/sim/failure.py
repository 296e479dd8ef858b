"""What counts as a fall: one definition for walking, stopping and standing.

A robot has fallen when its waist drops below a fraction of its half-sitting
height, when the waist tilts too far from vertical, or when any geom other than
a sole touches the floor.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable
from dataclasses import dataclass

import mujoco
import numpy as np

from hrpstop.errors import check_positive

__all__ = ["FallCriteria", "floor_contact_reason", "floor_pairs_reason"]


@dataclass(frozen=True)
class FallCriteria:
    """When the robot counts as fallen."""

    min_base_height: float = 0.6  # [1] fraction of the half-sitting waist height
    max_tilt: float = 0.6  # [rad] waist tilt from vertical

    def __post_init__(self) -> None:
        check_positive("min_base_height", self.min_base_height)
        check_positive("max_tilt", self.max_tilt)

    def base_reason(
        self, base_height: float, nominal_base_height: float, tilt: float
    ) -> str | None:
        """Why the waist counts as fallen (None: it does not).

        Args:
            base_height: Waist height above the floor [m].
            nominal_base_height: Its half-sitting height [m].
            tilt: Waist tilt from vertical [rad].
        """
        if base_height < self.min_base_height * nominal_base_height:
            return f"waist at {base_height:.3f} m"
        if tilt > self.max_tilt:
            return f"waist tilted {tilt:.2f} rad"
        return None


def floor_contact_reason(
    model: mujoco.MjModel, data: mujoco.MjData, floor: int, sole_geoms: np.ndarray
) -> str | None:
    """Which non-sole geom touches the floor geom ``floor`` (None: only soles do)."""
    ncon = data.ncon
    if not ncon:
        return None
    pairs = zip(
        data.contact.geom1[:ncon].tolist(), data.contact.geom2[:ncon].tolist(), strict=True
    )  # a handful of contacts: plain Python beats array calls here
    return floor_pairs_reason(model, pairs, floor, set(np.asarray(sole_geoms).tolist()))


def floor_pairs_reason(
    model: mujoco.MjModel, pairs: Iterable[tuple[int, int]], floor: int, soles: Collection[int]
) -> str | None:
    """:func:`floor_contact_reason` of the contacts' (geom1, geom2) pairs and the sole geom ids."""
    for g1, g2 in pairs:
        other = g2 if g1 == floor else g1 if g2 == floor else None
        if other is not None and other not in soles:
            return f"{model.geom(other).name or other} touched the floor"
    return None
