"""The sections of a robot file: their readers and the key and value checks they share.

The readers take ``[sole]``, ``[half_sitting]``, ``[servo]``, ``[walking]`` and ``[gait]``.

Each reader takes the file's path (for messages) and its parsed table, and raises a
:class:`~hrpstop.errors.RobotError` naming the file, the key and what is valid.
The file format is described in :mod:`hrpstop.robots.robot_file`.
"""

from __future__ import annotations

import warnings
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import Any

from hrpstop.errors import ConfigError, RobotError, RobotWarning
from hrpstop.robots.description import SoleGeometry
from hrpstop.robots.urdf_config import ServoClass

REFERENCE_MASS = 58.0  # [kg] kairo, whose gains scale_by_mass scales
_LEG_SERVO = ServoClass("", kp=30000.0, kv=800.0, armature=0.25)  # kairo's leg drives
_UPPER_SERVO = ServoClass("", kp=1500.0, kv=30.0, armature=0.05)  # kairo's arm drives

# The walking controller's gains a robot file may set (the layers forbid robots/ to
# import control/; tests/test_g1_walks.py checks these are fields of the dataclasses).
WALKING_IK_KEYS = {
    "free_angular_momentum": bool, "angular_momentum_weight": float,
    "swing_foot_yields": bool, "yield_foot_weight": float,
}  # fmt: skip
WALKING_STABILIZER_KEYS = {
    "dcm": float, "cop": float, "cop_time": float, "cop_margin": float,
    "state_feedback": float, "attitude": float, "cart_zmp_margin": float,
}  # fmt: skip


def check_keys(where: str, table: Mapping[str, Any], allowed: set[str], path: Path) -> None:
    """Raise a RobotError if ``table`` (at ``where``) has keys outside ``allowed``."""
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise RobotError(
            f"robot file {path}: unknown key(s) {unknown} in {where}; valid: {sorted(allowed)}"
        )


def floats_of(path: Path, key: str, value: Any, n: int) -> tuple[float, ...]:
    """``value`` as ``n`` floats, or a RobotError naming ``key``."""
    if not isinstance(value, list | tuple) or len(value) != n:
        raise RobotError(f"robot file {path}: {key} must be a list of {n} numbers, got {value!r}")
    try:
        return tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise RobotError(f"robot file {path}: {key}={value!r} holds a non-number") from None


def number_of(path: Path, key: str, value: Any) -> float:
    """``value`` as a float (not a bool), or a RobotError naming ``key``."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise RobotError(f"robot file {path}: {key} must be a number, got {value!r}")
    return float(value)


def string_of(path: Path, data: Mapping[str, Any], key: str) -> str:
    """The non-empty string ``data[key]``, or a RobotError."""
    value = data.get(key)
    if not isinstance(value, str) or not value:
        raise RobotError(f"robot file {path}: {key!r} is required (a non-empty string)")
    return value


def read_sole(
    path: Path,
    data: Mapping[str, Any],
    urdf: Path | None,
    ankle_links: tuple[str, str] | None,
    sole_links: tuple[str, str] | None = None,
):
    """The ``[sole]`` table: geometry, ankle height [m] and offset [m] (or inferred).

    With ``sole_links`` the ankle height and the offset are those of the sole
    frames from their ankles (:func:`hrpstop.robots.urdf_reading.sole_frame_from_ankle`),
    the same for both feet.
    """
    sole = data.get("sole", {})
    if sole.get("infer", False):
        if urdf is None or ankle_links is None:
            raise RobotError(f"robot file {path}: [sole] infer needs a URDF")
        if sole_links is not None:
            raise RobotError(
                f"robot file {path}: [sole] infer reads the ankle links' collision "
                "primitives; with sole_links give length, width and ankle_to_heel"
            )
        from hrpstop.robots.urdf_reading import infer_sole

        geometry, ankle_height, offset = infer_sole(urdf, ankle_links[0])
        return geometry, ankle_height, offset
    required = ["length", "width", "ankle_to_heel"]
    if sole_links is None:
        required.append("ankle_height")
    else:
        given = [k for k in ("ankle_height", "offset") if k in sole]
        if given:
            raise RobotError(f"robot file {path}: [sole] {given} come from sole_links; remove them")
    missing = [k for k in required if k not in sole]
    if missing and urdf is not None:
        raise RobotError(
            f"robot file {path}: [sole] lacks {missing}; give them, or set infer = true "
            "if the feet have box, sphere or cylinder collision geometry"
        )
    try:
        geometry = SoleGeometry(
            length=number_of(path, "sole.length", sole.get("length")),
            width=number_of(path, "sole.width", sole.get("width")),
            ankle_to_heel=number_of(path, "sole.ankle_to_heel", sole.get("ankle_to_heel")),
        )
    except ConfigError as error:
        raise RobotError(f"robot file {path}: {error}") from None
    if sole_links is not None and urdf is not None and ankle_links is not None:
        return (geometry, *_sole_frames(path, urdf, ankle_links, sole_links))
    ankle_height = number_of(path, "sole.ankle_height", sole.get("ankle_height", 0.1))
    offset = floats_of(path, "sole.offset", sole.get("offset", [0.0, 0.0]), 2)
    return geometry, ankle_height, offset


def _sole_frames(
    path: Path, urdf: Path, ankle_links: tuple[str, str], sole_links: tuple[str, str]
) -> tuple[float, tuple[float, float]]:
    """Ankle height [m] and sole offset [m] of the sole links; both feet must agree."""
    from hrpstop.robots.urdf_reading import load_urdf, sole_frame_from_ankle

    model = load_urdf(urdf)
    (h_l, (x_l, y_l), _), (h_r, (x_r, y_r), _) = (
        sole_frame_from_ankle(model, a, s, urdf)
        for a, s in zip(ankle_links, sole_links, strict=True)
    )
    if max(abs(h_l - h_r), abs(x_l - x_r), abs(y_l - y_r)) > 1e-6:
        raise RobotError(
            f"robot file {path}: the sole links {list(sole_links)} sit differently below "
            f"their ankles (ankle height {h_l:.4f} / {h_r:.4f} m, offset "
            f"({x_l:.4f}, {y_l:.4f}) / ({x_r:.4f}, {y_r:.4f}) m); one geometry serves both feet"
        )
    return h_l, (x_l, y_l)


def read_half_sitting(
    path: Path,
    data: Mapping[str, Any],
    srdf: Path | None,
    urdf_joints: Collection[str] | None = None,
) -> dict[str, float]:
    """The ``[half_sitting]`` angles [rad]: the SRDF state, then explicit joints.

    An SRDF is often written for a fuller model than the URDF it comes with (Romeo's
    names toe and eye joints that ``romeo_small.urdf`` lacks): its angles for joints
    outside ``urdf_joints`` are dropped with a :class:`RobotWarning` that lists them.
    Explicit joints stay strict (an unknown one is an error later).
    """
    table = data.get("half_sitting", {})
    angles: dict[str, float] = {}
    if "srdf_state" in table:
        if srdf is None:
            raise RobotError(f"robot file {path}: half_sitting.srdf_state needs an 'srdf' file")
        from hrpstop.robots.srdf import group_state

        state = group_state(srdf, table["srdf_state"], table.get("srdf_group"))
        if urdf_joints is not None:
            missing = sorted(j for j in state if j not in urdf_joints)
            if missing:
                warnings.warn(
                    f"robot file {path}: SRDF state {table['srdf_state']!r} of {srdf} names "
                    f"joints the URDF does not have, left out: {', '.join(missing)}",
                    RobotWarning,
                    stacklevel=2,
                )
            state = {j: v for j, v in state.items() if j in urdf_joints}
        angles.update(state)
    for joint, value in table.get("joints", {}).items():
        angles[joint] = number_of(path, f"half_sitting.joints.{joint}", value)
    return angles


def read_servo(
    path: Path, data: Mapping[str, Any], urdf: Path, base: str, ankles: tuple[str, str],
    srdf: Path | None,
) -> tuple[tuple[ServoClass, ...], dict[str, ServoClass], dict[str, float]]:  # fmt: skip
    """Servo classes, per-joint servos (scale_by_mass) and armatures."""
    table = data.get("servo", {})
    armature: dict[str, float] = {}
    if table.get("armature_from_srdf", False):
        if srdf is None:
            raise RobotError(f"robot file {path}: servo.armature_from_srdf needs an 'srdf' file")
        from hrpstop.robots.srdf import rotor_armature

        armature = rotor_armature(srdf)
    if "classes" in table:
        classes = []
        for k, entry in enumerate(table["classes"]):
            check_keys(f"servo.classes[{k}]", entry, {"pattern", "kp", "kv", "armature"}, path)
            classes.append(
                ServoClass(
                    pattern=str(entry.get("pattern", "")),
                    kp=number_of(path, f"servo.classes[{k}].kp", entry.get("kp")),
                    kv=number_of(path, f"servo.classes[{k}].kv", entry.get("kv")),
                    armature=number_of(path, f"servo.classes[{k}].armature",
                                     entry.get("armature", 0.1)),
                )
            )  # fmt: skip
        if not classes or classes[-1].pattern != "":
            raise RobotError(
                f'robot file {path}: servo.classes must end with a default (pattern = "")'
            )
        return tuple(classes), {}, armature
    if not table.get("scale_by_mass", True):
        raise RobotError(f"robot file {path}: [servo] needs classes or scale_by_mass = true")
    from hrpstop.robots.urdf_reading import link_tree, load_urdf
    from hrpstop.robots.urdf_structure import reachable_mass

    urdf_model = load_urdf(urdf)
    links, children, parent_joint = link_tree(urdf_model)
    mass, _ = reachable_mass(links, children, base)
    scale = mass / REFERENCE_MASS
    legs: set[str] = set()
    for ankle in ankles:
        link = ankle
        while link != base and link in parent_joint:
            joint = parent_joint[link]
            legs.add(joint.name)
            link = joint.parent

    def scaled(servo: ServoClass) -> ServoClass:
        return ServoClass("", servo.kp * scale, servo.kv * scale, servo.armature * scale)

    per_joint = {
        j.name: scaled(_LEG_SERVO if j.name in legs else _UPPER_SERVO)
        for j in urdf_model.robot.joints
        if j.type in ("revolute", "continuous")
    }
    return (scaled(_UPPER_SERVO),), per_joint, armature


def read_walking(
    path: Path, data: Mapping[str, Any], table: str, allowed: Mapping[str, type]
) -> tuple[tuple[str, float | bool], ...]:
    """The ``[walking.<table>]`` entries as sorted ``(field, value)`` pairs."""
    values = data.get("walking", {}).get(table, {})
    if not isinstance(values, Mapping):
        raise RobotError(f"robot file {path}: [walking.{table}] must be a table")
    check_keys(f"[walking.{table}]", values, set(allowed), path)
    out: list[tuple[str, float | bool]] = []
    for key, value in sorted(values.items()):
        if allowed[key] is bool:
            if not isinstance(value, bool):
                raise RobotError(
                    f"robot file {path}: walking.{table}.{key} must be true or false, got {value!r}"
                )
            out.append((key, value))
        else:
            out.append((key, number_of(path, f"walking.{table}.{key}", value)))
    return tuple(out)


def read_gait(path: Path, data: Mapping[str, Any]) -> dict[str, float]:
    """The ``[gait]`` table, numbers checked (missing keys are suggested later)."""
    return {k: number_of(path, f"gait.{k}", v) for k, v in data.get("gait", {}).items()}
