"""Physical and timing constants stated once.

``CONTROL_DT`` is the control period of the pattern generator, the walking
controller and the criteria-map grids (HRP-2's 5 ms, paper Sec. III-A);
``GRAVITY`` is the magnitude of gravity in the cart-table model and the scenes.
"""

CONTROL_DT = 0.005  # [s]
GRAVITY = 9.81  # [m] / [s]²

__all__ = ["CONTROL_DT", "GRAVITY"]
