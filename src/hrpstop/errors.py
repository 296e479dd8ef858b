"""The one exception family of hrpstop.

Every error raised on purpose by the package is an :class:`HrpstopError`. Its
subclasses say which stage refused the input; the message says what was wrong
and what would have been valid.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

__all__ = [
    "ConfigError",
    "HrpstopError",
    "MapError",
    "PlanError",
    "RobotError",
    "RobotWarning",
    "SimulationError",
    "check_finite",
    "check_positive",
    "check_range",
]


class HrpstopError(Exception):
    """Base class of every error that hrpstop raises on purpose."""


class ConfigError(HrpstopError, ValueError):
    """A parameter is non-finite, out of range or inconsistent with another."""


class PlanError(HrpstopError, ValueError):
    """A footstep plan or a reference swap is malformed (times overlap, go back, ...)."""


class MapError(HrpstopError):
    """A criteria map file is damaged, foreign, or built for other parameters."""


class RobotError(HrpstopError):
    """A robot name, frame, joint or model file is unknown or unusable."""


class RobotWarning(UserWarning):
    """A robot model was loaded with a repair (e.g. an impossible inertia); the message names it."""


class SimulationError(HrpstopError):
    """The simulation cannot run as asked (bad state, diverged integrator, ...)."""


def check_finite(name: str, value: float | Iterable[float]) -> None:
    """Raise :class:`ConfigError` unless ``value`` (a number or numbers) is finite."""
    values = [value] if isinstance(value, int | float) else list(value)
    for v in values:
        if not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v):
            raise ConfigError(f"{name}={value!r} is not a finite number")


def check_positive(name: str, value: float) -> None:
    """Raise :class:`ConfigError` unless ``value`` is a finite number > 0."""
    check_finite(name, value)
    if value <= 0:
        raise ConfigError(f"{name}={value!r} must be > 0")


def check_range(name: str, value: float, low: float, high: float) -> None:
    """Raise :class:`ConfigError` unless ``low <= value <= high``."""
    check_finite(name, value)
    if not low <= value <= high:
        raise ConfigError(f"{name}={value!r} is outside the valid range [{low}, {high}]")
