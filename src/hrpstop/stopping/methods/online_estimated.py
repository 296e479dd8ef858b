"""``online-estimated``: the online criteria started from the robot's estimated state.

``online`` evaluates the exact criteria on the pattern generator's cart state:
the walk as planned, however the robot actually moves. This method evaluates
them on the state the robot measures at the command tick instead
(:meth:`hrpstop.maps.cart_state.CartState.from_estimate`): the CoM position and
velocity of the controller's kinematic-inertial estimator
(:class:`hrpstop.control.estimation.KinematicInertialEstimator`: encoders, IMU,
support feet) and the cart acceleration from the measured F/T ZMP, x_ddot =
g / z_c (x - p). The plan, the support foot and the generator's last jerk are the
controller's. A sweep with ``map3d`` and this method compares the steady-walk map
with the live state, command by command, in the physics.

Without a measured ZMP (no foot loaded, which a command in single support does
not meet) the acceleration is the generator's; ``details["estimate"]`` says so
and gives the estimate minus the generator's state.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hrpstop.maps.cart_state import CartState
from hrpstop.stopping.methods import StepChoice, register_method
from hrpstop.stopping.methods.map3d import decide_reachable
from hrpstop.stopping.methods.online import OnlineMethod


def estimated_cart_state(controller: Any) -> tuple[CartState, dict[str, Any]]:
    """The cart state of ``controller``'s estimate at this tick, and facts about it.

    Args:
        controller: A :class:`hrpstop.control.walking.WalkingController` after its
            feedback of the tick (its ``estimator`` holds the tick's estimate).

    Returns:
        The state, and JSON-ready facts: ``zmp_measured`` and the estimate minus
        the generator's state (``com_error`` [m], ``velocity_error`` [m/s],
        ``acceleration_error`` [m/s²], each (x, y) in world).
    """
    gen = controller.generator
    est = controller.estimator
    own = CartState.of_generator(gen)
    com, vel = est.com[:2], est.com_velocity[:2]
    zmp = np.asarray(est.zmp_in_world, dtype=float)[:2]
    measured = bool(np.all(np.isfinite(zmp)))
    if not measured:  # the ZMP that gives the generator's acceleration
        zmp = com - own.state[2] / gen.gains.params.omega**2
    cart = CartState.from_estimate(com, vel, zmp, gen.gains, own.jerk)
    diff = cart.state - own.state  # (3, 2)
    facts = {
        "zmp_measured": measured,
        "com_error": diff[0].tolist(),
        "velocity_error": diff[1].tolist(),
        "acceleration_error": diff[2].tolist(),
    }
    return cart, facts


@register_method("online-estimated")
class OnlineEstimatedMethod(OnlineMethod):
    """The online criteria on the estimated CoM and the measured ZMP (not the generator's)."""

    def choose(
        self, controller: Any, step_index: int, s1_request: float | None = None
    ) -> StepChoice:
        """Fig. 11 on the online criteria from the estimated state."""
        cart, facts = estimated_cart_state(controller)
        choice = decide_reachable(self.criteria, controller, step_index, s1_request, cart=cart)
        choice.details["estimate"] = facts
        return choice
