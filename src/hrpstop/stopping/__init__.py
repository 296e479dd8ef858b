"""The emergent stop in MuJoCo (paper Sec. III, Fig. 11).

Modules: :mod:`~hrpstop.stopping.methods` (stop methods by name: ``map3d``,
``map2d``, ``online``, ``finish-step``), :mod:`~hrpstop.stopping.controller`
(the stop controller: single/double support, landing soon, repeated commands),
:mod:`~hrpstop.stopping.mapcache` (criteria maps cached on disk),
:mod:`~hrpstop.stopping.injector` (when the command comes),
:mod:`~hrpstop.stopping.obstacle` (an obstacle and a rangefinder in the scene),
:mod:`~hrpstop.stopping.runner` (snapshot-able session, the stop run),
:mod:`~hrpstop.stopping.trial` (one trial) and :mod:`~hrpstop.stopping.sweep`
(every command time of a gait cycle, in parallel).
"""

from hrpstop.stopping.controller import StopController, StopOutcome
from hrpstop.stopping.methods import MethodContext, StepChoice, StopMethod, get_method, list_methods
from hrpstop.stopping.trial import TrialResult, run_stop_trial

__all__ = [
    "MethodContext",
    "StepChoice",
    "StopController",
    "StopMethod",
    "StopOutcome",
    "TrialResult",
    "get_method",
    "list_methods",
    "run_stop_trial",
]
