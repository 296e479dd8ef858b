"""Stage 6, closed-loop runs: one trial description, one builder, one loop, one result record.

Modules: :mod:`~hrpstop.runs.session` (the controller and the simulated robot
ticking together, with snapshots), :mod:`~hrpstop.runs.loop` (the one closed
loop, run until a condition, with observers), :mod:`~hrpstop.runs.trace` (the
per-tick record), :mod:`~hrpstop.runs.spec` (:class:`TrialSpec`, the frozen
description of a trial), :mod:`~hrpstop.runs.trial` (:func:`run_trial`, the one
builder), :mod:`~hrpstop.runs.result` (:class:`TrialResult` and its
``to_row()``), :mod:`~hrpstop.runs.walk` (walks without a stop) and
:mod:`~hrpstop.runs.sweep` (every command time of a gait cycle, in parallel).
"""
