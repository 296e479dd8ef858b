"""Turn a humanoid URDF into an hrpstop MJCF: free joint, box soles, F/T, IMU, servos.

The URDF is read with yourdfpy (no meshes loaded). Every link becomes a body
with the URDF inertia (diagonalised into ``diaginertia`` + ``iquat`` so any MJCF
reader accepts it); revolute joints become hinges with a position servo,
fixed and *locked* joints weld their child. Geometry is simplified: each link
gets a visual capsule from its origin to its children's joint origins, chosen
links get floor-only fall capsules, and the feet get the box soles and sites of
:mod:`hrpstop.robots.mjcf_parts`. Meshes are never referenced, so the output
does not depend on where the package data lives.

The result is written to a cache directory under a name keyed by a hash of
every input (URDF text, configuration, loader version), atomically.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from hrpstop.cache import cache_dir
from hrpstop.errors import RobotError
from hrpstop.robots import names
from hrpstop.robots.description import SoleGeometry
from hrpstop.robots.mjcf_parts import (
    JointSpec,
    add_fall_geom,
    add_foot,
    add_imu_site,
    add_joint,
    add_visual_geom,
    finish_robot,
    new_robot_spec,
    set_inertial,
)

__all__ = ["LOADER_VERSION", "HumanoidUrdfConfig", "cache_dir", "convert_urdf", "urdf_to_spec"]

LOADER_VERSION = "3"
"""Bump when the generated MJCF changes for the same inputs (invalidates caches)."""

MIN_MASS = 1e-6  # [kg] links lighter than this get no inertial (welded, massless)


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

    def servo_class(self, joint: str) -> ServoClass:
        """The first servo class whose pattern occurs in ``joint``."""
        for servo in self.servo_classes:
            if servo.pattern in joint:
                return servo
        raise RobotError(f"no servo class matches joint {joint!r}; add a default (pattern '')")

    def fingerprint(self) -> str:
        """Hash of the URDF text, this configuration and the loader version."""
        try:
            urdf_bytes = Path(self.urdf_path).read_bytes()
        except OSError as error:
            raise RobotError(f"cannot read URDF {self.urdf_path}: {error}") from error
        config = asdict(self)
        config["urdf_path"] = None  # the content matters, not where it lives
        digest = hashlib.sha256(urdf_bytes)
        digest.update(json.dumps(config, sort_keys=True, default=str).encode())
        digest.update(LOADER_VERSION.encode())
        return digest.hexdigest()[:16]


def _pos_quat_wxyz(transform: np.ndarray) -> tuple[list[float], list[float]]:
    quat_wxyz = np.zeros(4)
    mujoco.mju_mat2Quat(quat_wxyz, np.ascontiguousarray(transform[:3, :3]).ravel())
    return transform[:3, 3].tolist(), quat_wxyz.tolist()


def _rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    quat_wxyz = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat_wxyz, np.asarray(axis, dtype=float), angle)
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, quat_wxyz)
    transform = np.eye(4)
    transform[:3, :3] = mat.reshape(3, 3)
    return transform


def _set_urdf_inertial(body: mujoco.MjsBody, inertial: object) -> None:
    """Copy a URDF inertial, diagonalised: I_link = R V diag(λ) Vᵀ Rᵀ."""
    origin = np.eye(4) if inertial.origin is None else inertial.origin
    rot_inertial_to_link = origin[:3, :3]
    inertia_in_link = rot_inertial_to_link @ inertial.inertia @ rot_inertial_to_link.T
    principal, axes = np.linalg.eigh(0.5 * (inertia_in_link + inertia_in_link.T))
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    quat_wxyz = np.zeros(4)
    mujoco.mju_mat2Quat(quat_wxyz, np.ascontiguousarray(axes).ravel())
    set_inertial(body, float(inertial.mass), origin[:3, 3], np.maximum(principal, 1e-9))
    body.iquat = quat_wxyz.tolist()


def urdf_to_spec(config: HumanoidUrdfConfig) -> mujoco.MjSpec:
    """Build the robot spec of ``config`` (see the module docstring)."""
    import yourdfpy

    try:
        urdf = yourdfpy.URDF.load(
            str(config.urdf_path), build_scene_graph=False, load_meshes=False
        )
    except Exception as error:  # yourdfpy raises assorted errors on bad files
        raise RobotError(f"cannot read URDF {config.urdf_path}: {error}") from error
    links = {link.name: link for link in urdf.robot.links}
    children: dict[str, list[object]] = {}
    for joint in urdf.robot.joints:
        children.setdefault(joint.parent, []).append(joint)
    for link in (config.base_link, *config.ankle_links, config.head_link or config.base_link):
        if link not in links:
            raise RobotError(f"URDF {config.urdf_path} has no link {link!r}")
    all_joints = {j.name for j in urdf.robot.joints}
    for joint in (*config.half_sitting, *config.locked_joints):
        if joint not in all_joints:
            raise RobotError(f"URDF {config.urdf_path} has no joint {joint!r}")

    spec = new_robot_spec(config.name)
    joint_specs: list[JointSpec] = []
    feet = dict(zip(config.ankle_links, names.FEET, strict=True))

    def add_link(body: mujoco.MjsBody, link_name: str) -> None:
        link = links[link_name]
        if link.inertial is not None and link.inertial.mass > MIN_MASS:
            _set_urdf_inertial(body, link.inertial)
        else:
            # Explicitly massless (sensor frames): Pinocchio needs an inertial on every body.
            set_inertial(body, 0.0, (0, 0, 0), (0, 0, 0))
        ends = [j.origin[:3, 3] for j in children.get(link_name, [])]
        for end in ends:
            if np.linalg.norm(end) > 0.02:
                add_visual_geom(
                    body, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, *end], size=[0.03]
                )
        radius = config.fall_links.get(link_name)
        if radius is not None:
            for end in ends or [np.zeros(3)]:
                length = float(np.linalg.norm(end))
                if length <= 2 * radius:
                    add_fall_geom(body, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius])
                    continue
                # Shrink by the radius at both ends, so the capsule stays inside the link.
                a, b = end * (radius / length), end * (1 - radius / length)
                add_fall_geom(
                    body, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[*a, *b], size=[radius]
                )
        if link_name == config.head_link:
            *center, radius = config.head_sphere
            add_fall_geom(body, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius], pos=center)
        if link_name in feet:
            # Massless foot: the URDF's foot mass stays on the ankle link, above the
            # F/T site, so the sensor reads the ground wrench itself.
            zero = (0.0, 0.0, 0.0)
            add_foot(body, feet[link_name], config.sole, config.ankle_height, 0.0, zero, zero)
        for joint in children.get(link_name, []):
            transform = joint.origin
            locked = joint.name in config.locked_joints
            movable = joint.type in ("revolute", "continuous") and not locked
            if locked:
                angle = config.locked_joints[joint.name]
                transform = transform @ _rotation_about(joint.axis, angle)
            elif joint.type not in ("revolute", "continuous", "fixed"):
                raise RobotError(f"joint {joint.name!r} has unsupported type {joint.type!r}")
            pos, quat_wxyz = _pos_quat_wxyz(transform)
            child = body.add_body(name=joint.child, pos=pos, quat=quat_wxyz)
            if movable:
                limit = joint.limit
                if limit is None or limit.lower is None or limit.upper is None:
                    raise RobotError(f"joint {joint.name!r} has no position limits")
                servo = config.servo_class(joint.name)
                velocity = limit.velocity if limit.velocity else 5.0
                effort = limit.effort if limit.effort else 100.0
                js = JointSpec(
                    name=joint.name,
                    axis=tuple(float(a) for a in joint.axis),
                    range=(float(limit.lower), float(limit.upper)),
                    velocity_limit=float(velocity),
                    torque_limit=float(effort),
                    armature=config.armature.get(joint.name, servo.armature),
                    kp=servo.kp,
                    kv=servo.kv,
                    half_sitting=float(config.half_sitting.get(joint.name, 0.0)),
                )
                add_joint(spec, child, js)
                joint_specs.append(js)
            add_link(child, joint.child)

    base = spec.worldbody.add_body(name=config.base_link, pos=[0, 0, config.base_height])
    base.add_freejoint(name=names.BASE_FREE_JOINT)
    add_imu_site(base, config.imu_pos)
    add_link(base, config.base_link)
    return finish_robot(spec, joint_specs)


def convert_urdf(config: HumanoidUrdfConfig, directory: Path | str | None = None) -> Path:
    """The MJCF of ``config`` in the cache, generated (atomically) if missing.

    Args:
        config: the URDF and how to read it.
        directory: cache directory (default :func:`cache_dir`).

    Returns:
        Path of ``<name>-<fingerprint>.xml`` in the cache directory.
    """
    target_dir = cache_dir(directory)
    path = target_dir / f"{config.name}-{config.fingerprint()}.xml"
    if path.is_file():
        return path
    xml = f"<!-- Generated by hrpstop.robots.urdf_loader from {Path(config.urdf_path).name} -->\n"
    xml += urdf_to_spec(config).to_xml()
    try:
        target_dir.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target_dir, prefix=f".{config.name}-", suffix=".xml")
        with os.fdopen(fd, "w") as stream:
            stream.write(xml)
        os.replace(tmp, path)
    except OSError as error:
        raise RobotError(f"cannot write the generated model to {target_dir}: {error}") from error
    return path
