"""The constant-timing stop shared by ``map2d`` and ``constant-timing``: T_s1 unchanged.

Both keep the landing time of the step as planned (T_s1 = the original single
support) and take the shortest s1 the x criterion admits there, from an interval
the criteria map stores per t_c for that landing time. They differ only in the
interval (and so in the permissible error V_L it was computed with); a subclass
names it in :meth:`FixedLandingMethod.interval`.
"""

from __future__ import annotations

import math
from typing import Any

from hrpstop.maps.decision import nearest_on_grid, shortest_on_grid
from hrpstop.maps.online import command_phase
from hrpstop.stopping.methods import StepChoice, original_step
from hrpstop.stopping.methods.map3d import Map3dMethod


class FixedLandingMethod(Map3dMethod):
    """Original landing time, shortest admissible step of one per-t_c interval of the map.

    It loads the same criteria map as ``map3d``. The previous method has no y
    criterion; whether the original T_s1 passes the 3-D map's (at its ``vl_y``)
    is reported in ``details["y_admissible"]``, not enforced.
    """

    def interval(self, i_tc: int) -> tuple[float, float, float]:
        """(lower s1 [m], upper s1 [m], the V_L they hold for [m]) at grid row ``i_tc``."""
        raise NotImplementedError

    def choose(
        self, controller: Any, step_index: int, s1_request: float | None = None
    ) -> StepChoice:
        """Shortest admissible s1 at the original landing time."""
        cmap = self.map
        tc = command_phase(controller.generator, controller.plan, step_index)
        i = cmap.tc_index(tc)
        lo, hi, vl = self.interval(i)
        _, ts1 = original_step(controller, step_index)
        j = cmap.ts1_index(i, min(ts1, float(cmap.ts1_grid(i)[-1])))
        details = {
            "tc_grid": float(cmap.tc[i]),
            "s1_interval": [lo, hi] if math.isfinite(lo) and math.isfinite(hi) else None,
            "vl": vl,
            "ts1_map": cmap.config.grid.ts1_2d,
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
        """The map file and the V_L of the intervals used."""
        return {"method": self.name, "map": self.map_path, "vl": self.interval(0)[2]}
