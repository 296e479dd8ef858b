"""Turn a humanoid URDF into an hrpstop MJCF: free joint, box soles, F/T, IMU, servos.

The URDF is read by :mod:`hrpstop.robots.urdf_reading` and described by a
:class:`~hrpstop.robots.urdf_config.HumanoidUrdfConfig`. Every link becomes a body
with the URDF inertia (diagonalised into ``diaginertia`` + ``iquat`` so any MJCF
reader accepts it); revolute joints become hinges with a position servo,
fixed and *locked* joints weld their child. The feet take the axes of the ankle
links, or of the sole links when the configuration names them; a base link whose
feet point another way than its x axis (iCub's ``root_link`` looks backwards) is
turned under the free-floating base body, so the base's axes face forward.
Geometry is simplified: each link gets a visual capsule from its origin to its
children's joint origins, chosen links get floor-only fall capsules, and the
feet get the box soles and sites of :mod:`hrpstop.robots.mjcf_parts`. Meshes
are never referenced, so the output does not depend on where the package data
lives.

Optional URDF elements take the defaults of the URDF specification: a joint
without ``<origin>`` sits at its parent's origin, a joint without ``<axis>``
turns about x, a link without ``<inertial>`` is massless. Every failure is a
:class:`~hrpstop.errors.RobotError` that names the file and the element.

The result is written to a cache directory under a name keyed by a hash of
every input (URDF text, configuration, loader version), atomically.
"""

from __future__ import annotations

import os
import tempfile
import warnings
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from hrpstop.cache import cache_dir
from hrpstop.errors import RobotError, RobotWarning
from hrpstop.robots import names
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
from hrpstop.robots.urdf_config import HumanoidUrdfConfig
from hrpstop.robots.urdf_reading import (
    facing_yaw,
    joint_axis,
    load_urdf,
    origin_transform,
    sole_frame_from_ankle,
)
from hrpstop.robots.urdf_structure import MIN_MASS, check_structure, reachable_mass

__all__ = ["convert_urdf", "urdf_to_spec"]

# [rad] a base link whose feet point within this of its x axis is not turned (the
# converted model of such a URDF is the same as before the base could be turned).
FACING_TOLERANCE = 1e-3
TURNED_SUFFIX = "_urdf"  # the welded body holding a turned base link's content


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


def _set_urdf_inertial(body: mujoco.MjsBody, inertial: Any, where: str = "") -> None:
    """Copy a URDF inertial, diagonalised: I_link = R V diag(λ) Vᵀ Rᵀ.

    Principal moments that break the triangle inequality (A + B >= C, which every
    rigid body satisfies and MuJoCo's compiler checks) are replaced by their mean, as
    MuJoCo's ``balanceinertia`` does, with a :class:`RobotWarning` that names the link
    (Romeo's URDF has two such links; a digit of ``izz`` looks lost).
    """
    origin = origin_transform(inertial)
    rot_inertial_to_link = origin[:3, :3]
    inertia = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, float)
    inertia_in_link = rot_inertial_to_link @ inertia @ rot_inertial_to_link.T
    principal, axes = np.linalg.eigh(0.5 * (inertia_in_link + inertia_in_link.T))
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    quat_wxyz = np.zeros(4)
    mujoco.mju_mat2Quat(quat_wxyz, np.ascontiguousarray(axes).ravel())
    principal = np.maximum(principal, 1e-9)
    if 2.0 * principal.max() > principal.sum() * (1.0 + 1e-9):
        mean = float(principal.mean())
        warnings.warn(
            f"{where}link {body.name!r}: principal moments of inertia "
            f"{np.round(principal, 9).tolist()} [kg m^2] break the triangle inequality "
            f"(A + B >= C); they are replaced by their mean {mean:.6g}",
            RobotWarning,
            stacklevel=2,
        )
        principal = np.full(3, mean)
    set_inertial(body, float(inertial.mass), origin[:3, 3], principal)
    body.iquat = quat_wxyz.tolist()


class _Converter:
    """Adds a URDF's links to a robot spec, one link and its child joints at a time."""

    def __init__(self, config: HumanoidUrdfConfig, links: dict, children: dict[str, list]):
        self.config = config
        self.path = Path(config.urdf_path)
        self.links = links
        self.children = children
        self.spec = new_robot_spec(config.name)
        self.joint_specs: list[JointSpec] = []
        self.feet = dict(zip(config.foot_links, names.FEET, strict=True))
        self.ankle_of = dict(zip(config.foot_links, config.ankle_links, strict=True))
        self.ankle_in_anchor: dict[str, np.ndarray] = {}  # ankle link -> its pose in its anchor

    def add_link(
        self,
        body: mujoco.MjsBody,
        link_name: str,
        anchor: mujoco.MjsBody,
        link_in_anchor: np.ndarray,
    ) -> None:
        """Add ``link_name``'s content to ``body`` and recurse into its children.

        ``anchor`` is the nearest body that moves (has a joint, or is the base)
        and ``link_in_anchor`` the link's pose in it: sites go on ``anchor``,
        because Pinocchio's MJCF reader misplaces sites on a body welded to a
        welded body.
        """
        if link_name in self.config.ankle_links:
            self.ankle_in_anchor[link_name] = link_in_anchor
        self._add_content(body, link_name, anchor, link_in_anchor)
        for joint in self.children.get(link_name, []):
            transform, movable = self._joint_transform(joint)
            pos, quat_wxyz = _pos_quat_wxyz(transform)
            child = body.add_body(name=joint.child, pos=pos, quat=quat_wxyz)
            if movable:
                js = self._joint_spec(joint)
                add_joint(self.spec, child, js)
                self.joint_specs.append(js)
                self.add_link(child, joint.child, child, np.eye(4))
            else:
                self.add_link(child, joint.child, anchor, link_in_anchor @ transform)

    def _add_content(
        self,
        body: mujoco.MjsBody,
        link_name: str,
        anchor: mujoco.MjsBody,
        link_in_anchor: np.ndarray,
    ) -> None:
        """The link's inertial, visual capsules, fall geoms and, on a foot, the sole."""
        config = self.config
        link = self.links[link_name]
        if link.inertial is not None and link.inertial.mass > MIN_MASS:
            _set_urdf_inertial(body, link.inertial, f"URDF {self.path}: ")
        else:
            # Explicitly massless (sensor frames): Pinocchio needs an inertial on every body.
            set_inertial(body, 0.0, (0, 0, 0), (0, 0, 0))
        ends = [origin_transform(j)[:3, 3] for j in self.children.get(link_name, [])]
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
        if link_name in self.feet:
            # Massless foot: the URDF's foot mass stays on the ankle link, above the
            # F/T site, so the sensor reads the ground wrench itself.
            zero = (0.0, 0.0, 0.0)
            foot_in_anchor = link_in_anchor
            if config.sole_links is not None:
                # The foot frame: at the ankle centre, with the sole link's axes.
                foot_in_anchor = link_in_anchor.copy()
                foot_in_anchor[:3, 3] = self.ankle_in_anchor[self.ankle_of[link_name]][:3, 3]
            pos, quat_wxyz = _pos_quat_wxyz(foot_in_anchor)
            add_foot(
                anchor, self.feet[link_name], config.sole, config.ankle_height, 0.0, zero, zero,
                sole_offset=config.sole_offset, contact=config.contact, pos=pos,
                quat_wxyz=quat_wxyz,
            )  # fmt: skip

    def _joint_transform(self, joint: Any) -> tuple[np.ndarray, bool]:
        """The child's pose in the parent link (a locked joint at its angle), and if it moves."""
        path = self.path
        transform = origin_transform(joint)
        locked = joint.name in self.config.locked_joints
        movable = joint.type in ("revolute", "continuous") and not locked
        if locked:
            if joint.type not in ("revolute", "continuous"):
                raise RobotError(
                    f"URDF {path}: locked joint {joint.name!r} is {joint.type!r}; "
                    "only revolute and continuous joints can be locked at an angle"
                )
            angle = self.config.locked_joints[joint.name]
            transform = transform @ _rotation_about(joint_axis(joint, path), angle)
        elif joint.type not in ("revolute", "continuous", "fixed"):
            raise RobotError(
                f"URDF {path}: joint {joint.name!r} has type {joint.type!r}; "
                "supported: revolute, continuous, fixed (or lock it in locked_joints)"
            )
        return transform, movable

    def _joint_spec(self, joint: Any) -> JointSpec:
        """The servoed hinge of a revolute or continuous URDF joint."""
        path = self.path
        limit = joint.limit
        lower = None if limit is None else limit.lower
        upper = None if limit is None else limit.upper
        if joint.type == "continuous" and (lower is None or upper is None):
            lower, upper = -np.pi, np.pi  # a servo needs a range; one turn
        if lower is None or upper is None:
            raise RobotError(
                f"URDF {path}: revolute joint {joint.name!r} has no <limit lower= "
                "upper=> (required by the URDF spec for revolute joints)"
            )
        servo = self.config.servo_class(joint.name)
        velocity = limit.velocity if limit is not None and limit.velocity else 5.0
        effort = limit.effort if limit is not None and limit.effort else 100.0
        try:
            return JointSpec(
                name=joint.name,
                axis=tuple(float(a) for a in joint_axis(joint, path)),
                range=(float(lower), float(upper)),
                velocity_limit=float(velocity),
                torque_limit=float(effort),
                armature=self.config.armature.get(joint.name, servo.armature),
                kp=servo.kp,
                kv=servo.kv,
                half_sitting=float(self.config.half_sitting.get(joint.name, 0.0)),
            )
        except RobotError as error:
            raise RobotError(f"URDF {path}: {error}") from None


def urdf_to_spec(config: HumanoidUrdfConfig) -> mujoco.MjSpec:
    """Build the robot spec of ``config`` (see the module docstring).

    Raises:
        RobotError: naming the file and the element, if the URDF cannot be
            converted (unknown links, unsupported joints, missing limits, links
            with mass that are not below the base link, ...).
    """
    path = Path(config.urdf_path)
    urdf = load_urdf(path)
    links, children = check_structure(urdf, config)
    _, dropped = reachable_mass(links, children, config.base_link)
    if dropped:
        raise RobotError(
            f"URDF {path}: links {dropped} carry mass but are not below the base link "
            f"{config.base_link!r}; choose the URDF's root link as base_link"
        )
    if config.sole_links is not None:
        for ankle, sole in zip(config.ankle_links, config.sole_links, strict=True):
            height, offset = sole_frame_from_ankle(urdf, ankle, sole, path)[:2]
            given = (config.ankle_height, *config.sole_offset)
            if not np.allclose((height, *offset), given, rtol=0.0, atol=1e-9):
                raise RobotError(
                    f"URDF {path}: sole link {sole!r} puts the sole {height:.6f} m below the "
                    f"ankle centre at offset ({offset[0]:.6f}, {offset[1]:.6f}) m; the "
                    f"configuration gives ankle_height, sole_offset = {given}"
                )
    converter = _Converter(config, links, children)
    spec = converter.spec
    # The base body's axes face the way the soles point: a URDF whose base link
    # looks backwards (iCub's root_link) is turned, under it, by the opposite yaw.
    yaw = facing_yaw(urdf, config.base_link, config.foot_links, path)
    link_in_base = np.eye(4)
    if abs(yaw) > FACING_TOLERANCE:
        link_in_base = _rotation_about(np.array([0.0, 0.0, 1.0]), -yaw)
    base = spec.worldbody.add_body(name=config.base_link, pos=[0, 0, config.base_height])
    base.add_freejoint(name=names.BASE_FREE_JOINT)
    add_imu_site(base, (link_in_base[:3, :3] @ np.asarray(config.imu_pos, float)).tolist())
    if abs(yaw) > FACING_TOLERANCE:
        pos, quat_wxyz = _pos_quat_wxyz(link_in_base)
        # Massless itself (Pinocchio needs an inertial on every body); the link's
        # inertia is on the welded body below, which both engines merge into the base.
        set_inertial(base, 0.0, (0, 0, 0), (0, 0, 0))
        body = base.add_body(name=f"{config.base_link}{TURNED_SUFFIX}", pos=pos, quat=quat_wxyz)
        converter.add_link(body, config.base_link, base, link_in_base)
    else:
        converter.add_link(base, config.base_link, base, np.eye(4))
    try:
        return finish_robot(spec, converter.joint_specs)
    except (ValueError, RobotError) as error:  # MuJoCo's compiler, or the keyframe search
        raise RobotError(f"URDF {path}: cannot finish the converted model: {error}") from None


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
