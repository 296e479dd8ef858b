"""Stage 7, seeing a run: Rerun recordings, matplotlib figures and MuJoCo filmstrips.

Modules: :mod:`~hrpstop.viz.recording` (Rerun recorder, an observer of the run
loop), :mod:`~hrpstop.viz.plots` (ZMP against the support polygon),
:mod:`~hrpstop.viz.filmstrip` (offscreen renders), :mod:`~hrpstop.viz.map_plots`
(criteria-map figures) and :mod:`~hrpstop.viz.robustness_plots` (Monte Carlo).
"""
