"""Find a robot by name: :func:`list_robots` and :func:`get_robot`.

Robots are described lazily (TALOS is converted from its URDF on first use)
and each description is built once per process.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

from hrpstop.errors import RobotError
from hrpstop.robots.description import RobotDescription

__all__ = ["DEFAULT_ROBOT", "get_robot", "list_robots"]

DEFAULT_ROBOT = "kairo"


def _kairo() -> RobotDescription:
    from hrpstop.robots import kairo
    from hrpstop.robots.loading import describe_mjcf

    return describe_mjcf(
        name="kairo",
        title="Kairo, an HRP-2-class humanoid",
        mjcf_path=kairo.KAIRO_MJCF_PATH,
        base_body=kairo.BASE_BODY,
        torso_body=kairo.TORSO_BODY,
        sole=kairo.KAIRO_SOLE,
        gait=kairo.KAIRO_GAIT,
    )


def _talos() -> RobotDescription:
    from hrpstop.robots.talos import talos_description

    return talos_description()


_FACTORIES: dict[str, Callable[[], RobotDescription]] = {
    "kairo": _kairo,
    "talos": _talos,
}


def list_robots() -> list[str]:
    """Names of the available robots, the default robot first."""
    return [DEFAULT_ROBOT, *sorted(n for n in _FACTORIES if n != DEFAULT_ROBOT)]


def get_robot(name: str | RobotDescription | None = None) -> RobotDescription:
    """The description of robot ``name`` (None: :data:`DEFAULT_ROBOT`; a description: itself).

    Raises:
        RobotError: if ``name`` is unknown (the message lists the available
            names) or its model files cannot be found or built.
    """
    if isinstance(name, RobotDescription):
        return name
    return _named_robot(DEFAULT_ROBOT if name is None else name)


@functools.cache
def _named_robot(name: str) -> RobotDescription:
    factory = _FACTORIES.get(name)
    if factory is None:
        raise RobotError(f"unknown robot {name!r}; available robots: {', '.join(list_robots())}")
    return factory()
