"""Build the MuJoCo and Pinocchio models of a description (loaded once, cached).

The cached models are shared: treat them as read-only (copy a MuJoCo model
with ``copy.copy(model)`` before changing its parameters).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from hrpstop.errors import RobotError
from hrpstop.robots import names
from hrpstop.robots.description import (
    HALF_SITTING_KEY,
    VELOCITY_LIMITS_NUMERIC,
    GaitSuggestion,
    RobotDescription,
    ServoGains,
    SoleGeometry,
    sole_scale,
)
from hrpstop.robots.mapping import JointMapping
from hrpstop.robots.scene import build_scene

__all__ = [
    "describe_mjcf",
    "joint_mapping",
    "leg_joints",
    "mujoco_model",
    "new_data",
    "pinocchio_model",
    "robot_digest",
    "sole_scale",
    "suggest_gait",
]


@functools.lru_cache(maxsize=8)
def _scene(path: str, mtime_ns: int) -> mujoco.MjModel:
    return build_scene(path)


def mujoco_model(robot: RobotDescription) -> mujoco.MjModel:
    """The compiled scene (robot on the floor, 1 ms step) of ``robot``; cached, read-only."""
    path = Path(robot.mjcf_path)
    if not path.is_file():
        raise RobotError(f"robot {robot.name!r}: MJCF file {path} does not exist")
    return _scene(str(path), path.stat().st_mtime_ns)


def robot_digest(robot: RobotDescription) -> str:
    """16 hex digits fingerprinting the robot a run simulates and controls.

    The SHA-256 of the compiled scene (MuJoCo's binary model, which holds every number
    the simulation uses: links, meshes, joints, servos, contacts; it also changes with
    the MuJoCo version) and of the description the controller reads (its ``repr``,
    without the machine's file paths). A robot file edited between two runs of a
    study, or its MJCF, gives another digest.
    """
    model = mujoco_model(robot)
    binary = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, binary)
    described = dataclasses.replace(robot, mjcf_path=Path(), source="")
    h = hashlib.sha256(binary.tobytes())
    h.update(repr(described).encode())
    return h.hexdigest()[:16]


def new_data(robot: RobotDescription, model: mujoco.MjModel | None = None) -> mujoco.MjData:
    """Fresh data at the half-sitting keyframe (soles on the floor), after ``mj_forward``.

    Args:
        robot: the robot.
        model: the model to use (default: :func:`mujoco_model` of ``robot``).
    """
    model = mujoco_model(robot) if model is None else model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(HALF_SITTING_KEY).id)
    mujoco.mj_forward(model, data)
    return data


@functools.lru_cache(maxsize=8)
def _pinocchio(path: str, mtime_ns: int) -> Any:
    import pinocchio

    try:
        return pinocchio.buildModelFromMJCF(path)
    except (RuntimeError, ValueError) as error:
        raise RobotError(f"Pinocchio cannot load {path}: {error}") from error


def pinocchio_model(robot: RobotDescription) -> Any:
    """The ``pinocchio.Model`` of ``robot`` (free-flyer base) from its MJCF; cached, read-only.

    Pinocchio 4.1 turns the MJCF free joint into a ``JointModelFreeFlyer`` named
    :data:`~hrpstop.robots.names.BASE_FREE_JOINT`, welded bodies into ``BODY``
    frames attached to their parent joint, and sites into ``OP_FRAME`` frames.
    MJCF has no velocity limit, so the description's limits are copied into
    ``model.velocityLimit``.
    """
    path = Path(robot.mjcf_path)
    if not path.is_file():
        raise RobotError(f"robot {robot.name!r}: MJCF file {path} does not exist")
    model = _pinocchio(str(path), path.stat().st_mtime_ns)
    for joint, limit in zip(robot.joint_names, robot.velocity_limits, strict=True):
        model.velocityLimit[model.joints[model.getJointId(joint)].idx_v] = limit
    return model


def joint_mapping(robot: RobotDescription) -> JointMapping:
    """The qpos/qvel <-> q/v mapping between the two engines' models of ``robot``."""
    return JointMapping.from_models(mujoco_model(robot), pinocchio_model(robot))


def _standing_height(model: mujoco.MjModel) -> float:
    """Top of the highest geom above the soles with every joint at zero (legs straight) [m]."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    top = -np.inf
    for g in range(model.ngeom):
        rot = data.geom_xmat[g].reshape(3, 3)
        center = data.geom_xpos[g] + rot @ model.geom_aabb[g, :3]
        top = max(top, center[2] + np.abs(rot[2]) @ model.geom_aabb[g, 3:])
    sole_z = min(data.site(f.sole_site).xpos[2] for f in names.FEET)
    return float(top - sole_z)


def leg_joints(model: mujoco.MjModel) -> tuple[str, ...]:
    """Hinge joints on the kinematic paths from the root to either foot body, in model order."""
    on_path: set[int] = set()
    for foot in names.FEET:
        body = model.body(foot.foot_body).id
        while body > 0:
            on_path.add(body)
            body = int(model.body_parentid[body])
    return tuple(
        model.joint(j).name
        for j in range(model.njnt)
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and int(model.jnt_bodyid[j]) in on_path
    )


def describe_mjcf(
    *,
    name: str,
    title: str,
    mjcf_path: Path,
    base_body: str,
    torso_body: str,
    sole: SoleGeometry,
    gait: GaitSuggestion | None = None,
    source: str = "",
) -> RobotDescription:
    """Read a :class:`RobotDescription` from a robot MJCF written by hrpstop's builders.

    Joint names, ranges, servo gains, half-sitting and velocity limits come
    from the file (actuators, ``half_sitting`` keyframe, ``velocity_limits``
    numeric); mass, standing height and CoM height are computed from it, and
    the leg joints from its kinematic structure (:func:`leg_joints`). Without a
    ``gait``, one is suggested from the legs (:func:`suggest_gait`).

    Raises:
        RobotError: if the file lacks what hrpstop's builders put in it.
    """
    path = Path(mjcf_path)
    if not path.is_file():
        raise RobotError(f"robot {name!r}: MJCF file {path} does not exist")
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as error:
        raise RobotError(f"robot {name!r}: MuJoCo cannot load {path}: {error}") from None
    try:
        key = model.key(HALF_SITTING_KEY)
        velocity = np.array(model.numeric(VELOCITY_LIMITS_NUMERIC).data)
        model.body(base_body)
        model.body(torso_body)
        for foot in names.FEET:
            model.site(foot.sole_site)
            model.site(foot.ankle_ft_site)
    except KeyError as error:
        raise RobotError(f"robot {name!r}: {path} lacks {error}") from None
    joints, ranges, gains = [], [], []
    for a in range(model.nu):
        if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
            raise RobotError(f"robot {name!r}: actuator {a} does not drive a joint")
        joint = model.joint(int(model.actuator_trnid[a, 0]))
        joints.append(joint.name)
        ranges.append((float(joint.range[0]), float(joint.range[1])))
        kp, kv = float(model.actuator_gainprm[a, 0]), float(-model.actuator_biasprm[a, 2])
        gains.append(ServoGains(kp=kp, kv=kv))
    if len(velocity) != model.nu:
        raise RobotError(f"robot {name!r}: {len(velocity)} velocity limits for {model.nu} joints")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, key.id)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    half_sitting = tuple(float(data.qpos[model.jnt_qposadr[model.joint(j).id]]) for j in joints)
    left = names.LEFT
    ankle_height = float(data.site(left.ankle_ft_site).xpos[2] - data.site(left.sole_site).xpos[2])
    if gait is None:
        gait = suggest_gait(model, data, sole)
    return RobotDescription(
        name=name,
        title=title,
        mjcf_path=path,
        joint_names=tuple(joints),
        half_sitting=half_sitting,
        velocity_limits=tuple(float(v) for v in velocity),
        position_limits=tuple(ranges),
        servo_gains=tuple(gains),
        base_body=base_body,
        torso_body=torso_body,
        base_height=float(data.body(base_body).xpos[2]),
        sole=sole,
        ankle_height=ankle_height,
        mass=float(model.body_subtreemass[0]),
        height=_standing_height(model),
        com_height=float(data.subtree_com[0][2]),
        gait=gait,
        leg_joint_names=tuple(j for j in leg_joints(model) if j in joints),
        source=source,
    )


SINGLE_SUPPORT_PER_TIME_CONSTANT = 2.85  # kairo (HRP-2) 0.8 s over its √(z_c / g) = 0.28 s
STEP_LENGTH_PER_LEG = 0.24  # kairo (HRP-2) 0.2 m step over its 0.83 m from first leg joint to sole
DOUBLE_SUPPORT = 0.1  # [s] kairo (HRP-2)


def suggest_gait(
    model: mujoco.MjModel, data: mujoco.MjData, sole: SoleGeometry | None = None
) -> GaitSuggestion:
    """A gait scaled from the paper's HRP-2 gait by the legs and the sole of the robot.

    * step width: the lateral distance between the two sole sites;
    * single support: with ω = √(g / z_c), ω T_ss = :data:`SINGLE_SUPPORT_PER_TIME_CONSTANT`
      + ln(r), r = the sole's half-width over kairo's (at most 1, see :func:`sole_scale`).
      A DCM error grows by e^(ω T_ss) over a single support and the ZMP can
      correct it only within the sole, so a sole r times as wide gets a single
      support over which errors grow r times less: kairo's 2.85 time constants
      (17x) for a 0.138 m sole, 2.02 (7.5x) for a 0.06 m one; rounded to 5 ms;
    * step length: :data:`STEP_LENGTH_PER_LEG` x the leg length (hip-to-sole
      height of the first leg joint above the sole, legs straight) x the
      single support's time constants over kairo's 2.85: the same speed in leg
      lengths per time constant as HRP-2's gait;
    * double support: :data:`DOUBLE_SUPPORT` / r, rounded to 5 ms (empirical:
      measured on G1, a 6 cm sole, where 0.1 s fell and 0.2-0.23 s walked;
      models/g1/NOTES.md).

    Without a ``sole`` (or for a sole as wide as kairo's or wider) this is the
    gait scaled by the legs alone. ``data`` must hold the half-sitting state
    after ``mj_kinematics`` and ``mj_comPos``.
    """
    from hrpstop.constants import GRAVITY

    left, right = (data.site(f.sole_site).xpos for f in names.FEET)
    straight = mujoco.MjData(model)
    mujoco.mj_kinematics(model, straight)
    first_leg_joint = leg_joints(model)[0]
    hip_z = straight.xanchor[model.joint(first_leg_joint).id][2]
    leg = float(hip_z - straight.site(names.LEFT.sole_site).xpos[2])
    com_height = float(data.subtree_com[0][2])
    r = sole_scale(sole)
    time_constants = SINGLE_SUPPORT_PER_TIME_CONSTANT + float(np.log(r))
    single = round(time_constants * np.sqrt(com_height / GRAVITY) / 0.005) * 0.005
    step = STEP_LENGTH_PER_LEG * leg * time_constants / SINGLE_SUPPORT_PER_TIME_CONSTANT
    double = round(DOUBLE_SUPPORT / r / 0.005) * 0.005
    return GaitSuggestion(
        step_length=round(step, 3),
        single_support=float(single),
        double_support=round(float(double), 3),
        step_width=round(float(abs(left[1] - right[1])), 4),
    )
