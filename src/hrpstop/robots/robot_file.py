"""Robots from a TOML file: :func:`load_robot_file`.

A robot file names a URDF (or an MJCF already in hrpstop's conventions) and
the few facts a URDF does not hold. Paths are relative to the file, or
prefixed with ``example-robot-data:`` / ``hrpstop:`` (see
:mod:`hrpstop.robots.resources`). A complete example, TALOS::

    name = "talos"
    title = "TALOS (PAL Robotics)"
    urdf = "example-robot-data:talos_data/robots/talos_reduced.urdf"
    srdf = "example-robot-data:talos_data/srdf/talos.srdf"  # optional
    base_link = "base_link"
    torso_link = "torso_2_link"
    ankle_links = ["leg_left_6_link", "leg_right_6_link"]  # after the ankle-roll joints
    head_link = "head_2_link"           # optional: gets a fall sphere
    head_sphere = [0.0, 0.0, 0.1, 0.12]  # x, y, z, radius in the head link [m]
    imu_position = [0.0, 0.0, 0.0]      # in the base link [m]

    [sole]            # or: infer = true (from the foot's collision primitives)
    length = 0.20             # [m]
    width = 0.12              # [m]
    ankle_to_heel = 0.10      # [m] reference point to heel edge
    ankle_height = 0.107      # [m] ankle centre above the sole bottom
    offset = [0.0, 0.0]       # [m] reference point from the ankle, ankle frame

    [half_sitting]
    srdf_state = "half_sitting"               # read from the SRDF (optional)
    joints = { leg_left_6_joint = 0.0 }       # explicit angles [rad], override the SRDF

    [locked_joints]                           # welded at an angle [rad]
    gripper_left_joint = 0.0

    [servo]
    scale_by_mass = true      # kairo's gains x mass / 58 kg (legs and upper body)
    armature_from_srdf = true # rotor inertia x gear ratio² from the SRDF rotor_params
    # or classes, first match of the substring wins, "" is the default:
    # classes = [{ pattern = "leg_", kp = 45000.0, kv = 1200.0, armature = 0.1 }, ...]

    [contact]                 # sole boxes (MuJoCo's meaning); optional
    friction = [1.0, 0.005, 0.0001]
    solref = [0.02, 1.0]
    solimp = [0.9, 0.95, 0.001, 0.5, 2.0]

    [fall_links]              # floor-only capsules: link = radius [m]
    base_link = 0.12

    [gait]                    # optional; missing keys are suggested from the legs
    step_length = 0.2         # [m]
    single_support = 0.8      # [s]
    double_support = 0.1      # [s]
    step_width = 0.17         # [m]

    [walking.ik]              # optional: the walking controller's defaults for this robot
    free_angular_momentum = false   # IkGains fields (WALKING_IK_KEYS)
    [walking.stabilizer]
    state_feedback = 0.03           # StabilizerGains fields (WALKING_STABILIZER_KEYS)

The ``[walking]`` tables are used when the walking configuration gives no IK
or stabilizer gains (a caller's explicit gains win); a robot without them gets
the controller's defaults.

Unknown keys are errors (a typo must not be silently ignored).
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hrpstop.errors import ConfigError, RobotError
from hrpstop.robots.description import RobotDescription, SoleGeometry
from hrpstop.robots.mjcf_parts import SoleContact
from hrpstop.robots.resources import resolve_data_path
from hrpstop.robots.urdf_config import HumanoidUrdfConfig, ServoClass

__all__ = [
    "REFERENCE_MASS",
    "WALKING_IK_KEYS",
    "WALKING_STABILIZER_KEYS",
    "load_robot_file",
    "read_robot_file",
    "robot_file_config",
]

REFERENCE_MASS = 58.0  # [kg] kairo, whose gains scale_by_mass scales
_LEG_SERVO = ServoClass("", kp=30000.0, kv=800.0, armature=0.25)  # kairo's leg drives
_UPPER_SERVO = ServoClass("", kp=1500.0, kv=30.0, armature=0.05)  # kairo's arm drives

_TOP_KEYS = {
    "name", "title", "urdf", "mjcf", "srdf", "base_link", "torso_link", "ankle_links",
    "head_link", "head_sphere", "imu_position", "base_height", "sole", "half_sitting",
    "locked_joints", "servo", "contact", "fall_links", "gait", "walking",
}  # fmt: skip
# The walking controller's gains a robot file may set (the layers forbid robots/ to
# import control/; tests/test_g1_walks.py checks these are fields of the dataclasses).
WALKING_IK_KEYS = {"free_angular_momentum": bool, "angular_momentum_weight": float}
WALKING_STABILIZER_KEYS = {
    "dcm": float, "cop": float, "cop_time": float, "cop_margin": float,
    "state_feedback": float, "attitude": float,
}  # fmt: skip
_SECTION_KEYS = {
    "sole": {"length", "width", "ankle_to_heel", "ankle_height", "offset", "infer"},
    "half_sitting": {"srdf_state", "srdf_group", "joints"},
    "servo": {"scale_by_mass", "armature_from_srdf", "classes"},
    "contact": {"friction", "solref", "solimp"},
    "gait": {"step_length", "single_support", "double_support", "step_width"},
    "walking": {"ik", "stabilizer"},
}


def _check_keys(where: str, table: Mapping[str, Any], allowed: set[str], path: Path) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise RobotError(
            f"robot file {path}: unknown key(s) {unknown} in {where}; valid: {sorted(allowed)}"
        )


def _floats(path: Path, key: str, value: Any, n: int) -> tuple[float, ...]:
    if not isinstance(value, list | tuple) or len(value) != n:
        raise RobotError(f"robot file {path}: {key} must be a list of {n} numbers, got {value!r}")
    try:
        return tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise RobotError(f"robot file {path}: {key}={value!r} holds a non-number") from None


def _number(path: Path, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise RobotError(f"robot file {path}: {key} must be a number, got {value!r}")
    return float(value)


def _string(path: Path, data: Mapping[str, Any], key: str) -> str:
    value = data.get(key)
    if not isinstance(value, str) or not value:
        raise RobotError(f"robot file {path}: {key!r} is required (a non-empty string)")
    return value


def read_robot_file(path: Path | str) -> dict[str, Any]:
    """The parsed TOML of a robot file, its keys checked.

    Raises:
        RobotError: if the file is missing, is not TOML, or has unknown keys.
    """
    path = Path(path)
    if not path.is_file():
        raise RobotError(f"robot file {path} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise RobotError(f"robot file {path} is not valid TOML: {error}") from None
    _check_keys("the top level", data, _TOP_KEYS, path)
    for section, allowed in _SECTION_KEYS.items():
        value = data.get(section, {})
        if not isinstance(value, Mapping):
            raise RobotError(f"robot file {path}: [{section}] must be a table")
        _check_keys(f"[{section}]", value, allowed, path)
    if ("urdf" in data) == ("mjcf" in data):
        raise RobotError(f"robot file {path}: give exactly one of 'urdf' and 'mjcf'")
    return data


def _sole(path: Path, data: Mapping[str, Any], urdf: Path | None, ankle_link: str | None):
    sole = data.get("sole", {})
    if sole.get("infer", False):
        if urdf is None or ankle_link is None:
            raise RobotError(f"robot file {path}: [sole] infer needs a URDF")
        from hrpstop.robots.urdf_reading import infer_sole

        geometry, ankle_height, offset = infer_sole(urdf, ankle_link)
        return geometry, ankle_height, offset
    missing = [k for k in ("length", "width", "ankle_to_heel", "ankle_height") if k not in sole]
    if missing and urdf is not None:
        raise RobotError(
            f"robot file {path}: [sole] lacks {missing}; give them or set infer = true"
        )
    try:
        geometry = SoleGeometry(
            length=_number(path, "sole.length", sole.get("length")),
            width=_number(path, "sole.width", sole.get("width")),
            ankle_to_heel=_number(path, "sole.ankle_to_heel", sole.get("ankle_to_heel")),
        )
    except ConfigError as error:
        raise RobotError(f"robot file {path}: {error}") from None
    ankle_height = _number(path, "sole.ankle_height", sole.get("ankle_height", 0.1))
    offset = _floats(path, "sole.offset", sole.get("offset", [0.0, 0.0]), 2)
    return geometry, ankle_height, offset


def _half_sitting(path: Path, data: Mapping[str, Any], srdf: Path | None) -> dict[str, float]:
    table = data.get("half_sitting", {})
    angles: dict[str, float] = {}
    if "srdf_state" in table:
        if srdf is None:
            raise RobotError(f"robot file {path}: half_sitting.srdf_state needs an 'srdf' file")
        from hrpstop.robots.srdf import group_state

        angles.update(group_state(srdf, table["srdf_state"], table.get("srdf_group")))
    for joint, value in table.get("joints", {}).items():
        angles[joint] = _number(path, f"half_sitting.joints.{joint}", value)
    return angles


def _servo(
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
            _check_keys(f"servo.classes[{k}]", entry, {"pattern", "kp", "kv", "armature"}, path)
            classes.append(
                ServoClass(
                    pattern=str(entry.get("pattern", "")),
                    kp=_number(path, f"servo.classes[{k}].kp", entry.get("kp")),
                    kv=_number(path, f"servo.classes[{k}].kv", entry.get("kv")),
                    armature=_number(path, f"servo.classes[{k}].armature",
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
    from hrpstop.robots.urdf_loader import _reachable_mass
    from hrpstop.robots.urdf_reading import link_tree, load_urdf

    urdf_model = load_urdf(urdf)
    links, children, parent_joint = link_tree(urdf_model)
    mass, _ = _reachable_mass(links, children, base)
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


def _walking(
    path: Path, data: Mapping[str, Any], table: str, allowed: Mapping[str, type]
) -> tuple[tuple[str, float | bool], ...]:
    """The ``[walking.<table>]`` entries as sorted ``(field, value)`` pairs."""
    values = data.get("walking", {}).get(table, {})
    if not isinstance(values, Mapping):
        raise RobotError(f"robot file {path}: [walking.{table}] must be a table")
    _check_keys(f"[walking.{table}]", values, set(allowed), path)
    out: list[tuple[str, float | bool]] = []
    for key, value in sorted(values.items()):
        if allowed[key] is bool:
            if not isinstance(value, bool):
                raise RobotError(
                    f"robot file {path}: walking.{table}.{key} must be true or false, got {value!r}"
                )
            out.append((key, value))
        else:
            out.append((key, _number(path, f"walking.{table}.{key}", value)))
    return tuple(out)


def _gait(path: Path, data: Mapping[str, Any]) -> dict[str, float]:
    return {k: _number(path, f"gait.{k}", v) for k, v in data.get("gait", {}).items()}


def robot_file_config(path: Path | str) -> HumanoidUrdfConfig:
    """How :mod:`hrpstop.robots.urdf_loader` reads the URDF of robot file ``path``.

    Raises:
        RobotError: naming the file and the key, for any missing or invalid entry.
    """
    path = Path(path).resolve()
    data = read_robot_file(path)
    if "urdf" not in data:
        raise RobotError(f"robot file {path} names an MJCF, not a URDF")
    here = path.parent
    urdf = resolve_data_path(_string(path, data, "urdf"), here, f"robot file {path}: urdf")
    srdf = None
    if "srdf" in data:
        srdf = resolve_data_path(_string(path, data, "srdf"), here, f"robot file {path}: srdf")
    name = _string(path, data, "name")
    base = _string(path, data, "base_link")
    ankles = data.get("ankle_links")
    if not (
        isinstance(ankles, list) and len(ankles) == 2 and all(isinstance(a, str) for a in ankles)
    ):
        raise RobotError(
            f"robot file {path}: ankle_links must be [left, right] link names, got {ankles!r}"
        )
    ankles = (ankles[0], ankles[1])
    sole, ankle_height, offset = _sole(path, data, urdf, ankles[0])
    locked = {
        k: _number(path, f"locked_joints.{k}", v) for k, v in data.get("locked_joints", {}).items()
    }
    half_sitting = {k: v for k, v in _half_sitting(path, data, srdf).items() if k not in locked}
    from hrpstop.robots.urdf_loader import _structure
    from hrpstop.robots.urdf_reading import load_urdf

    # Check the names against the URDF before anything reads its structure.
    _structure(
        load_urdf(urdf),
        HumanoidUrdfConfig(
            name=name, urdf_path=urdf, base_link=base, ankle_links=ankles,
            ankle_height=ankle_height, sole=sole, half_sitting=half_sitting,
            locked_joints=locked, head_link=data.get("head_link"),
            fall_links={k: 0.0 for k in data.get("fall_links", {})},
        ),
    )  # fmt: skip
    classes, per_joint, armature = _servo(path, data, urdf, base, ankles, srdf)
    contact = None
    if "contact" in data:
        c = data["contact"]
        default = SoleContact()
        contact = SoleContact(
            friction=_floats(path, "contact.friction", c.get("friction", default.friction), 3),
            solref=_floats(path, "contact.solref", c.get("solref", default.solref), 2),
            solimp=_floats(path, "contact.solimp", c.get("solimp", default.solimp), 5),
        )
    head_sphere = _floats(path, "head_sphere", data.get("head_sphere", [0.0, 0.0, 0.1, 0.1]), 4)
    return HumanoidUrdfConfig(
        name=name,
        urdf_path=urdf,
        base_link=base,
        ankle_links=ankles,
        ankle_height=ankle_height,
        sole=sole,
        half_sitting=half_sitting,
        locked_joints=locked,
        servo_classes=classes,
        servo_by_joint=per_joint,
        armature={k: v for k, v in armature.items() if k not in locked},
        fall_links={
            k: _number(path, f"fall_links.{k}", v) for k, v in data.get("fall_links", {}).items()
        },
        head_link=data.get("head_link"),
        head_sphere=head_sphere,  # type: ignore[arg-type]
        imu_pos=_floats(path, "imu_position", data.get("imu_position", [0.0, 0.0, 0.0]), 3),  # type: ignore[arg-type]
        base_height=_number(path, "base_height", data.get("base_height", 1.0)),
        sole_offset=offset,  # type: ignore[arg-type]
        contact=contact,
    )


def load_robot_file(path: Path | str, directory: Path | str | None = None) -> RobotDescription:
    """Describe the robot of TOML file ``path``, converting its URDF into the cache.

    The conversion is checked: MuJoCo and Pinocchio must agree on every frame,
    the mass and the CoM (:func:`hrpstop.robots.consistency.compare_engines`).

    Args:
        path: the robot file.
        directory: cache directory for the generated MJCF (default: hrpstop's cache).

    Raises:
        RobotError: naming the file, the element and what is valid.
    """
    from hrpstop.robots.consistency import compare_engines
    from hrpstop.robots.loading import describe_mjcf
    from hrpstop.robots.urdf_loader import convert_urdf

    path = Path(path).resolve()
    data = read_robot_file(path)
    name = _string(path, data, "name")
    if "urdf" in data:
        config = robot_file_config(path)
        mjcf = convert_urdf(config, directory)
        sole = config.sole
    else:
        mjcf = resolve_data_path(_string(path, data, "mjcf"), path.parent, f"robot file {path}")
        sole, _, offset = _sole(path, data, None, None)
        if any(offset):
            raise RobotError(
                f"robot file {path}: sole.offset applies to URDF robots; an MJCF robot "
                "places its sole site itself"
            )
    torso = _string(path, data, "torso_link")
    gait_values = _gait(path, data)
    ik_defaults = _walking(path, data, "ik", WALKING_IK_KEYS)
    stabilizer_defaults = _walking(path, data, "stabilizer", WALKING_STABILIZER_KEYS)
    description = describe_mjcf(
        name=name,
        title=str(data.get("title", name)),
        mjcf_path=mjcf,
        base_body=_string(path, data, "base_link"),
        torso_body=torso,
        sole=sole,
        gait=None,
        source=str(path),
    )
    try:
        gait = dataclasses.replace(description.gait, **gait_values)
    except ConfigError as error:
        raise RobotError(f"robot file {path}: {error}") from None
    description = dataclasses.replace(
        description,
        gait=gait,
        ik_defaults=ik_defaults,
        stabilizer_defaults=stabilizer_defaults,
    )
    compare_engines(description)
    return description
