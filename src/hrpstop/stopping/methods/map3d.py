"""``map3d``: the paper's method, the 3-D criteria map (Fig. 11).

T_s1 comes from the y criterion (max(T_s1) before t_f, min(T_s1) from t_f on)
and s1 is the shortest admissible step of the x map at that T_s1 (or the
admissible s1 nearest a requested foothold). The map is built once for the
controller's actual preview parameters and the walk, and cached on disk
(:mod:`hrpstop.stopping.mapcache`); the lookup is at the grid t_c nearest the
actual phase of the command.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from hrpstop.constants import PAPER_REPLAN_TIME
from hrpstop.errors import ConfigError
from hrpstop.maps.config import MapConfig, gait_map_config
from hrpstop.stopping.methods import MethodContext, StepChoice, StopMethod, register_method

# [s] earliest landing after the command a decision may ask for (the paper's re-planned
# swing "stops after 0.1 s", Sec. III-A); the stop controller keeps the original step
# of a landing sooner than this.
MIN_LEAD = PAPER_REPLAN_TIME


def decide_reachable(
    criteria: Any,
    controller: Any,
    step_index: int,
    s1_request: float | None,
    cart: Any = None,
) -> StepChoice:
    """Fig. 11 on ``criteria`` (a map or online criteria), with a reachable landing time.

    Late in single support the y criterion's min(T_s1) can be the command instant
    itself: a landing no swing foot can make. When the rule's T_s1 is less than
    :data:`MIN_LEAD` after the command, the candidates become the y-admissible T_s1
    at least that far ahead, plus the original landing time (the swing is already
    on its way there), and the one with the shortest admissible step is taken
    (rule ``shortest_reachable``). Whether the swing can make it within its joint
    limits is the stop controller's landing-soon check.

    ``cart`` (a :class:`hrpstop.maps.cart_state.CartState`, online criteria only)
    is the state the criteria start from instead of the generator's.
    """
    import math

    from hrpstop.maps.build import CriteriaMap
    from hrpstop.maps.online import command_phase, decide_stop

    gen, plan = controller.generator, controller.plan
    d = decide_stop(criteria, gen, plan, step_index, s1_request, cart=cart)
    tc = command_phase(gen, plan, step_index)
    rule = d.rule
    if d.ts1 is not None and d.ts1 - tc < MIN_LEAD - 1e-9:
        if isinstance(criteria, CriteriaMap):
            adm = criteria.admissible_set(tc)
        else:
            adm = criteria.admissible_set(gen, plan, step_index, cart=cart)
        step = plan.steps[step_index]
        t0 = step.landing_time - step.liftoff_time
        best, best_j = math.inf, None
        for j in np.flatnonzero(adm.y_ok):
            lead = adm.ts1[j] - adm.tc
            if lead < MIN_LEAD - 1e-9 and abs(adm.ts1[j] - t0) > 1e-6:
                continue
            s1 = adm.shortest(int(j))
            if math.isfinite(s1) and s1 < best:
                best, best_j = s1, int(j)
        if best_j is not None:
            d = decide_stop(
                criteria, gen, plan, step_index, s1_request, ts1=float(adm.ts1[best_j]), cart=cart
            )
            rule = "shortest_reachable"
    details = d.to_dict()
    if d.s1 is None or d.ts1 is None:
        return StepChoice(float("nan"), float("nan"), d.rule, False, None, details)
    s1 = d.s1 if s1_request is None or d.s1_nearest is None else d.s1_nearest
    return StepChoice(float(s1), float(d.ts1), rule, d.admissible, d.s1_nearest, details)


def map_config(context: MethodContext) -> MapConfig:
    """The map parameters of ``context``: its ``map_config``, else the paper's V_L for its gait.

    Raises:
        ConfigError: ``context.map_config`` is for another controller or walk.
    """
    if context.map_config is None:
        return gait_map_config(context.controller_params, context.walk, ending=context.ending)
    cfg = context.map_config
    if not isinstance(cfg, MapConfig):
        raise ConfigError(f"MethodContext.map_config must be a MapConfig, got {type(cfg)}")
    same_walk = dataclasses.replace(cfg.walk, n_steps=context.walk.n_steps) == context.walk
    if cfg.controller != context.controller_params or not same_walk:
        raise ConfigError(
            "MethodContext.map_config is for another controller or walk than the context's; "
            "build it with TrialSpec.map_config()"
        )
    return cfg


def load_context_map(context: MethodContext):
    """The criteria map for ``context``: its ``map_path`` or the disk cache; and its path."""
    from hrpstop.maps.io import load_map
    from hrpstop.stopping.mapcache import cached_map

    if context.map_path is not None:
        cmap = load_map(context.map_path, controller=context.controller_params, walk=context.walk)
        if context.ending is not None and cmap.config.ending != context.ending:
            raise ConfigError(
                f"the map {context.map_path} was built for the ending {cmap.config.ending}, "
                f"the trial asks for {context.ending}; build a map for that ending "
                "(hrpstop map build --ending ...) or leave the ending to the map"
            )
        return cmap, context.map_path
    cmap, path, _ = cached_map(map_config(context), context.cache_dir)
    return cmap, str(path)


@register_method("map3d")
class Map3dMethod(StopMethod):
    """The 3-D ZMP modification criteria map (this paper)."""

    def __init__(self, context: MethodContext) -> None:
        super().__init__(context)
        self.map, self.map_path = load_context_map(context)
        self.ending = self.map.config.ending  # what its criteria assumed

    def choose(
        self, controller: Any, step_index: int, s1_request: float | None = None
    ) -> StepChoice:
        """Fig. 11 on the map at the command's actual phase."""
        return decide_reachable(self.map, controller, step_index, s1_request)

    def describe(self) -> dict[str, Any]:
        """The map file and its limit time t_f."""
        return {
            "method": self.name,
            "map": self.map_path,
            "t_f": self.map.t_f,
            "ending": self.ending.kind,
        }
