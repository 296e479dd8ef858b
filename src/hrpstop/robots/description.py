"""What downstream code needs to know about a robot: :class:`RobotDescription`.

A description is read from the robot's MJCF file (actuators, keyframe, custom
numeric data) plus the few figures a file cannot hold (sole geometry, the gait
that suits the robot). Nothing downstream hard-codes a robot: it asks the
description.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hrpstop.errors import ConfigError, RobotError, check_positive
from hrpstop.robots import names

__all__ = [
    "HALF_SITTING_KEY",
    "HRP2_VL",
    "REFERENCE_SOLE_HALF_WIDTH",
    "VELOCITY_LIMITS_NUMERIC",
    "VL_MARGIN",
    "GaitSuggestion",
    "RobotDescription",
    "ServoGains",
    "SoleGeometry",
    "sole_scale",
]

HALF_SITTING_KEY = "half_sitting"
"""Name of the MJCF keyframe holding the half-sitting posture (base on the floor)."""
VELOCITY_LIMITS_NUMERIC = "velocity_limits"
"""Name of the MJCF custom numeric holding joint velocity limits, actuator order [rad] / [s]."""
HRP2_VL = 0.05  # [m] the paper's permissible ZMP error V_L for HRP-2's sole
VL_MARGIN = 0.005  # [m] kept between V_L and the sole's nearest edge
REFERENCE_SOLE_HALF_WIDTH = 0.069  # [m] kairo's (HRP-2's) sole, 0.138 m wide


@dataclass(frozen=True)
class SoleGeometry:
    """Rectangular sole, in the sole frame (origin at the sole reference point, x forward).

    The reference point is the sole site: below the ankle unless the robot
    file gives an offset (see :func:`hrpstop.robots.mjcf_parts.add_foot`).

    Attributes:
        length: heel-to-toe length [m].
        width: side-to-side width [m]; the sole is centred laterally on the ankle.
        ankle_to_heel: distance from the sole-frame origin (the reference
            point) back to the heel edge [m].
    """

    length: float  # [m]
    width: float  # [m]
    ankle_to_heel: float  # [m]

    def __post_init__(self) -> None:
        check_positive("sole.length", self.length)
        check_positive("sole.width", self.width)
        check_positive("sole.ankle_to_heel", self.ankle_to_heel)
        if self.ankle_to_heel >= self.length:
            raise ConfigError(
                f"sole.ankle_to_heel={self.ankle_to_heel} must be < sole.length={self.length}"
            )

    @property
    def ankle_to_toe(self) -> float:
        """Distance from the sole-frame origin forward to the toe edge [m]."""
        return self.length - self.ankle_to_heel

    @property
    def center_in_sole(self) -> np.ndarray:
        """Centre of the sole rectangle in the sole frame (x, y) [m]."""
        return np.array([0.5 * self.length - self.ankle_to_heel, 0.0])

    def corners_in_sole(self) -> np.ndarray:
        """Corners of the sole in the sole frame, counter-clockwise (x, y) [m], shape (4, 2)."""
        back, front, half = -self.ankle_to_heel, self.ankle_to_toe, 0.5 * self.width
        return np.array([[back, -half], [front, -half], [front, half], [back, half]])

    @property
    def nearest_edge(self) -> float:
        """Distance from the sole-frame origin to the nearest edge of the sole [m]."""
        return min(self.ankle_to_heel, self.ankle_to_toe, 0.5 * self.width)

    def to_dict(self) -> dict[str, float]:
        """The three defining figures, as plain floats [m]."""
        return {"length": self.length, "width": self.width, "ankle_to_heel": self.ankle_to_heel}


@dataclass(frozen=True)
class ServoGains:
    """Gains of one joint position servo, torque = kp (q_ref - q) - kv dq.

    Attributes:
        kp: stiffness [N m] / [rad].
        kv: damping [N m s] / [rad].
    """

    kp: float  # [N m] / [rad]
    kv: float  # [N m s] / [rad]


def sole_scale(sole: SoleGeometry | None) -> float:
    """The sole's half-width over kairo's, at most 1 (1 without a sole) [1]."""
    if sole is None:
        return 1.0
    return min(1.0, 0.5 * sole.width / REFERENCE_SOLE_HALF_WIDTH)


@dataclass(frozen=True)
class GaitSuggestion:
    """A walking gait that suits the robot (the paper's gait for HRP-2).

    Attributes:
        step_length: forward step length [m].
        single_support: single-support duration [s].
        double_support: double-support duration [s].
        step_width: lateral distance between the two sole frames [m].
    """

    step_length: float  # [m]
    single_support: float  # [s]
    double_support: float  # [s]
    step_width: float  # [m]

    def __post_init__(self) -> None:
        for key in ("step_length", "single_support", "double_support", "step_width"):
            check_positive(f"gait.{key}", getattr(self, key))


@dataclass(frozen=True)
class RobotDescription:
    """Everything downstream code needs to know about one humanoid.

    Joint-indexed tuples follow ``joint_names`` (the MuJoCo actuator order, which
    is also the order of the actuated joints in qpos and in Pinocchio's q).

    Attributes:
        name: registry name (``"kairo"``, ``"talos"``).
        title: one-line human description.
        mjcf_path: robot MJCF file (no floor; wrap it with ``build_scene``).
        joint_names: actuated joint names, in order.
        half_sitting: half-sitting joint angles [rad].
        velocity_limits: joint velocity limits [rad] / [s].
        position_limits: joint ranges (low, high) [rad].
        servo_gains: position-servo gains of each joint.
        base_body: free-floating base body (the waist, holding the IMU).
        torso_body: the chest / torso body (the obstacle rangefinder mounts on it; the
            walking controller does not use it yet).
        base_height: waist origin above the floor at half-sitting [m].
        sole: sole geometry (same for both feet).
        ankle_height: ankle joint centre above the sole bottom [m].
        mass: total mass [kg].
        height: standing height, legs straight, sole to top of head [m].
        com_height: centre of mass above the floor at half-sitting [m].
        gait: a gait that suits the robot.
        feet: names of each foot's bodies, sites and sensors (left, right).
        leg_joint_names: the actuated joints on the kinematic paths from the
            base to the feet (found from the model's structure, not from names).
        source: the robot file the description was read from ("" if none).
        ik_defaults: ``(field, value)`` pairs of
            :class:`~hrpstop.control.ik_interface.IkGains` that suit this robot,
            used when the walking configuration gives no IK gains (a robot
            file's ``[walking.ik]``); empty: the IK's defaults.
        stabilizer_defaults: the same for
            :class:`~hrpstop.control.stabilizer.StabilizerGains`
            (``[walking.stabilizer]``).
    """

    name: str
    title: str
    mjcf_path: Path
    joint_names: tuple[str, ...]
    half_sitting: tuple[float, ...]  # [rad]
    velocity_limits: tuple[float, ...]  # [rad] / [s]
    position_limits: tuple[tuple[float, float], ...]  # [rad]
    servo_gains: tuple[ServoGains, ...]
    base_body: str
    torso_body: str
    base_height: float  # [m]
    sole: SoleGeometry
    ankle_height: float  # [m]
    mass: float  # [kg]
    height: float  # [m]
    com_height: float  # [m]
    gait: GaitSuggestion
    feet: tuple[names.FootNames, names.FootNames] = field(default=names.FEET)
    leg_joint_names: tuple[str, ...] = ()
    source: str = ""
    ik_defaults: tuple[tuple[str, float | bool], ...] = ()
    stabilizer_defaults: tuple[tuple[str, float | bool], ...] = ()

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        for key in ("half_sitting", "velocity_limits", "position_limits", "servo_gains"):
            if len(getattr(self, key)) != n:
                raise RobotError(
                    f"robot {self.name!r}: {key} has {len(getattr(self, key))} entries "
                    f"but there are {n} joints"
                )
        for key in ("base_height", "ankle_height", "mass", "height", "com_height"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0):
                raise RobotError(f"robot {self.name!r}: {key}={value!r} must be finite and > 0")
        if self.sole.nearest_edge <= VL_MARGIN:
            raise RobotError(
                f"robot {self.name!r}: the sole reference point is {self.sole.nearest_edge} m "
                f"from the nearest sole edge; it must be more than {VL_MARGIN} m inside"
            )
        unknown = [j for j in self.leg_joint_names if j not in self.joint_names]
        if unknown:
            raise RobotError(
                f"robot {self.name!r}: leg joints {unknown} are not actuated joints; "
                f"joints: {', '.join(self.joint_names)}"
            )

    @property
    def upper_body_joint_names(self) -> tuple[str, ...]:
        """Actuated joints not on a base-to-foot path (torso, head, arms), in joint order."""
        legs = set(self.leg_joint_names)
        return tuple(j for j in self.joint_names if j not in legs)

    @property
    def upper_body_joint_indices(self) -> tuple[int, ...]:
        """Indices in ``joint_names`` of :attr:`upper_body_joint_names`."""
        legs = set(self.leg_joint_names)
        return tuple(i for i, j in enumerate(self.joint_names) if j not in legs)

    @property
    def sole_scale(self) -> float:
        """The sole's half-width over kairo's (HRP-2's), at most 1 [1].

        What the robot's defaults scale by: its suggested gait
        (:func:`hrpstop.robots.loading.suggest_gait`), :attr:`default_vl` and the
        stabilizer's state feedback
        (:func:`hrpstop.control.stabilizer.stabilizer_gains_for`). kairo 1,
        TALOS 0.87, a sole 6 cm wide 0.43.
        """
        return sole_scale(self.sole)

    @property
    def default_vl(self) -> float:
        """Permissible ZMP error V_L for this sole [m].

        HRP-2's V_L (0.05 m, :data:`HRP2_VL`) scaled by :attr:`sole_scale`, and at
        most the distance from the sole reference point to the sole's nearest edge
        less :data:`VL_MARGIN`. The plan then uses the same share of the sole's
        half-width as on HRP-2 (72 %), and the rest is left for the real ZMP's
        tracking error, which does not shrink with the sole (10-step walks: 18 mm
        rms on kairo, 14-19 mm on G1). kairo keeps 0.05 m, TALOS gets 0.043 m, a
        sole 6 cm wide 0.022 m (with only the 5 mm margin it was 0.025 m, and G1
        fell from a stop commanded at the start of single support).
        """
        return float(min(HRP2_VL * self.sole_scale, self.sole.nearest_edge - VL_MARGIN))

    @property
    def map_tc_max(self) -> float:
        """Latest stop-command time of the criteria map's grid: the end of single support [s]."""
        return self.gait.single_support

    @property
    def dof(self) -> int:
        """Number of actuated joints."""
        return len(self.joint_names)

    @property
    def half_sitting_by_joint(self) -> dict[str, float]:
        """Half-sitting angle of each joint, by joint name [rad]."""
        return dict(zip(self.joint_names, self.half_sitting, strict=True))

    def joint_index(self, joint: str) -> int:
        """Index of ``joint`` in ``joint_names``; :class:`RobotError` if unknown."""
        try:
            return self.joint_names.index(joint)
        except ValueError:
            raise RobotError(
                f"robot {self.name!r} has no actuated joint {joint!r}; "
                f"joints: {', '.join(self.joint_names)}"
            ) from None
