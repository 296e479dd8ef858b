"""Robustness of the stop under disturbances: Monte Carlo trials, on a pool or on Dask.

Modules: :mod:`~hrpstop.robustness.spec` (disturbance distributions,
``push=U(0,30),friction=U(0.4,1.0),ft_noise=5``),
:mod:`~hrpstop.robustness.montecarlo` (seeded, paired, resumable trials),
:mod:`~hrpstop.robustness.backends` (inline, process pool, Dask scheduler),
:mod:`~hrpstop.robustness.wilson` (Wilson score intervals),
:mod:`~hrpstop.robustness.summary` (tables, report) and
:mod:`~hrpstop.viz.robustness_plots` (success against push).
"""

from hrpstop.robustness.backends import SchedulerError
from hrpstop.robustness.montecarlo import MonteCarloConfig, OutputFolderError, run_montecarlo
from hrpstop.robustness.spec import DisturbanceSpec, parse_spec
from hrpstop.robustness.wilson import Rate, wilson_interval

__all__ = [
    "DisturbanceSpec",
    "MonteCarloConfig",
    "OutputFolderError",
    "Rate",
    "SchedulerError",
    "parse_spec",
    "run_montecarlo",
    "wilson_interval",
]
