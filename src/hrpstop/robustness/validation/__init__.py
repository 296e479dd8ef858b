"""Does the criteria map predict physics? Forced stops across every map boundary, in MuJoCo.

The criteria map certifies a bound V_L on the cart-table ZMP error; whether the
whole-body robot stays on its feet is another question. The validation asks it
cell by cell: for command times t_c across single support and landing times T_s1
across the y-admissible range, it runs ``forced`` stops (:mod:`hrpstop.stopping.
methods.forced`) at step lengths straddling each boundary of the map's admissible
s1 interval, judges each trial by the balance failure rule
(:mod:`hrpstop.runs.judge`), and compares the map's verdict with the physical one.

* :mod:`.config`: :class:`ValidationConfig` and the cells it runs.
* :mod:`.trial`: the worker: one (t_c, T_s1) group of forced stops from a snapshot.
* :mod:`.summary`: the confusion matrix with Wilson intervals, false-safe and
  false-unsafe counts, the physical boundaries next to the map's, and V_L per robot.
* :mod:`.run`: :func:`run_validation`, streaming, resumable, on a process pool or Dask.
"""

from hrpstop.robustness.validation.config import Cell, ValidationConfig, map_cells

# run_validation: hrpstop.robustness.validation.run (imported lazily by the CLI)

__all__ = ["Cell", "ValidationConfig", "map_cells"]
