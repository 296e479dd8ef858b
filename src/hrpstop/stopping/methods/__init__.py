"""Stop methods by name: how a stop command in single support picks the step (s1, T_s1).

Every module of this package (other than those starting with ``_``) defines one
method and registers it with :func:`register_method`; :func:`get_method` finds it
by name, and its error lists the valid names. A new method (e.g. a
``capture-point`` stop) is one new file here::

    @register_method("capture-point")
    class CapturePointMethod(StopMethod):
        def choose(self, controller, step_index, s1_request=None) -> StepChoice: ...

The stop controller (:mod:`hrpstop.stopping.controller`) calls a method only in
single support; double support, repeated commands and the landing-soon rule are
handled there, the same for every method.
"""

from __future__ import annotations

import importlib
import pkgutil
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

from hrpstop.errors import ConfigError
from hrpstop.pattern.ending import StopEnding
from hrpstop.pattern.gait import WalkParams

__all__ = [
    "MethodContext",
    "StepChoice",
    "StopMethod",
    "get_method",
    "list_methods",
    "original_step",
    "register_method",
]

_REGISTRY: dict[str, type[StopMethod]] = {}
_LOADED = False


@dataclass(frozen=True)
class MethodContext:
    """What a method may prepare from: the walk and the controller it will stop.

    Attributes:
        walk: The walk being followed (the steady gait a map is built for).
        controller_params: The walking controller's preview parameters
            (:class:`hrpstop.pattern.preview.PreviewParams`).
        map_path: Use this criteria-map file instead of the on-disk cache.
        cache_dir: Folder of the map cache (default: the hrpstop cache).
        ending: The stop ending to run and to build criteria for (None: a map
            file's own ending, else the default ``close``). A map file built for
            another ending is refused.
        map_config: The criteria map's parameters for the methods that build one
            (a :class:`hrpstop.maps.config.MapConfig` for ``walk`` and
            ``controller_params``, with the robot's V_L and t_c grid; see
            :meth:`hrpstop.runs.spec.TrialSpec.map_config`). None: the paper's
            V_L and a grid over ``walk``'s single support.
        forced: (s1 [m], T_s1 [s]) of the ``forced`` method (None for the others).
    """

    walk: WalkParams
    controller_params: Any
    map_path: str | None = None
    cache_dir: str | None = None
    ending: StopEnding | None = None
    map_config: Any = None
    forced: tuple[float, float] | None = None


@dataclass(frozen=True)
class StepChoice:
    """The modified step a method chose for a command in single support.

    Attributes:
        s1: Step length from the support foot [m].
        ts1: Landing time on the step's phase clock [s].
        rule: Which rule chose it (e.g. ``"max_ts1"``, ``"min_ts1"``, ``"finish_step"``).
        admissible: Whether the criteria admit (s1, T_s1) (True for methods without criteria).
        s1_nearest: Admissible s1 nearest a requested foothold [m], if one was asked.
        details: Method-specific facts (t_f, the admissible interval, ...), JSON-ready.
    """

    s1: float
    ts1: float
    rule: str
    admissible: bool = True
    s1_nearest: float | None = None
    details: dict[str, Any] = field(default_factory=dict)


def original_step(controller: Any, step_index: int) -> tuple[float, float]:
    """(s1 [m], T_s1 [s]) of the step as planned: length from the support foot, landing phase."""
    plan = controller.plan
    step = plan.steps[step_index]
    s1, _ = plan.support_pose(step_index).relative(step.target)
    return float(s1), float(step.landing_time - step.liftoff_time)


class StopMethod(ABC):
    """A way to choose the stop step.

    Args:
        context: The walk and controller to prepare for (criteria maps, gains).
    """

    name: ClassVar[str] = ""

    def __init__(self, context: MethodContext) -> None:
        self.context = context
        #: The ending the chosen step is followed by: what the criteria assumed.
        self.ending = StopEnding.of(context.ending, context.walk)

    @abstractmethod
    def choose(
        self, controller: Any, step_index: int, s1_request: float | None = None
    ) -> StepChoice:
        """The step to take now, commanded in the single support of ``step_index``.

        Args:
            controller: The :class:`hrpstop.control.walking.WalkingController` at the command tick.
            step_index: The step in single support.
            s1_request: A wished foothold [m] (methods with criteria take the nearest
                admissible s1; others may ignore it).
        """

    def describe(self) -> dict[str, Any]:
        """Facts about the prepared method (map file, t_f, ...), JSON-ready."""
        return {"method": self.name}


def register_method(name: str):
    """Class decorator: register a :class:`StopMethod` subclass under ``name``."""

    def deco(cls: type[StopMethod]) -> type[StopMethod]:
        if name in _REGISTRY and _REGISTRY[name] is not cls:
            raise ConfigError(f"stop method {name!r} is registered twice")
        cls.name = name
        _REGISTRY[name] = cls
        return cls

    return deco


def _load_builtin() -> None:
    global _LOADED
    if _LOADED:
        return
    _LOADED = True
    package = importlib.import_module(__name__)
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda i: i.name):
        if not info.name.startswith("_"):
            importlib.import_module(f"{__name__}.{info.name}")


def list_methods() -> tuple[str, ...]:
    """Registered method names, in a stable order.

    The paper's (``map3d``) first, then the previous method it compares against
    (``map2d``, Fig. 4 at V_L = ``vl_2d``), the same timing at map3d's V_L
    (``constant-timing``), the online criteria (on the generator's state, then on
    the estimated one) and the naive baseline; then the others by name.
    """
    _load_builtin()
    order = ("map3d", "map2d", "constant-timing", "online", "online-estimated", "finish-step")
    known = [n for n in order if n in _REGISTRY]
    return tuple(known + sorted(n for n in _REGISTRY if n not in order))


def get_method(name: str, context: MethodContext) -> StopMethod:
    """The method ``name``, prepared for ``context``.

    Raises:
        ConfigError: If no method has that name (the message lists the valid ones).
    """
    _load_builtin()
    if name not in _REGISTRY:
        raise ConfigError(f"unknown stop method={name!r}; valid: {', '.join(list_methods())}")
    return _REGISTRY[name](context)
