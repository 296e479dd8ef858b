"""The stop ending: what follows the modified step, as one value.

A stop replaces the step in single support at the command by a modified step
(length s1, landing at T_s1). The *ending* says how the walk then comes to rest,
and everything that depends on it reads the same :class:`StopEnding`: the plan
edit (:meth:`hrpstop.pattern.gait.FootstepPlan.with_stop`), the maps' analytic
stop geometry (:class:`hrpstop.maps.responses.StopGeometry`) and tick counts
(:class:`hrpstop.maps.config.MapConfig`), the stop methods and the stop
controller. The map configuration owns it; a map built for one ending is run
with that ending.

* ``close``: the ZMP transfers to the new foot in ``double_support``; the
  trailing foot then closes alongside it in ``closing_single_support``; the ZMP
  moves in ``double_support`` to the feet midpoint.

Its timings are the robot's gait (:meth:`StopEnding.for_walk`: the gait's double
support, and its single support for the closing step) wherever a walk is known;
the paper's (0.1 s, 0.8 s) otherwise. For kairo and TALOS the two are the same.
* ``direct``: the ZMP goes from the support foot straight to the feet midpoint
  in ``double_support`` after landing; the feet stay where they are.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

from hrpstop.constants import PAPER_DOUBLE_SUPPORT, PAPER_SINGLE_SUPPORT
from hrpstop.errors import ConfigError, check_finite, check_positive

__all__ = ["ENDING_KINDS", "EndingKind", "StopEnding"]

EndingKind = Literal["close", "direct"]
ENDING_KINDS: tuple[str, ...] = ("close", "direct")


@dataclass(frozen=True)
class StopEnding:
    """How a stop ends after the modified step (see the module docstring)."""

    kind: str = "close"  # "close" or "direct"
    double_support: float = PAPER_DOUBLE_SUPPORT  # [s] each double support of the ending
    closing_single_support: float = PAPER_SINGLE_SUPPORT  # [s] the closing step ("close")

    def __post_init__(self) -> None:
        if self.kind not in ENDING_KINDS:
            raise ConfigError(f"ending kind={self.kind!r}; valid: {', '.join(ENDING_KINDS)}")
        for name in ("double_support", "closing_single_support"):
            check_finite(name, getattr(self, name))
            check_positive(name, getattr(self, name))

    @classmethod
    def for_walk(cls, walk: Any, kind: str = "close") -> StopEnding:
        """The ending of ``kind`` in the gait of ``walk`` (a ``WalkParams``).

        Its double supports are the gait's, and so is its closing step's single
        support: a robot whose gait has a 0.5 s single support is not asked to hold
        one foot for the paper's 0.8 s at the end of every stop. With the paper's
        gait (kairo, TALOS) this is the default ending, field by field.
        """
        return cls(
            kind=kind,
            double_support=float(walk.double_support),
            closing_single_support=float(walk.single_support),
        )

    @classmethod
    def of(cls, value: StopEnding | str | dict[str, Any] | None, walk: Any = None) -> StopEnding:
        """``value`` as a :class:`StopEnding`: itself, a kind name, a dict of fields, or None.

        A kind name or None takes its timings from ``walk`` when one is given
        (:meth:`for_walk`), else the paper's; a dict's missing fields are the paper's.
        """
        if value is None:
            return cls() if walk is None else cls.for_walk(walk)
        if isinstance(value, StopEnding):
            return value
        if isinstance(value, str):
            if walk is not None and value in ENDING_KINDS:
                return cls.for_walk(walk, value)
            return cls(kind=value)
        if isinstance(value, dict):
            known = {f.name for f in dataclasses.fields(cls)}
            unknown = sorted(set(value) - known)
            if unknown:
                raise ConfigError(f"unknown key(s) {unknown} in [ending]; valid: {sorted(known)}")
            return cls(**value)
        raise ConfigError(
            f"ending must be one of {', '.join(ENDING_KINDS)} or a StopEnding, got {value!r}"
        )

    @property
    def duration(self) -> float:
        """From the modified landing until the stop reference is at rest [s]."""
        if self.kind == "direct":
            return self.double_support
        return 2.0 * self.double_support + self.closing_single_support

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of the fields."""
        return dataclasses.asdict(self)
