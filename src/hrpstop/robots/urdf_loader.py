"""Turn a humanoid URDF into an hrpstop MJCF: free joint, box soles, F/T, IMU, servos.

The URDF is read with yourdfpy (no meshes loaded). Every link becomes a body
with the URDF inertia (diagonalised into ``diaginertia`` + ``iquat`` so any MJCF
reader accepts it); revolute joints become hinges with a position servo,
fixed and *locked* joints weld their child. Geometry is simplified: each link
gets a visual capsule from its origin to its children's joint origins, chosen
links get floor-only fall capsules, and the feet get the box soles and sites of
:mod:`hrpstop.robots.mjcf_parts`. Meshes are never referenced, so the output
does not depend on where the package data lives.

Optional URDF elements take the defaults of the URDF specification: a joint
without ``<origin>`` sits at its parent's origin, a joint without ``<axis>``
turns about x, a link without ``<inertial>`` is massless. Every failure is a
:class:`~hrpstop.errors.RobotError` that names the file and the element.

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
from typing import Any

import mujoco
import numpy as np

from hrpstop.cache import cache_dir
from hrpstop.errors import RobotError
from hrpstop.robots import names
from hrpstop.robots.description import SoleGeometry
from hrpstop.robots.mjcf_parts import (
    JointSpec,
    SoleContact,
    add_fall_geom,
    add_foot,
    add_imu_site,
    add_joint,
    add_visual_geom,
    finish_robot,
    new_robot_spec,
    set_inertial,
)

__all__ = [
    "LOADER_VERSION",
    "HumanoidUrdfConfig",
    "ServoClass",
    "SoleContact",
    "cache_dir",
    "convert_urdf",
    "infer_sole",
    "load_urdf",
    "urdf_to_spec",
]

LOADER_VERSION = "4"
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
        sole_offset: sole reference point (x, y) from the ankle centre, in the
            ankle link frame [m]; the sole rectangle is centred laterally on it.
        contact: sole contact parameters (None: MuJoCo's defaults, friction 1).
        servo_by_joint: servo of individual joints, before ``servo_classes``.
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


def _set_urdf_inertial(body: mujoco.MjsBody, inertial: Any) -> None:
    """Copy a URDF inertial, diagonalised: I_link = R V diag(λ) Vᵀ Rᵀ."""
    origin = _origin(inertial)
    rot_inertial_to_link = origin[:3, :3]
    inertia = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, float)
    inertia_in_link = rot_inertial_to_link @ inertia @ rot_inertial_to_link.T
    principal, axes = np.linalg.eigh(0.5 * (inertia_in_link + inertia_in_link.T))
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    quat_wxyz = np.zeros(4)
    mujoco.mju_mat2Quat(quat_wxyz, np.ascontiguousarray(axes).ravel())
    set_inertial(body, float(inertial.mass), origin[:3, 3], np.maximum(principal, 1e-9))
    body.iquat = quat_wxyz.tolist()


def load_urdf(path: Path | str) -> Any:
    """Read a URDF with yourdfpy (no meshes, no scene graph).

    Raises:
        RobotError: if the file is missing or is not a URDF yourdfpy can read.
    """
    import yourdfpy

    path = Path(path)
    if not path.is_file():
        raise RobotError(f"URDF file {path} does not exist")
    try:
        return yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    except Exception as error:  # yourdfpy and lxml raise assorted errors on bad files
        raise RobotError(f"cannot read URDF {path}: {type(error).__name__}: {error}") from error


def _origin(element: Any) -> np.ndarray:
    """The element's ``<origin>`` as a 4x4 transform (identity if absent, per the URDF spec)."""
    origin = getattr(element, "origin", None)
    return np.eye(4) if origin is None else np.asarray(origin, dtype=float)


def _axis(joint: Any, urdf_path: Path) -> np.ndarray:
    """The joint's unit axis (x if absent, per the URDF spec)."""
    axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis, float)
    norm = float(np.linalg.norm(axis))
    if not np.isfinite(norm) or norm < 1e-9:
        raise RobotError(f"URDF {urdf_path}: joint {joint.name!r} has a zero <axis> {axis}")
    return axis / norm


def _structure_of(urdf: Any) -> tuple[dict, dict[str, list], dict[str, Any]]:
    """Links by name, child joints by parent link, and the parent joint of each link."""
    links = {link.name: link for link in urdf.robot.links}
    children: dict[str, list[Any]] = {}
    parent_joint: dict[str, Any] = {}
    for joint in urdf.robot.joints:
        children.setdefault(joint.parent, []).append(joint)
        parent_joint[joint.child] = joint
    return links, children, parent_joint


def _structure(urdf: Any, config: HumanoidUrdfConfig) -> tuple[dict, dict[str, list]]:
    """Links by name and child joints by parent link; check the configured names."""
    path = Path(config.urdf_path)
    links = {link.name: link for link in urdf.robot.links}
    children: dict[str, list[Any]] = {}
    parent_of: dict[str, str] = {}
    for joint in urdf.robot.joints:
        for end in (joint.parent, joint.child):
            if end not in links:
                raise RobotError(
                    f"URDF {path}: joint {joint.name!r} refers to link {end!r}, "
                    "which the file does not define"
                )
        if joint.child in parent_of:
            raise RobotError(
                f"URDF {path}: link {joint.child!r} is the child of two joints "
                f"(parents {parent_of[joint.child]!r} and {joint.parent!r}); a URDF is a tree"
            )
        children.setdefault(joint.parent, []).append(joint)
        parent_of[joint.child] = joint.parent
    for start in parent_of:
        link, visited = start, {start}
        while link in parent_of:
            link = parent_of[link]
            if link in visited:
                raise RobotError(f"URDF {path}: the joints above link {start!r} form a cycle")
            visited.add(link)
    wanted = {"base link": config.base_link}
    wanted.update(
        {f"{s} ankle link": a for s, a in zip(names.SIDES, config.ankle_links, strict=True)}
    )
    if config.head_link:
        wanted["head link"] = config.head_link
    wanted.update({f"fall link {k!r}": k for k in config.fall_links})
    for role, link in wanted.items():
        if link not in links:
            raise RobotError(
                f"URDF {path}: {role} {link!r} is not a link of the file; links: "
                f"{', '.join(sorted(links))}"
            )
    for side, ankle in zip(names.SIDES, config.ankle_links, strict=True):
        link = ankle
        while link != config.base_link:
            if link not in parent_of:
                raise RobotError(
                    f"URDF {path}: {side} ankle link {ankle!r} is not below the base link "
                    f"{config.base_link!r}"
                )
            link = parent_of[link]
    all_joints = {j.name for j in urdf.robot.joints}
    for role, joints in (("half_sitting", config.half_sitting), ("locked", config.locked_joints)):
        for joint in joints:
            if joint not in all_joints:
                raise RobotError(
                    f"URDF {path}: {role} names joint {joint!r}, which the file does not define"
                )
    return links, children


def _reachable_mass(links: dict, children: dict[str, list], root: str) -> tuple[float, list]:
    """Mass of the links below ``root`` and the massive links not below it."""
    seen, stack = set(), [root]
    while stack:
        link = stack.pop()
        if link in seen:
            continue  # a cycle; _structure reports it
        seen.add(link)
        stack.extend(j.child for j in children.get(link, []))
    mass = lambda link: 0.0 if link.inertial is None else float(link.inertial.mass)  # noqa: E731
    dropped = [n for n, link in links.items() if n not in seen and mass(link) > MIN_MASS]
    return sum(mass(links[n]) for n in seen), dropped


def urdf_to_spec(config: HumanoidUrdfConfig) -> mujoco.MjSpec:
    """Build the robot spec of ``config`` (see the module docstring).

    Raises:
        RobotError: naming the file and the element, if the URDF cannot be
            converted (unknown links, unsupported joints, missing limits, links
            with mass that are not below the base link, ...).
    """
    path = Path(config.urdf_path)
    urdf = load_urdf(path)
    links, children = _structure(urdf, config)
    _, dropped = _reachable_mass(links, children, config.base_link)
    if dropped:
        raise RobotError(
            f"URDF {path}: links {dropped} carry mass but are not below the base link "
            f"{config.base_link!r}; choose the URDF's root link as base_link"
        )

    spec = new_robot_spec(config.name)
    joint_specs: list[JointSpec] = []
    feet = dict(zip(config.ankle_links, names.FEET, strict=True))

    def add_link(
        body: mujoco.MjsBody, link_name: str, anchor: mujoco.MjsBody, link_in_anchor: np.ndarray
    ) -> None:
        """Add ``link_name``'s content to ``body`` and recurse into its children.

        ``anchor`` is the nearest body that moves (has a joint, or is the base)
        and ``link_in_anchor`` the link's pose in it: sites go on ``anchor``,
        because Pinocchio's MJCF reader misplaces sites on a body welded to a
        welded body.
        """
        link = links[link_name]
        if link.inertial is not None and link.inertial.mass > MIN_MASS:
            _set_urdf_inertial(body, link.inertial)
        else:
            # Explicitly massless (sensor frames): Pinocchio needs an inertial on every body.
            set_inertial(body, 0.0, (0, 0, 0), (0, 0, 0))
        ends = [_origin(j)[:3, 3] for j in children.get(link_name, [])]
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
            pos, quat_wxyz = _pos_quat_wxyz(link_in_anchor)
            add_foot(
                anchor, feet[link_name], config.sole, config.ankle_height, 0.0, zero, zero,
                sole_offset=config.sole_offset, contact=config.contact, pos=pos,
                quat_wxyz=quat_wxyz,
            )  # fmt: skip
        for joint in children.get(link_name, []):
            transform = _origin(joint)
            locked = joint.name in config.locked_joints
            movable = joint.type in ("revolute", "continuous") and not locked
            if locked:
                if joint.type not in ("revolute", "continuous"):
                    raise RobotError(
                        f"URDF {path}: locked joint {joint.name!r} is {joint.type!r}; "
                        "only revolute and continuous joints can be locked at an angle"
                    )
                angle = config.locked_joints[joint.name]
                transform = transform @ _rotation_about(_axis(joint, path), angle)
            elif joint.type not in ("revolute", "continuous", "fixed"):
                raise RobotError(
                    f"URDF {path}: joint {joint.name!r} has type {joint.type!r}; "
                    "supported: revolute, continuous, fixed (or lock it in locked_joints)"
                )
            pos, quat_wxyz = _pos_quat_wxyz(transform)
            child = body.add_body(name=joint.child, pos=pos, quat=quat_wxyz)
            if movable:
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
                servo = config.servo_class(joint.name)
                velocity = limit.velocity if limit is not None and limit.velocity else 5.0
                effort = limit.effort if limit is not None and limit.effort else 100.0
                try:
                    js = JointSpec(
                        name=joint.name,
                        axis=tuple(float(a) for a in _axis(joint, path)),
                        range=(float(lower), float(upper)),
                        velocity_limit=float(velocity),
                        torque_limit=float(effort),
                        armature=config.armature.get(joint.name, servo.armature),
                        kp=servo.kp,
                        kv=servo.kv,
                        half_sitting=float(config.half_sitting.get(joint.name, 0.0)),
                    )
                except RobotError as error:
                    raise RobotError(f"URDF {path}: {error}") from None
                add_joint(spec, child, js)
                joint_specs.append(js)
                add_link(child, joint.child, child, np.eye(4))
            else:
                add_link(child, joint.child, anchor, link_in_anchor @ transform)

    base = spec.worldbody.add_body(name=config.base_link, pos=[0, 0, config.base_height])
    base.add_freejoint(name=names.BASE_FREE_JOINT)
    add_imu_site(base, config.imu_pos)
    add_link(base, config.base_link, base, np.eye(4))
    try:
        return finish_robot(spec, joint_specs)
    except (ValueError, RobotError) as error:  # MuJoCo's compiler, or the keyframe search
        raise RobotError(f"URDF {path}: cannot finish the converted model: {error}") from None


def _collision_points(link: Any, transform: np.ndarray, path: Path) -> list[np.ndarray]:
    """Points of a link's collision primitives, in the frame ``transform`` maps from."""
    points = []
    for k, collision in enumerate(link.collisions):
        pose = transform @ _origin(collision)
        geometry = collision.geometry
        if geometry.sphere is not None:
            # A sphere touches the floor at one point: its bottom, along the frame's -z.
            bottom = pose[:3, 3] - np.array([0.0, 0.0, float(geometry.sphere.radius)])
            points.append(bottom)
            continue
        elif geometry.box is not None:
            hx, hy, hz = 0.5 * np.asarray(geometry.box.size, float)
            local = [np.array([a, b, c]) for a in (-hx, hx) for b in (-hy, hy) for c in (-hz, hz)]
        elif geometry.cylinder is not None:
            r, h = float(geometry.cylinder.radius), float(geometry.cylinder.length)
            angles = np.linspace(0, 2 * np.pi, 16, endpoint=False)
            local = [
                np.array([r * np.cos(a), r * np.sin(a), z]) for a in angles for z in (-h / 2, h / 2)
            ]
        else:
            raise RobotError(
                f"URDF {path}: link {link.name!r} collision {k} is a mesh (or empty); the sole "
                "cannot be inferred from meshes, give [sole] length, width and ankle_to_heel"
            )
        points += [pose[:3, :3] @ q + pose[:3, 3] for q in local]
    return points


def infer_sole(
    urdf_path: Path | str, ankle_link: str, tolerance: float = 0.005
) -> tuple[SoleGeometry, float, tuple[float, float]]:
    """Infer a rectangular sole from the collision primitives of the foot.

    The foot is ``ankle_link`` and every link welded below it (fixed joints).
    Points within ``tolerance`` of the lowest one are the contact patch; its
    bounding rectangle, in the ankle link frame, is the sole. Spheres count by
    their lowest point, boxes and cylinders by their corners. The sole
    reference point is the rectangle's centre.

    Args:
        urdf_path: the URDF file.
        ankle_link: the link after the ankle-roll joint (axes aligned with the sole).
        tolerance: height band of the contact patch [m].

    Returns:
        The sole (centred on its reference point), the ankle height above the
        sole bottom [m], and the reference point's (x, y) in the ankle frame [m].

    Raises:
        RobotError: if the foot has no collision primitives, only meshes, or a
            patch too small to stand on.
    """
    path = Path(urdf_path)
    urdf = load_urdf(path)
    links = {link.name: link for link in urdf.robot.links}
    if ankle_link not in links:
        raise RobotError(f"URDF {path}: ankle link {ankle_link!r} is not a link of the file")
    children: dict[str, list[Any]] = {}
    for joint in urdf.robot.joints:
        children.setdefault(joint.parent, []).append(joint)
    points: list[np.ndarray] = []
    stack = [(ankle_link, np.eye(4))]
    while stack:
        name, transform = stack.pop()
        points += _collision_points(links[name], transform, path)
        for joint in children.get(name, []):
            if joint.type == "fixed":
                stack.append((joint.child, transform @ _origin(joint)))
    if not points:
        raise RobotError(
            f"URDF {path}: the foot {ankle_link!r} has no collision geometry to infer the sole "
            "from; give [sole] length, width and ankle_to_heel"
        )
    cloud = np.array(points)  # (n, 3)
    bottom = float(cloud[:, 2].min())
    patch = cloud[cloud[:, 2] <= bottom + tolerance]
    (x0, y0), (x1, y1) = patch[:, :2].min(axis=0), patch[:, :2].max(axis=0)
    # Rounded to 0.1 mm: the collision primitives are not more precise than that.
    x0, x1, y0, y1 = (round(float(v), 4) for v in (x0, x1, y0, y1))
    length, width = round(x1 - x0, 4), round(y1 - y0, 4)
    if length < 0.02 or width < 0.02:
        raise RobotError(
            f"URDF {path}: the lowest collision points of {ankle_link!r} span only "
            f"{length:.3f} m x {width:.3f} m; give [sole] length, width and ankle_to_heel"
        )
    if bottom >= 0:
        raise RobotError(
            f"URDF {path}: the foot's lowest collision point is {bottom:.3f} m above the "
            f"ankle of {ankle_link!r}; the ankle link's z axis must point up"
        )
    sole = SoleGeometry(length=length, width=width, ankle_to_heel=round(0.5 * length, 5))
    offset = (round(0.5 * (x0 + x1), 5), round(0.5 * (y0 + y1), 5))
    return sole, round(-bottom, 5), offset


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
