r"""The cart-table state the online criteria start from: the generator's, or an estimate.

The criteria's free response needs the preview controller's whole state
(:func:`hrpstop.maps.responses.relative_state`): the cart state
:math:`\mathbf x_k = [x, \dot x, \ddot x]`, the state one tick earlier (for
:math:`\Delta\mathbf x_k`) and the last jerk :math:`u_{k-1}`, per horizontal axis.
:meth:`CartState.of_generator` reads them from the pattern generator;
:meth:`CartState.from_estimate` builds them from what the robot measures:

* :math:`x, \dot x` the estimated CoM position and velocity [m], [m/s];
* :math:`\ddot x = \frac{g}{z_c}(x - p)` from the measured ZMP :math:`p` (the
  cart-table relation :math:`p = x - \frac{z_c}{g}\ddot x` solved for
  :math:`\ddot x`), so the cart's ZMP is the measured one;
* the last jerk the generator's (nothing measures a jerk);
* the previous state from the model, :math:`\mathbf x_{k-1} = A^{-1}(\mathbf x_k - B u_{k-1})`:
  the state a cart reaching the estimate with that jerk came from. Its
  :math:`\Delta\mathbf x` is then consistent with the estimated velocity and
  acceleration (shifting the generator's previous state by the estimation error
  instead would keep the generator's :math:`\Delta\mathbf x`, i.e. its velocity).

For a generator state that obeys its own model (no external correction of the
cart), ``from_estimate`` of its own x, ẋ and cart ZMP gives that state back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hrpstop.errors import ConfigError
from hrpstop.pattern.generator import PatternGenerator
from hrpstop.pattern.preview import PreviewGains

__all__ = ["CartState"]


@dataclass(frozen=True, eq=False)
class CartState:
    """The preview controller's state in world, per horizontal axis (columns x, y).

    Attributes:
        state: Rows [x [m], ẋ [m/s], ẍ [m/s²]], (3, 2).
        prev_state: The same one control tick earlier, (3, 2).
        jerk: Last jerk u_{k-1} [m/s³], (2,).
    """

    state: np.ndarray
    prev_state: np.ndarray
    jerk: np.ndarray

    def __post_init__(self) -> None:
        for name, shape in (("state", (3, 2)), ("prev_state", (3, 2)), ("jerk", (2,))):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != shape or not np.all(np.isfinite(value)):
                raise ConfigError(
                    f"CartState.{name} must be finite with shape {shape}, got shape {value.shape}"
                )
            object.__setattr__(self, name, value)

    @classmethod
    def of_generator(cls, generator: PatternGenerator) -> CartState:
        """The pattern generator's own state (what ``online`` evaluates)."""
        c = generator.controller
        return cls(c.state.copy(), c.prev_state.copy(), c.jerk.copy())

    @classmethod
    def from_estimate(
        cls,
        com_xy: np.ndarray,
        com_velocity_xy: np.ndarray,
        zmp_xy: np.ndarray,
        gains: PreviewGains,
        jerk: np.ndarray,
    ) -> CartState:
        """The cart state of an estimate (see the module docstring).

        Args:
            com_xy: Estimated CoM (x, y) in world [m], (2,).
            com_velocity_xy: Its velocity [m/s], (2,).
            zmp_xy: Measured ZMP in world [m], (2,).
            gains: The generator's preview gains (z_c, g and the model A, B).
            jerk: The generator's last jerk [m/s³], (2,).

        Raises:
            ConfigError: A non-finite input (e.g. no measured ZMP while airborne).
        """
        com, vel, zmp = (np.asarray(v, dtype=float)[:2] for v in (com_xy, com_velocity_xy, zmp_xy))
        if not (np.all(np.isfinite(com)) and np.all(np.isfinite(vel)) and np.all(np.isfinite(zmp))):
            raise ConfigError(
                f"an estimated cart state needs a finite CoM {com}, velocity {vel} and "
                f"measured ZMP {zmp} (NaN: no foot loaded)"
            )
        acc = gains.params.omega**2 * (com - zmp)  # [m/s²]
        state = np.stack([com, vel, acc])  # (3, 2)
        u = np.asarray(jerk, dtype=float)
        prev = np.linalg.solve(gains.A, state - np.outer(gains.B, u))  # (3, 2)
        return cls(state, prev, u)
