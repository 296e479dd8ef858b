"""Stage 4, the walking controller: swing feet, whole-body IK and the stabilizer, per 5 ms tick.

Modules: :mod:`~hrpstop.control.swing` (swing-foot trajectories and re-plans),
:mod:`~hrpstop.control.wholebody` (resolved-momentum whole-body IK),
:mod:`~hrpstop.control.stabilizer` (feedback from the measured ZMP and CoM) and
:mod:`~hrpstop.control.walking` (the controller that ties them to the pattern
generator). The controller reads :class:`~hrpstop.robots.measurement.Measurement`
and never imports the simulator.
"""
