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
    # sole_links = ["l_sole", "r_sole"]  # optional: frames welded below the ankle links
    #   with the origin on the sole bottom, x forward, z up (iCub's); the sole's
    #   ankle_height and offset then come from them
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
the controller's defaults, scaled to its sole where they depend on it
(:func:`hrpstop.control.stabilizer.stabilizer_gains_for`).

Unknown keys are errors (a typo must not be silently ignored).
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hrpstop.errors import ConfigError, RobotError
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.mjcf_parts import SoleContact
from hrpstop.robots.resources import resolve_data_path
from hrpstop.robots.robot_file_sections import (
    REFERENCE_MASS,
    WALKING_IK_KEYS,
    WALKING_STABILIZER_KEYS,
    check_keys,
    floats_of,
    number_of,
    read_gait,
    read_half_sitting,
    read_servo,
    read_sole,
    read_walking,
    string_of,
)
from hrpstop.robots.urdf_config import HumanoidUrdfConfig

__all__ = [
    "REFERENCE_MASS",
    "WALKING_IK_KEYS",
    "WALKING_STABILIZER_KEYS",
    "load_robot_file",
    "read_robot_file",
    "robot_file_config",
]

_TOP_KEYS = {
    "name", "title", "urdf", "mjcf", "srdf", "base_link", "torso_link", "ankle_links", "sole_links",
    "head_link", "head_sphere", "imu_position", "base_height", "sole", "half_sitting",
    "locked_joints", "servo", "contact", "fall_links", "gait", "walking",
}  # fmt: skip
_SECTION_KEYS = {
    "sole": {"length", "width", "ankle_to_heel", "ankle_height", "offset", "infer"},
    "half_sitting": {"srdf_state", "srdf_group", "joints"},
    "servo": {"scale_by_mass", "armature_from_srdf", "classes"},
    "contact": {"friction", "solref", "solimp"},
    "gait": {"step_length", "single_support", "double_support", "step_width"},
    "walking": {"ik", "stabilizer"},
}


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
    check_keys("the top level", data, _TOP_KEYS, path)
    for section, allowed in _SECTION_KEYS.items():
        value = data.get(section, {})
        if not isinstance(value, Mapping):
            raise RobotError(f"robot file {path}: [{section}] must be a table")
        check_keys(f"[{section}]", value, allowed, path)
    if ("urdf" in data) == ("mjcf" in data):
        raise RobotError(f"robot file {path}: give exactly one of 'urdf' and 'mjcf'")
    return data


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
    urdf = resolve_data_path(string_of(path, data, "urdf"), here, f"robot file {path}: urdf")
    srdf = None
    if "srdf" in data:
        srdf = resolve_data_path(string_of(path, data, "srdf"), here, f"robot file {path}: srdf")
    name = string_of(path, data, "name")
    base = string_of(path, data, "base_link")
    ankles = data.get("ankle_links")
    if not (
        isinstance(ankles, list) and len(ankles) == 2 and all(isinstance(a, str) for a in ankles)
    ):
        raise RobotError(
            f"robot file {path}: ankle_links must be [left, right] link names, got {ankles!r}"
        )
    ankles = (ankles[0], ankles[1])
    soles = data.get("sole_links")
    if soles is not None:
        if not (
            isinstance(soles, list) and len(soles) == 2 and all(isinstance(a, str) for a in soles)
        ):
            raise RobotError(
                f"robot file {path}: sole_links must be [left, right] link names, got {soles!r}"
            )
        soles = (soles[0], soles[1])
    sole, ankle_height, offset = read_sole(path, data, urdf, ankles, soles)
    locked = {
        k: number_of(path, f"locked_joints.{k}", v)
        for k, v in data.get("locked_joints", {}).items()
    }
    from hrpstop.robots.urdf_reading import load_urdf
    from hrpstop.robots.urdf_structure import check_structure

    urdf_model = load_urdf(urdf)
    urdf_joints = {j.name for j in urdf_model.robot.joints}
    half_sitting = {
        k: v for k, v in read_half_sitting(path, data, srdf, urdf_joints).items() if k not in locked
    }
    # Check the names against the URDF before anything reads its structure.
    check_structure(
        urdf_model,
        HumanoidUrdfConfig(
            name=name, urdf_path=urdf, base_link=base, ankle_links=ankles,
            ankle_height=ankle_height, sole=sole, half_sitting=half_sitting,
            locked_joints=locked, head_link=data.get("head_link"),
            fall_links={k: 0.0 for k in data.get("fall_links", {})}, sole_links=soles,
        ),
    )  # fmt: skip
    classes, per_joint, armature = read_servo(path, data, urdf, base, ankles, srdf)
    contact = None
    if "contact" in data:
        c = data["contact"]
        default = SoleContact()
        contact = SoleContact(
            friction=floats_of(path, "contact.friction", c.get("friction", default.friction), 3),
            solref=floats_of(path, "contact.solref", c.get("solref", default.solref), 2),
            solimp=floats_of(path, "contact.solimp", c.get("solimp", default.solimp), 5),
        )
    head_sphere = floats_of(path, "head_sphere", data.get("head_sphere", [0.0, 0.0, 0.1, 0.1]), 4)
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
            k: number_of(path, f"fall_links.{k}", v) for k, v in data.get("fall_links", {}).items()
        },
        head_link=data.get("head_link"),
        head_sphere=head_sphere,  # type: ignore[arg-type]
        imu_pos=floats_of(path, "imu_position", data.get("imu_position", [0.0, 0.0, 0.0]), 3),  # type: ignore[arg-type]
        base_height=number_of(path, "base_height", data.get("base_height", 1.0)),
        sole_offset=offset,  # type: ignore[arg-type]
        contact=contact,
        sole_links=soles,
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
    name = string_of(path, data, "name")
    if "urdf" in data:
        config = robot_file_config(path)
        mjcf = convert_urdf(config, directory)
        sole = config.sole
    else:
        mjcf = resolve_data_path(string_of(path, data, "mjcf"), path.parent, f"robot file {path}")
        if "sole_links" in data:
            raise RobotError(
                f"robot file {path}: sole_links applies to URDF robots; an MJCF robot "
                "places its sole site itself"
            )
        sole, _, offset = read_sole(path, data, None, None)
        if any(offset):
            raise RobotError(
                f"robot file {path}: sole.offset applies to URDF robots; an MJCF robot "
                "places its sole site itself"
            )
    torso = string_of(path, data, "torso_link")
    gait_values = read_gait(path, data)
    ik_defaults = read_walking(path, data, "ik", WALKING_IK_KEYS)
    stabilizer_defaults = read_walking(path, data, "stabilizer", WALKING_STABILIZER_KEYS)
    description = describe_mjcf(
        name=name,
        title=str(data.get("title", name)),
        mjcf_path=mjcf,
        base_body=string_of(path, data, "base_link"),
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
