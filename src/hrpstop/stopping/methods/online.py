"""``online``: the Fig. 11 choice on criteria computed from the actual state.

The same exact criteria as the map, evaluated at the command tick for the
pattern generator's cart state and the plan actually followed (no steady-walk
assumption, exact command phase). ``online-estimated``
(:mod:`hrpstop.stopping.methods.online_estimated`) takes the robot's estimated
state instead of the generator's. t_f is not a fixed number here: of max(T_s1) and
min(T_s1) the one with the shorter admissible step is taken.
"""

from __future__ import annotations

from typing import Any

from hrpstop.stopping.methods import MethodContext, StepChoice, StopMethod, register_method
from hrpstop.stopping.methods.map3d import decide_reachable, map_config


@register_method("online")
class OnlineMethod(StopMethod):
    """Criteria from the live controller state (:class:`hrpstop.maps.online.OnlineCriteria`)."""

    def __init__(self, context: MethodContext) -> None:
        from hrpstop.maps.online import OnlineCriteria

        super().__init__(context)
        self.criteria = OnlineCriteria(map_config(context))
        self.ending = self.criteria.config.ending

    def choose(
        self, controller: Any, step_index: int, s1_request: float | None = None
    ) -> StepChoice:
        """Fig. 11 on the online criteria."""
        return decide_reachable(self.criteria, controller, step_index, s1_request)
