"""Stage 5, the physics: MuJoCo with servos, F/T sensing, disturbances and failure criteria.

Modules: :mod:`~hrpstop.sim.simulator` (servo-driven MuJoCo, 1 ms physics per
control period, the measurement), :mod:`~hrpstop.sim.sensing` (F/T ZMP per foot,
support polygon), :mod:`~hrpstop.sim.failure` (what counts as a fall, one
definition), :mod:`~hrpstop.sim.disturbances` (pushes, model error, sensor noise,
floor changes) and :mod:`~hrpstop.sim.standing` (standing under servo control).
"""
