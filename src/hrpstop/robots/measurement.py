"""What the robot's sensors report at one control tick: the controller's input.

The simulator (:mod:`hrpstop.sim`) produces it; the walking controller
(:mod:`hrpstop.control`) reads it. Neither imports the other.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

__all__ = ["Measurement"]


@dataclass(frozen=True)
class Measurement:
    """What the simulated sensors and the contact state say at one instant."""

    time: float  # [s]
    zmp_in_world: np.ndarray  # (2,) combined ZMP from the ankle F/T sensors [m]; NaN if airborne
    foot_zmp_in_world: np.ndarray  # (2, 2) per foot (left, right) [m]; NaN when unloaded
    normal_force: np.ndarray  # (2,) vertical ground reaction per foot [N]
    in_contact: np.ndarray  # (2,) bool, left and right sole
    support_polygon_in_world: np.ndarray  # (M, 2) counter-clockwise [m]
    support_margin: float  # signed distance of the ZMP inside the polygon [m]
    com_in_world: np.ndarray  # (3,) [m] the simulator's truth (the judge's; the controller
    # estimates its own unless WalkingConfig.com_source == "truth")
    base_position_in_world: np.ndarray  # (3,) [m]
    base_tilt: float  # [rad]
    fell: bool
    fall_reason: str | None
    # The IMU on the waist (None when the source has none, e.g. hand-built test data).
    base_orientation_in_world: np.ndarray | None = None  # (4,) quaternion, wxyz order
    base_angular_velocity_in_base: np.ndarray | None = None  # (3,) gyro [rad/s]
    joint_angles: np.ndarray | None = None  # encoders, robot.joint_names order [rad]

    def with_com(self, com_in_world: np.ndarray) -> Measurement:
        """This measurement with another CoM [m] (the estimator's), fields shared.

        ``dataclasses.replace`` would do the same through ``__init__``; this runs every
        control tick, and a shallow copy costs a third of it.
        """
        new = copy.copy(self)
        object.__setattr__(new, "com_in_world", com_in_world)
        return new
