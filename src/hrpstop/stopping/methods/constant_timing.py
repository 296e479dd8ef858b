"""``constant-timing``: T_s1 unchanged, s1 from the 3-D map's x criterion at its own V_L.

The landing time stays the original one and s1 is the shortest step admissible
by the x criterion there, at the same permissible error V_L as ``map3d``
(``MapConfig.vl_x``; the map's ``lo_const``/``hi_const``). It isolates what
changing the landing time gains: the paper's dashed line of Fig. 8, the
"constant step timing" of Figs. 9 and 10, and Sec. IV's 0.12 m at t_c = 0.5 s
are this curve. The previous method proper, at Fig. 4's larger V_L, is
``map2d``. (Until issue 15, ``map2d`` was this method.)
"""

from __future__ import annotations

from hrpstop.stopping.methods import register_method
from hrpstop.stopping.methods._fixed_landing import FixedLandingMethod


@register_method("constant-timing")
class ConstantTimingMethod(FixedLandingMethod):
    """Constant landing time, shortest step of the 3-D map's x criterion at ``vl_x``."""

    def interval(self, i_tc: int) -> tuple[float, float, float]:
        """The constant-timing admissible s1 at row ``i_tc`` and its V_L, ``vl_x`` [m]."""
        cmap = self.map
        return float(cmap.lo_const[i_tc]), float(cmap.hi_const[i_tc]), float(cmap.config.vl_x)
