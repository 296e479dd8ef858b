"""``forced``: the step is given (s1, T_s1); the criteria map only says what it thinks of it.

No choice is made: the stop controller is handed the given step length s1 [m]
and landing time T_s1 [s, on the step's phase clock], as in a physics experiment
on a map cell. The map's verdict on that cell (admissible or not, the admissible
s1 interval at that T_s1, the signed distance to its nearest boundary) is
reported in the choice's details, so a forced trial says both what the map
predicted and what the physics did (:mod:`hrpstop.robustness.validation`).

The landing-soon rule of the stop controller still applies: a T_s1 the swing
foot cannot make within its joint speed limits keeps the original step, and
the outcome says so (``landing_soon``).
"""

from __future__ import annotations

import copy
import math
from typing import Any

from hrpstop.errors import ConfigError, MapError
from hrpstop.maps.online import command_phase
from hrpstop.stopping.methods import MethodContext, StepChoice, StopMethod, register_method
from hrpstop.stopping.methods.map3d import load_context_map

__all__ = ["ForcedMethod", "map_verdict"]


def map_verdict(cmap: Any, tc: float, s1: float, ts1: float) -> dict[str, Any]:
    """The map's verdict on the stop (s1 [m], T_s1 [s]) commanded at phase ``tc`` [s].

    At the grid t_c and T_s1 nearest the given ones, by the criteria themselves:
    ``admissible`` (the y criterion admits T_s1 and s1 lies in the exact x
    interval), ``s1_interval`` (that exact [lo, hi], or None), ``inside`` (the
    signed distance from s1 to its nearest end [m], positive inside; None without
    an interval), ``y_admissible``, ``in_grid`` (s1 within the map's s1 grid: a
    map decision only ever takes grid values), and the grid cell used
    (``tc_grid``, ``ts1_grid``). Outside the map's t_c or T_s1 range:
    ``admissible`` False and ``outside`` says why.
    """
    try:
        i = cmap.tc_index(tc)
        j = cmap.ts1_index(i, ts1)
    except MapError as error:
        return {"admissible": False, "outside": str(error), "s1_interval": None, "inside": None}
    lo, hi = float(cmap.x_lo[i, j]), float(cmap.x_hi[i, j])
    y_ok = bool(cmap.y_mask[i, j])
    has = math.isfinite(lo) and math.isfinite(hi)
    inside = min(s1 - lo, hi - s1) if has else None
    return {
        "admissible": bool(y_ok and inside is not None and inside >= 0.0),
        "s1_interval": [lo, hi] if has else None,
        "inside": inside,
        "y_admissible": y_ok,
        "in_grid": bool(cmap.s1[0] <= s1 <= cmap.s1[-1]),
        "tc_grid": float(cmap.tc[i]),
        "ts1_grid": float(cmap.ts1_grid(i)[j]),
        "vl": float(cmap.config.vl_x),
    }


@register_method("forced")
class ForcedMethod(StopMethod):
    """The given step, with the criteria map's verdict on it.

    ``context.forced`` holds (s1 [m], T_s1 [s]); :meth:`with_step` gives the same
    prepared method (the same map) for another step.

    Raises:
        ConfigError: No step given, or a non-finite s1 or a T_s1 that is not > 0.
    """

    def __init__(self, context: MethodContext) -> None:
        super().__init__(context)
        if context.forced is None:
            raise ConfigError(
                "the forced stop method needs its step: s1 [m] and T_s1 [s] "
                "(hrpstop stop --s1 M --ts1 S, or TrialSpec(s1_request=..., ts1_request=...))"
            )
        self.s1, self.ts1 = _checked(*context.forced)
        self.map, self.map_path = load_context_map(context)
        self.ending = self.map.config.ending  # the ending its verdicts assume

    def with_step(self, s1: float, ts1: float) -> ForcedMethod:
        """This method (its map shared) forcing (s1 [m], T_s1 [s]) instead."""
        other = copy.copy(self)
        other.s1, other.ts1 = _checked(s1, ts1)
        return other

    def choose(
        self, controller: Any, step_index: int, s1_request: float | None = None
    ) -> StepChoice:
        """The given step; ``admissible`` is the map's verdict on it."""
        tc = command_phase(controller.generator, controller.plan, step_index)
        verdict = map_verdict(self.map, tc, self.s1, self.ts1)
        return StepChoice(self.s1, self.ts1, "forced", verdict["admissible"], None, verdict)

    def describe(self) -> dict[str, Any]:
        """The forced step and the map that judges it."""
        return {"method": self.name, "s1": self.s1, "ts1": self.ts1, "map": self.map_path}


def _checked(s1: float, ts1: float) -> tuple[float, float]:
    s1, ts1 = float(s1), float(ts1)
    if not math.isfinite(s1) or not (math.isfinite(ts1) and ts1 > 0.0):
        raise ConfigError(
            f"forced step s1={s1!r} m, T_s1={ts1!r} s; valid: a finite s1 and a T_s1 > 0 "
            "on the step's phase clock (after the command)"
        )
    return s1, ts1
