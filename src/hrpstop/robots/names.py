"""Every site, sensor, body, geom and frame name that downstream code looks up.

Each generated robot (the hand-written kairo and the output of the generic URDF
loader) uses exactly these names, so the walking controller, the sensing code and
the tests never repeat a string literal. Robot-specific names (the actuated
joints, the torso link) live in the robot's :class:`~hrpstop.robots.RobotDescription`.

Frames (all right-handed, z up, x forward when the robot stands at its
half-sitting posture):

* ``<side>_foot`` body: welded child of the ankle-roll link; its origin is the
  ankle joint centre (where the pitch and roll axes cross).
* ``<side>_ankle_ft`` site: at the ankle joint centre, axes of the foot body;
  the frame of the 6-axis force/torque sensor.
* ``<side>_sole`` site: on the bottom surface of the sole, directly below the
  ankle; the foot frame that the walking controller targets.
* ``imu`` site: in the free-floating base body (the waist), axes of the waist.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "BASE_FREE_JOINT",
    "FEET",
    "FLOOR_GEOM",
    "IMU_ACCELEROMETER",
    "IMU_FRAMEQUAT",
    "IMU_GYRO",
    "IMU_SITE",
    "LEFT",
    "RIGHT",
    "SIDES",
    "FootNames",
]

BASE_FREE_JOINT = "root"
"""The free joint of the floating base (MuJoCo) / the free-flyer joint (Pinocchio)."""

FLOOR_GEOM = "floor"
"""The floor plane added by :func:`hrpstop.robots.scene.build_scene` (not in robot files)."""

IMU_SITE = "imu"
IMU_GYRO = "imu_gyro"
"""Angular velocity of the base in the IMU site frame [rad] / [s]."""
IMU_ACCELEROMETER = "imu_accelerometer"
"""Proper acceleration (gravity included, +9.81 up at rest) in the IMU frame [m] / [s]²."""
IMU_FRAMEQUAT = "imu_quat_wxyz"
"""Orientation of the IMU site in the world, MuJoCo order (w, x, y, z)."""


@dataclass(frozen=True)
class FootNames:
    """Names of the bodies, sites, geoms and sensors of one foot.

    Attributes:
        side: ``"left"`` or ``"right"``.
        foot_body: welded foot body holding the sole (origin at the ankle centre).
        sole_site: sole-frame site on the sole bottom surface below the ankle.
        ankle_ft_site: force/torque sensor site at the ankle joint centre.
        sole_geom: the box collision geom of the sole.
        force_sensor: 3-axis force sensor at ``ankle_ft_site`` [N].
        torque_sensor: 3-axis torque sensor at ``ankle_ft_site`` [N m].
    """

    side: str
    foot_body: str
    sole_site: str
    ankle_ft_site: str
    sole_geom: str
    force_sensor: str
    torque_sensor: str


def _foot(side: str) -> FootNames:
    return FootNames(
        side=side,
        foot_body=f"{side}_foot",
        sole_site=f"{side}_sole",
        ankle_ft_site=f"{side}_ankle_ft",
        sole_geom=f"{side}_sole_box",
        force_sensor=f"{side}_ankle_force",
        torque_sensor=f"{side}_ankle_torque",
    )


LEFT = _foot("left")
RIGHT = _foot("right")
FEET: tuple[FootNames, FootNames] = (LEFT, RIGHT)
"""Both feet, left first (the order of every per-foot array in hrpstop)."""
SIDES: tuple[str, str] = (LEFT.side, RIGHT.side)
