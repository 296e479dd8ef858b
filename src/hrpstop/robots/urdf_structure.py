"""The structure of a humanoid URDF: its link tree, checked against a configuration.

:func:`check_structure` maps links and child joints and checks every name a
:class:`~hrpstop.robots.urdf_config.HumanoidUrdfConfig` gives (base, ankles, soles,
head, fall links, joints) against the file; :func:`reachable_mass` finds the mass
below the base link. Every failure is a :class:`~hrpstop.errors.RobotError` naming the
file and the element.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from hrpstop.errors import RobotError
from hrpstop.robots import names
from hrpstop.robots.urdf_config import HumanoidUrdfConfig

__all__ = ["MIN_MASS", "check_structure", "reachable_mass"]

MIN_MASS = 1e-6  # [kg] links lighter than this get no inertial (welded, massless)


def check_structure(urdf: Any, config: HumanoidUrdfConfig) -> tuple[dict, dict[str, list]]:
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
    if config.sole_links is not None:
        wanted.update(
            {f"{s} sole link": a for s, a in zip(names.SIDES, config.sole_links, strict=True)}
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


def reachable_mass(links: dict, children: dict[str, list], root: str) -> tuple[float, list]:
    """Mass of the links below ``root`` and the massive links not below it."""
    seen, stack = set(), [root]
    while stack:
        link = stack.pop()
        if link in seen:
            continue  # a cycle; check_structure reports it
        seen.add(link)
        stack.extend(j.child for j in children.get(link, []))
    mass = lambda link: 0.0 if link.inertial is None else float(link.inertial.mass)  # noqa: E731
    dropped = [n for n, link in links.items() if n not in seen and mass(link) > MIN_MASS]
    return math.fsum(mass(links[n]) for n in sorted(seen)), dropped  # the same in every process
