"""Paper reproduction: the experiment scripts' common result format, the runner and the report.

The scripts themselves live in the repository's top-level ``experiments/``
folder (one per paper result, each with ``main(argv)``). This package holds
what they share and what runs them:

* :mod:`~hrpstop.reproduction.results`: :class:`Comparison` (one number, paper
  vs ours), :class:`ExperimentResult` (one script's output) and the output
  layout (``<out>/figures/*.png``, ``<out>/data/*.json``);
* :mod:`~hrpstop.reproduction.runner`: the list of experiments and
  :func:`run_experiments` (``hrpstop experiments run``);
* :mod:`~hrpstop.reproduction.report`: the markdown report (``<out>/report.md``).

The package is named ``reproduction`` (not ``experiments``) so that it never
clashes with the top-level ``experiments/`` folder on ``sys.path``.
"""

from hrpstop.reproduction.results import (
    Comparison,
    ExperimentResult,
    data_dir,
    figures_dir,
    load_result,
    write_result,
)

__all__ = [
    "Comparison",
    "ExperimentResult",
    "data_dir",
    "figures_dir",
    "load_result",
    "write_result",
]
