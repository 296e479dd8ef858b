"""``map2d``: the paper's previous method (Fig. 4): the 2-D criteria map, T_s1 unchanged.

The previous study's map relates the step length to the command time only: the
landing time stays the original one (T_s1 = the single support, the map's
``grid.ts1_2d``) and s1 is the shortest step the x criterion admits there at the
permissible error of Fig. 4, ``MapConfig.vl_2d`` (the map's ``lo_2d``/``hi_2d``).
On HRP-2 that V_L is 0.10 m, twice the 3-D map's 0.05 m. For another robot the
V_L comes from :meth:`hrpstop.runs.spec.TrialSpec.map_config`: twice the robot's
V_L (:data:`hrpstop.maps.config.PREVIOUS_VL_RATIO`, the paper's ratio), so kairo
(V_L 0.05 m) keeps 0.10 m and a 6 cm sole (V_L 0.022 m) gets 0.043 m; the choice
keeps the two methods as far apart as the paper had them, where a fixed 0.10 m
would exceed a small sole itself. The decision's ``details["vl"]`` is the V_L used.

The same landing time at the 3-D map's V_L is ``constant-timing``
(:mod:`hrpstop.stopping.methods.constant_timing`).
"""

from __future__ import annotations

from hrpstop.stopping.methods import register_method
from hrpstop.stopping.methods._fixed_landing import FixedLandingMethod


@register_method("map2d")
class Map2dMethod(FixedLandingMethod):
    """Constant landing time, shortest step of the 2-D criteria map at ``vl_2d`` (Fig. 4)."""

    def interval(self, i_tc: int) -> tuple[float, float, float]:
        """The 2-D map's admissible s1 at row ``i_tc`` and its V_L, ``vl_2d`` [m]."""
        cmap = self.map
        return float(cmap.lo_2d[i_tc]), float(cmap.hi_2d[i_tc]), float(cmap.config.vl_2d)
