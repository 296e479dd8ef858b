"""What counts as a fall: one definition for walking, stopping and standing.

A robot has fallen when its waist drops below a fraction of its half-sitting
height, when the waist tilts too far from vertical, or when any geom other than
a sole touches the environment (the floor, a platform: :mod:`hrpstop.sim.environment`).
"""

from __future__ import annotations

from collections.abc import Collection, Iterable
from dataclasses import dataclass

import mujoco

from hrpstop.errors import check_positive
from hrpstop.robots import names

__all__ = ["FallCriteria", "environment_contact_reason", "environment_pairs_reason"]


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


def environment_contact_reason(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    environment: Collection[int],
    sole_geoms: Collection[int],
) -> str | None:
    """Which robot geom other than a sole touches the environment (None: only soles do).

    Args:
        model: The scene.
        data: Its state.
        environment: The ids of the geoms not of the robot (the floor, a platform:
            :attr:`~hrpstop.sim.sensing.FeetSensing.environment_geom_ids`).
        sole_geoms: The sole geoms' ids.
    """
    ncon = data.ncon
    if not ncon:
        return None
    pairs = zip(
        data.contact.geom1[:ncon].tolist(), data.contact.geom2[:ncon].tolist(), strict=True
    )  # a handful of contacts: plain Python beats array calls here
    return environment_pairs_reason(model, pairs, environment, sole_geoms)


def environment_pairs_reason(
    model: mujoco.MjModel,
    pairs: Iterable[tuple[int, int]],
    environment: Collection[int],
    soles: Collection[int],
) -> str | None:
    """:func:`environment_contact_reason` of the contacts' (geom1, geom2) pairs, geom id sets."""
    for g1, g2 in pairs:
        if g1 in environment:
            env, other = g1, g2
        elif g2 in environment:
            env, other = g2, g1
        else:
            continue
        if other not in soles and other not in environment:
            name = model.geom(env).name
            where = "the floor" if name == names.FLOOR_GEOM else (name or f"geom {env}")
            return f"{model.geom(other).name or other} touched {where}"
    return None
