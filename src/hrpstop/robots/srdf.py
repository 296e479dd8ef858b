"""A generic reader for the two things hrpstop takes from an SRDF file.

* a ``<group_state>`` (for example ``half_sitting``): joint angles [rad];
* ``<rotor_params>``: rotor inertia and gear ratio per joint, turned into the
  reflected inertia (armature) rotor inertia x gear ratio² [kg m²].

Both are read with the standard library; an unreadable file, or a state the
file lacks, is a :class:`~hrpstop.errors.RobotError` that lists what exists.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from hrpstop.errors import RobotError

__all__ = ["group_state", "rotor_armature"]


def _root(path: Path | str) -> ET.Element:
    path = Path(path)
    if not path.is_file():
        raise RobotError(f"SRDF file {path} does not exist")
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as error:
        raise RobotError(f"SRDF {path} is not valid XML: {error}") from error


def group_state(path: Path | str, state: str, group: str | None = None) -> dict[str, float]:
    """The single-valued joint angles of group state ``state`` [rad].

    Args:
        path: the SRDF file.
        state: the ``<group_state name=...>``.
        group: its ``group`` attribute, if several states share the name.

    Raises:
        RobotError: if the file has no such state (the message lists the
            states it has) or a value is not a number.
    """
    root = _root(path)
    states = [s for s in root.iter("group_state") if s.get("name") == state]
    if group is not None:
        states = [s for s in states if s.get("group") == group]
    if not states:
        have = sorted(
            {f"{s.get('name')} (group {s.get('group')})" for s in root.iter("group_state")}
        )
        raise RobotError(
            f"SRDF {path} has no group_state {state!r}"
            + (f" in group {group!r}" if group else "")
            + f"; it has: {', '.join(have) or 'none'}"
        )
    angles: dict[str, float] = {}
    for element in states:
        for joint in element.iter("joint"):
            name, values = joint.get("name", ""), joint.get("value", "").split()
            if len(values) != 1:
                continue  # multi-DoF joints (the free flyer) are not hrpstop's business
            try:
                angles[name] = float(values[0])
            except ValueError:
                raise RobotError(
                    f"SRDF {path}: group_state {state!r} joint {name!r} value {values[0]!r} "
                    "is not a number"
                ) from None
    return angles


def rotor_armature(path: Path | str) -> dict[str, float]:
    """Reflected rotor inertia rotor_inertia x gear_ratio² per joint [kg m²] (empty if none)."""
    root = _root(path)
    armature: dict[str, float] = {}
    for rotor in root.iter("rotor_params"):
        for joint in rotor.iter("joint"):
            try:
                inertia, ratio = float(joint.get("mass", 0)), float(joint.get("gear_ratio", 1))
            except ValueError:
                raise RobotError(
                    f"SRDF {path}: rotor_params of joint {joint.get('name')!r} are not numbers"
                ) from None
            armature[joint.get("name", "")] = inertia * ratio * ratio
    return armature
