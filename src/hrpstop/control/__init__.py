"""Stage 4, the walking controller: swing feet, whole-body IK and the stabilizer, per 5 ms tick.

Modules, in the order a tick uses them:

* :mod:`~hrpstop.control.walking_config` (the controller's configuration, z_c) and
  :mod:`~hrpstop.control.walking` (the controller that ties everything to the pattern
  generator);
* :mod:`~hrpstop.control.swing` (swing-foot trajectories and re-plans) and
  :mod:`~hrpstop.control.landing` (lean compensation, touchdown timing);
* :mod:`~hrpstop.control.contact` (F/T contact hysteresis),
  :mod:`~hrpstop.control.support_rules` (which feet swing for the stabilizer: early
  touchdowns, late lift-offs) and :mod:`~hrpstop.control.estimation` (kinematic-inertial
  CoM);
* :mod:`~hrpstop.control.stabilizer` (DCM feedback, wrench distribution, force-difference
  and CoP damping control) and :mod:`~hrpstop.control.deflection` (servo deflection
  feed-forward, off);
* :mod:`~hrpstop.control.ik_interface` (gains, targets and result of the IK),
  :mod:`~hrpstop.control.wholebody` (resolved-momentum QP IK),
  :mod:`~hrpstop.control.momentum`, :mod:`~hrpstop.control.kinematic_structure` and
  :mod:`~hrpstop.control.qp` (its parts).

The controller reads :class:`~hrpstop.robots.measurement.Measurement` and never imports
the simulator.
"""
