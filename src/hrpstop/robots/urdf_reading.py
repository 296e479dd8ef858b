"""Reading URDF files: the model, its origins, axes and link tree, and inferred soles.

The URDF is read with yourdfpy, without meshes. Optional elements take the
defaults of the URDF specification; every failure is a
:class:`~hrpstop.errors.RobotError` naming the file and the element.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hrpstop.errors import RobotError
from hrpstop.robots.description import SoleGeometry

__all__ = [
    "facing_yaw",
    "infer_sole",
    "joint_axis",
    "link_pose",
    "link_tree",
    "load_urdf",
    "origin_transform",
    "sole_frame_from_ankle",
]


_GIVE_SOLE = (
    "give [sole] length, width, ankle_to_heel and ankle_height (and offset when the sole "
    "point is not below the ankle), or sole_links with length, width and ankle_to_heel"
)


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


def origin_transform(element: Any) -> np.ndarray:
    """The element's ``<origin>`` as a 4x4 transform (identity if absent, per the URDF spec)."""
    origin = getattr(element, "origin", None)
    return np.eye(4) if origin is None else np.asarray(origin, dtype=float)


def joint_axis(joint: Any, urdf_path: Path) -> np.ndarray:
    """The joint's unit axis (x if absent, per the URDF spec)."""
    axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis, float)
    norm = float(np.linalg.norm(axis))
    if not np.isfinite(norm) or norm < 1e-9:
        raise RobotError(f"URDF {urdf_path}: joint {joint.name!r} has a zero <axis> {axis}")
    return axis / norm


def link_tree(urdf: Any) -> tuple[dict, dict[str, list], dict[str, Any]]:
    """Links by name, child joints by parent link, and the parent joint of each link."""
    links = {link.name: link for link in urdf.robot.links}
    children: dict[str, list[Any]] = {}
    parent_joint: dict[str, Any] = {}
    for joint in urdf.robot.joints:
        children.setdefault(joint.parent, []).append(joint)
        parent_joint[joint.child] = joint
    return links, children, parent_joint


def link_pose(
    urdf: Any, ancestor: str, descendant: str, path: Path, *, fixed_only: bool = False
) -> np.ndarray:
    """Pose (4x4) of link ``descendant`` in link ``ancestor``, every joint at angle 0.

    Args:
        urdf: The URDF (:func:`load_urdf`).
        ancestor: The link the pose is expressed in.
        descendant: A link below it.
        path: The URDF's path, for messages.
        fixed_only: Every joint on the way must be fixed (a frame welded to the ancestor).

    Raises:
        RobotError: if ``descendant`` is not below ``ancestor``, or (``fixed_only``) a
            joint on the way moves.
    """
    _, _, parent_joint = link_tree(urdf)
    transform, link = np.eye(4), descendant
    while link != ancestor:
        joint = parent_joint.get(link)
        if joint is None:
            raise RobotError(f"URDF {path}: link {descendant!r} is not below link {ancestor!r}")
        if fixed_only and joint.type != "fixed":
            raise RobotError(
                f"URDF {path}: link {descendant!r} must be welded to {ancestor!r}, but joint "
                f"{joint.name!r} between them is {joint.type!r}"
            )
        transform = origin_transform(joint) @ transform
        link = joint.parent
    return transform


def sole_frame_from_ankle(
    urdf: Any, ankle_link: str, sole_link: str, path: Path
) -> tuple[float, tuple[float, float], np.ndarray]:
    """Ankle height [m], sole offset [m] and sole axes of a sole frame welded to the ankle link.

    ``sole_link``'s origin is the sole reference point on the sole bottom, its z axis
    the sole normal (up) and its x axis the foot's forward direction (e.g. iCub's
    ``l_sole``). Returns the ankle centre's height above that point, the point's
    (x, y) from the ankle centre in the sole's axes, and the sole's axes in the
    ankle link (3x3).

    Raises:
        RobotError: if the sole link is not welded below the ankle link, or the ankle
            centre is not above the sole along the sole's z axis.
    """
    transform = link_pose(urdf, ankle_link, sole_link, path, fixed_only=True)
    rot, pos = transform[:3, :3], transform[:3, 3]
    sole_from_ankle = rot.T @ pos  # the sole origin from the ankle centre, sole axes [m]
    height = -float(sole_from_ankle[2])
    if height <= 0.0:
        raise RobotError(
            f"URDF {path}: sole link {sole_link!r} is {-height:.4f} m above the ankle "
            f"link {ankle_link!r} along its own z axis; a sole frame's z must point up "
            "from the sole bottom towards the ankle"
        )
    return height, (float(sole_from_ankle[0]), float(sole_from_ankle[1])), rot


def facing_yaw(urdf: Any, base_link: str, foot_links: tuple[str, str], path: Path) -> float:
    """Yaw [rad] of the feet's x axes in the base link, every joint at angle 0.

    The mean direction of the two feet, projected on the base's horizontal plane.
    """
    heading = np.zeros(2)
    for foot in foot_links:
        rot = link_pose(urdf, base_link, foot, path)[:3, :3]
        heading += rot[:2, 0]
    if float(np.linalg.norm(heading)) < 1e-6:
        raise RobotError(
            f"URDF {path}: the x axes of {list(foot_links)} are vertical or opposed in "
            f"{base_link!r}; the sole frames must point forward"
        )
    return float(np.arctan2(heading[1], heading[0]))


def _collision_points(link: Any, transform: np.ndarray, path: Path) -> list[np.ndarray]:
    """Points of a link's collision primitives, in the frame ``transform`` maps from."""
    points = []
    for k, collision in enumerate(link.collisions):
        pose = transform @ origin_transform(collision)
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
                "cannot be inferred from meshes; " + _GIVE_SOLE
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
                stack.append((joint.child, transform @ origin_transform(joint)))
    if not points:
        raise RobotError(
            f"URDF {path}: the foot {ankle_link!r} has no collision geometry to infer the sole "
            "from; " + _GIVE_SOLE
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
            f"{length:.3f} m x {width:.3f} m; " + _GIVE_SOLE
        )
    if bottom >= 0:
        raise RobotError(
            f"URDF {path}: the foot's lowest collision point is {bottom:.3f} m above the "
            f"ankle of {ankle_link!r}; the ankle link's z axis must point up"
        )
    sole = SoleGeometry(length=length, width=width, ankle_to_heel=round(0.5 * length, 5))
    offset = (round(0.5 * (x0 + x1), 5), round(0.5 * (y0 + y1), 5))
    return sole, round(-bottom, 5), offset
