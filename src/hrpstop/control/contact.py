"""Contact state of the feet from the F/T sensors' vertical force, with hysteresis.

A foot is in contact from the tick its vertical ground reaction rises above
``on`` until it falls below ``off`` (< ``on``): a foot grazing the floor or the
noise of an unloaded sensor does not toggle the state tick by tick. Used by the
controller (which must not read MuJoCo's contact list) and by the balance judge
(with its own thresholds) to time touchdowns and lift-offs.
"""

from __future__ import annotations

import numpy as np

from hrpstop.errors import ConfigError

__all__ = ["ContactHysteresis"]


class ContactHysteresis:
    """Per-foot (left, right) contact flags from vertical forces.

    Args:
        on: Force above which an unloaded foot becomes in contact [N].
        off: Force below which a foot in contact leaves it [N]; ``0 <= off < on``.
    """

    def __init__(self, on: float, off: float) -> None:
        if not 0.0 <= off < on:
            raise ConfigError(f"contact thresholds need 0 <= off < on; got {off=} {on=}")
        self.on, self.off = float(on), float(off)
        self.state = np.zeros(2, dtype=bool)  # (left, right)

    def reset(self, normal_force: np.ndarray | None) -> None:
        """Start from ``normal_force`` (2,) [N] (above ``on``: in contact), or none in contact."""
        if normal_force is None:
            self.state[:] = False
        else:
            self.state[:] = np.asarray(normal_force, dtype=float) > self.on

    def update(self, normal_force: np.ndarray) -> tuple[str | None, str | None]:
        """New flags from this tick's forces (2,) [N]; returns each foot's event.

        Returns:
            Per foot ``"touchdown"``, ``"liftoff"`` or None.
        """
        fz = np.asarray(normal_force, dtype=float).tolist()
        events: list[str | None] = [None, None]
        for k, in_contact in enumerate(self.state.tolist()):
            if in_contact and not fz[k] > self.off:  # NaN counts as unloaded
                self.state[k] = False
                events[k] = "liftoff"
            elif not in_contact and fz[k] > self.on:
                self.state[k] = True
                events[k] = "touchdown"
        return events[0], events[1]
