"""``map2d``: the previous method (constant timing): T_s1 stays the original landing.

s1 is the shortest step admissible by the x criterion with the landing time
unchanged (T_s1 = the original single support), at the same permissible error
V_L as ``map3d`` (the paper's Fig. 8 dashed line). The previous method has no y
criterion; whether that T_s1 passes it is reported, not enforced.
"""

from __future__ import annotations

import math
from typing import Any

from hrpstop.maps.decision import nearest_on_grid, shortest_on_grid
from hrpstop.maps.online import command_phase
from hrpstop.stopping.methods import (
    StepChoice,
    original_step,
    register_method,
)
from hrpstop.stopping.methods.map3d import Map3dMethod


@register_method("map2d")
class Map2dMethod(Map3dMethod):
    """Constant landing time, shortest admissible step (the 2-D criteria map).

    It loads the same criteria map as ``map3d`` (its constant-timing intervals).
    """

    def choose(
        self, controller: Any, step_index: int, s1_request: float | None = None
    ) -> StepChoice:
        """Shortest admissible s1 at the original landing time."""
        cmap = self.map
        tc = command_phase(controller.generator, controller.plan, step_index)
        i = cmap.tc_index(tc)
        lo, hi = float(cmap.lo_const[i]), float(cmap.hi_const[i])
        _, ts1 = original_step(controller, step_index)
        j = cmap.ts1_index(i, min(ts1, float(cmap.ts1_grid(i)[-1])))
        details = {
            "tc_grid": float(cmap.tc[i]),
            "s1_interval": [lo, hi] if math.isfinite(lo) and math.isfinite(hi) else None,
            "vl": cmap.config.vl_x,
            "y_admissible": bool(cmap.y_mask[i, j]),
        }
        s1 = shortest_on_grid(lo, hi, cmap.s1)
        if math.isnan(s1):
            return StepChoice(float("nan"), ts1, "none", False, None, details)
        nearest = None
        if s1_request is not None:
            nearest = nearest_on_grid(s1_request, lo, hi, cmap.s1)
            s1 = nearest
        return StepChoice(float(s1), ts1, "constant_ts1", True, nearest, details)

    def describe(self) -> dict[str, Any]:
        """The map file."""
        return {"method": self.name, "map": self.map_path}
