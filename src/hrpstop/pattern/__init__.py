"""Stage 1, the walking pattern: cart-table preview control on a footstep-based ZMP reference.

Modules: :mod:`~hrpstop.pattern.preview` (cart-table model, preview gains, the
incremental controller of eq. (1)), :mod:`~hrpstop.pattern.gait` (footstep plans,
phase clock, plan edits), :mod:`~hrpstop.pattern.ending` (the stop ending after
the modified step, one value), :mod:`~hrpstop.pattern.reference` (the
piecewise-linear ZMP reference), :mod:`~hrpstop.pattern.generator` (the
tick-by-tick pattern generator with a swappable future) and
:mod:`~hrpstop.pattern.demo` (the paper's Fig. 3 case, no physics).
"""
