"""How to read one humanoid URDF: links, soles, half-sitting, servos, contact.

:class:`HumanoidUrdfConfig` is the input of :func:`hrpstop.robots.urdf_loader.convert_urdf`;
its :meth:`~HumanoidUrdfConfig.fingerprint` keys the converted model in the cache.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path

from hrpstop.errors import RobotError
from hrpstop.robots.description import SoleGeometry
from hrpstop.robots.mjcf_parts import SoleContact

__all__ = ["LOADER_VERSION", "HumanoidUrdfConfig", "ServoClass"]

LOADER_VERSION = "4"
"""Bump when the generated MJCF changes for the same inputs (invalidates caches)."""


@dataclass(frozen=True)
class ServoClass:
    """Servo and drive figures for the joints whose name contains ``pattern``.

    Attributes:
        pattern: substring of the joint names this class applies to.
        kp: stiffness [N m] / [rad].
        kv: damping [N m s] / [rad].
        armature: reflected rotor inertia [kg m²] (used if no rotor data is given).
    """

    pattern: str
    kp: float  # [N m] / [rad]
    kv: float  # [N m s] / [rad]
    armature: float = 0.1  # [kg m²]


@dataclass(frozen=True)
class HumanoidUrdfConfig:
    """How to read one humanoid URDF.

    Attributes:
        name: model name.
        urdf_path: the URDF file.
        base_link: the floating-base link (gets the free joint and the IMU).
        ankle_links: the (left, right) links after the ankle-roll joints; their
            origin must be the ankle centre, axes aligned with the sole.
        ankle_height: ankle centre above the sole bottom [m].
        sole: sole geometry (centred laterally on the ankle).
        half_sitting: half-sitting angle of the actuated joints [rad] (others 0).
        locked_joints: joints welded at the given angle [rad] (grippers, ...).
        servo_classes: servo gains by joint-name pattern, first match wins;
            the last entry should have an empty pattern (the default).
        armature: reflected rotor inertia per joint [kg m²], overrides the class value.
        fall_links: links that get a floor-only capsule, with its radius [m].
        head_link: link holding a floor-only head sphere.
        head_sphere: (x, y, z, radius) of that sphere in the head link [m].
        imu_pos: IMU position in the base link [m].
        base_height: start height of the base for the keyframe search [m].
        sole_offset: sole reference point (x, y) from the ankle centre, in the
            ankle link frame [m]; the sole rectangle is centred laterally on it.
        contact: sole contact parameters (None: MuJoCo's defaults, friction 1).
        servo_by_joint: servo of individual joints, before ``servo_classes``.
        sole_links: (left, right) links welded below the ankle links whose frames
            are the soles' (origin on the sole bottom, x forward, z up, e.g. iCub's
            ``l_sole``); the feet then take these axes, and ``ankle_height`` and
            ``sole_offset`` must be the ones they imply
            (:func:`hrpstop.robots.urdf_reading.sole_frame_from_ankle`). None: the
            ankle links' axes are the soles'.
    """

    name: str
    urdf_path: Path
    base_link: str
    ankle_links: tuple[str, str]
    ankle_height: float  # [m]
    sole: SoleGeometry
    half_sitting: Mapping[str, float] = field(default_factory=dict)  # [rad]
    locked_joints: Mapping[str, float] = field(default_factory=dict)  # [rad]
    servo_classes: tuple[ServoClass, ...] = (ServoClass("", 1000.0, 20.0),)
    armature: Mapping[str, float] = field(default_factory=dict)  # [kg m²]
    fall_links: Mapping[str, float] = field(default_factory=dict)  # [m]
    head_link: str | None = None
    head_sphere: tuple[float, float, float, float] = (0.0, 0.0, 0.1, 0.1)  # [m]
    imu_pos: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m]
    base_height: float = 1.0  # [m]
    sole_offset: tuple[float, float] = (0.0, 0.0)  # [m]
    contact: SoleContact | None = None
    servo_by_joint: Mapping[str, ServoClass] = field(default_factory=dict)
    sole_links: tuple[str, str] | None = None

    @property
    def foot_links(self) -> tuple[str, str]:
        """The (left, right) links whose frames are the feet's: sole links, else ankle links."""
        return self.ankle_links if self.sole_links is None else self.sole_links

    def servo_class(self, joint: str) -> ServoClass:
        """The joint's own servo, else the first class whose pattern occurs in ``joint``."""
        if joint in self.servo_by_joint:
            return self.servo_by_joint[joint]
        for servo in self.servo_classes:
            if servo.pattern in joint:
                return servo
        raise RobotError(
            f"robot {self.name!r}: no servo class matches joint {joint!r}; "
            "add a default class (pattern '')"
        )

    def fingerprint(self) -> str:
        """Hash of the URDF text, this configuration and the loader version."""
        try:
            urdf_bytes = Path(self.urdf_path).read_bytes()
        except OSError as error:
            raise RobotError(f"cannot read URDF {self.urdf_path}: {error}") from error
        config = asdict(self)
        config["urdf_path"] = None  # the content matters, not where it lives
        if config["sole_links"] is None:
            del config["sole_links"]  # the keys of models converted before the option stay
        digest = hashlib.sha256(urdf_bytes)
        digest.update(json.dumps(config, sort_keys=True, default=str).encode())
        digest.update(LOADER_VERSION.encode())
        return digest.hexdigest()[:16]
