"""Kairo's actuated joints: axes, HRP-2's ranges, half-sitting, limits and servo gains.

Axes are in the child link frame (x forward, y left, z up at the zero
posture); the sign conventions and the choice of gains are explained in
:mod:`hrpstop.robots.kairo`, which builds the model from these joints.
"""

from __future__ import annotations

import math

from hrpstop.robots.mjcf_parts import JointSpec

__all__ = [
    "ANKLE_PITCH_HS",
    "HIP_PITCH_HS",
    "KNEE_HS",
    "arm_joints",
    "chest_joints",
    "kairo_joints",
    "leg_joints",
    "neck_joints",
]

# Half-sitting of HRP-2 [rad].
HIP_PITCH_HS = -0.4538
KNEE_HS = 0.8727
ANKLE_PITCH_HS = -0.4189

_AX_X = (1.0, 0.0, 0.0)
_AX_Y = (0.0, 1.0, 0.0)
_AX_Z = (0.0, 0.0, 1.0)

# Drive classes: (velocity limit [rad]/[s], torque limit [N m], armature [kg m²], kp, kv).
_LEG_PITCH = (4.0, 300.0, 0.25, 30000.0, 800.0)
_LEG_OTHER = (4.5, 200.0, 0.15, 30000.0, 800.0)
_CHEST = (3.0, 200.0, 0.15, 4000.0, 200.0)
_ARM = (3.5, 80.0, 0.05, 1500.0, 30.0)
_WRIST = (4.0, 20.0, 0.01, 300.0, 6.0)
_NECK = (3.0, 15.0, 0.01, 300.0, 6.0)


def _joint(
    name: str,
    axis: tuple[float, float, float],
    range_deg: tuple[float, float],
    drive: tuple[float, float, float, float, float],
    half_sitting: float = 0.0,
) -> JointSpec:
    vel, torque, armature, kp, kv = drive
    return JointSpec(
        name=name,
        axis=axis,
        range=(math.radians(range_deg[0]), math.radians(range_deg[1])),
        velocity_limit=vel,
        torque_limit=torque,
        armature=armature,
        kp=kp,
        kv=kv,
        half_sitting=half_sitting,
    )


def _mirror(range_deg: tuple[float, float], sign: float) -> tuple[float, float]:
    """Joint range of a roll/yaw joint on the side with lateral ``sign`` (+1 left)."""
    return range_deg if sign > 0 else (-range_deg[1], -range_deg[0])


def leg_joints(side: str, sign: float) -> list[JointSpec]:
    """Hip yaw, roll, pitch, knee, ankle pitch, roll of the leg with lateral ``sign`` (+1 left)."""
    # Ranges after HRP-2's leg joint ranges [deg], left leg; mirrored for the right.
    return [
        _joint(f"{side}_hip_yaw", _AX_Z, _mirror((-30, 45), sign), _LEG_OTHER),
        _joint(f"{side}_hip_roll", _AX_X, _mirror((-20, 35), sign), _LEG_OTHER),
        _joint(f"{side}_hip_pitch", _AX_Y, (-125, 42), _LEG_PITCH, HIP_PITCH_HS),
        _joint(f"{side}_knee", _AX_Y, (-2, 150), _LEG_PITCH, KNEE_HS),
        _joint(f"{side}_ankle_pitch", _AX_Y, (-75, 42), _LEG_PITCH, ANKLE_PITCH_HS),
        _joint(f"{side}_ankle_roll", _AX_X, _mirror((-35, 20), sign), _LEG_OTHER),
    ]


def arm_joints(side: str, sign: float) -> list[JointSpec]:
    """Shoulder pitch, roll, yaw, elbow, wrist yaw, pitch of the arm with lateral ``sign``."""
    return [
        _joint(f"{side}_shoulder_pitch", _AX_Y, (-180, 60), _ARM, 0.2618),
        _joint(f"{side}_shoulder_roll", _AX_X, _mirror((-10, 95), sign), _ARM, sign * 0.1745),
        _joint(f"{side}_shoulder_yaw", _AX_Z, _mirror((-90, 90), sign), _ARM),
        _joint(f"{side}_elbow", _AX_Y, (-135, 0), _ARM, -0.5236),
        _joint(f"{side}_wrist_yaw", _AX_Z, _mirror((-90, 90), sign), _WRIST),
        _joint(f"{side}_wrist_pitch", _AX_Y, (-90, 90), _WRIST),
    ]


def chest_joints() -> list[JointSpec]:
    """Chest yaw and pitch."""
    return [
        _joint("chest_yaw", _AX_Z, (-45, 45), _CHEST),
        _joint("chest_pitch", _AX_Y, (-5, 60), _CHEST),
    ]


def neck_joints() -> list[JointSpec]:
    """Neck yaw and pitch."""
    return [
        _joint("neck_yaw", _AX_Z, (-45, 45), _NECK),
        _joint("neck_pitch", _AX_Y, (-30, 45), _NECK),
    ]


def kairo_joints() -> list[JointSpec]:
    """Kairo's actuated joints in actuator order: legs (left, right), chest, neck, arms."""
    return [
        *leg_joints("left", 1.0),
        *leg_joints("right", -1.0),
        *chest_joints(),
        *neck_joints(),
        *arm_joints("left", 1.0),
        *arm_joints("right", -1.0),
    ]
