"""ZMP modification criteria maps (paper Sec. III), exact at full resolution, and online criteria.

Modules: :mod:`~hrpstop.maps.config` (parameters), :mod:`~hrpstop.maps.responses`
(the linear response tables), :mod:`~hrpstop.maps.kernel` (exact per-cell
intervals), :mod:`~hrpstop.maps.build` (the maps), :mod:`~hrpstop.maps.brute`
(brute-force reference), :mod:`~hrpstop.maps.decision` (the Fig. 11 choice),
:mod:`~hrpstop.maps.online` (criteria from the live controller state),
:mod:`~hrpstop.maps.io` (map files) and :mod:`~hrpstop.viz.map_plots` (figures).
"""

from hrpstop.maps.build import CriteriaMap, MapBuilder, build_map
from hrpstop.maps.config import GridSpec, MapConfig
from hrpstop.maps.decision import AdmissibleSet, StopDecision, choose

__all__ = [
    "AdmissibleSet",
    "CriteriaMap",
    "GridSpec",
    "MapBuilder",
    "MapConfig",
    "StopDecision",
    "build_map",
    "choose",
]
