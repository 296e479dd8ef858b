"""The emergent stop in MuJoCo (paper Sec. III, Fig. 11).

Modules: :mod:`~hrpstop.stopping.methods` (stop methods by name: ``map3d``,
``map2d`` (the paper's previous method, Fig. 4), ``constant-timing``, ``online``,
``online-estimated``, ``finish-step``, ...), :mod:`~hrpstop.stopping.controller`
(the stop controller: single/double support, landing soon, repeated commands),
:mod:`~hrpstop.stopping.mapcache` (criteria maps cached on disk),
:mod:`~hrpstop.stopping.injector` (when the command comes),
and :mod:`~hrpstop.stopping.obstacle` (an obstacle and a rangefinder in the scene).
Trials that run a stop in MuJoCo are in :mod:`hrpstop.runs`.
"""

from hrpstop.stopping.controller import StopController, StopOutcome
from hrpstop.stopping.methods import MethodContext, StepChoice, StopMethod, get_method, list_methods

__all__ = [
    "MethodContext",
    "StepChoice",
    "StopController",
    "StopMethod",
    "StopOutcome",
    "get_method",
    "list_methods",
]
