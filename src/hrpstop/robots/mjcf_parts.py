"""MJCF building blocks shared by every generated robot (kairo and the URDF loader).

Both robot builders call these helpers, so every robot gets the same foot
structure, sensor set, servo model, collision filtering and metadata, all named
from :mod:`hrpstop.robots.names`.

Collision filtering (MuJoCo collides two geoms when
``contype1 & conaffinity2 or contype2 & conaffinity1``):

============  =======  ===========  ==========================================
geom          contype  conaffinity  collides with
============  =======  ===========  ==========================================
floor         1        0            soles, fall geoms
sole boxes    2        3            floor, the other sole
fall geoms    0        1            floor only (knees, torso, head, hands, ...)
visual        0        0            nothing
============  =======  ===========  ==========================================

So the robot never collides with itself except foot against foot, and any
contact of a fall geom with the floor means the robot fell.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from hrpstop.errors import RobotError
from hrpstop.robots import names
from hrpstop.robots.description import HALF_SITTING_KEY, VELOCITY_LIMITS_NUMERIC, SoleGeometry

__all__ = [
    "FALL_GEOM_GROUP",
    "SOLE_GEOM_GROUP",
    "VISUAL_GEOM_GROUP",
    "JointSpec",
    "SoleContact",
    "add_fall_geom",
    "add_foot",
    "add_imu_site",
    "add_joint",
    "add_sensors",
    "add_visual_geom",
    "box_inertia",
    "cylinder_inertia",
    "finish_robot",
    "new_robot_spec",
]

# Geom groups: MuJoCo's viewer and renderer draw groups 0-2 by default, so every
# geom of the robot body is in a visible group (the fall-detection capsules are the
# robot's body shapes; an invisible group 3 made the robot look like floating feet).
VISUAL_GEOM_GROUP = 1
FALL_GEOM_GROUP = 2
SOLE_GEOM_GROUP = 2
SOLE_THICKNESS = 0.02  # [m] height of the sole box (its top is hidden inside the foot)
SOLE_FRICTION = 1.0  # sliding friction coefficient of rubber soles on a floor


@dataclass(frozen=True)
class JointSpec:
    """One actuated hinge joint and its position servo.

    Attributes:
        name: joint (and actuator) name.
        axis: rotation axis in the child body frame.
        range: joint range (low, high) [rad].
        velocity_limit: maximum joint speed [rad] / [s] (stored as custom numeric data).
        torque_limit: servo torque saturation [N m].
        armature: reflected rotor inertia, rotor inertia x gear ratio² [kg m²].
        kp: servo stiffness [N m] / [rad].
        kv: servo damping [N m s] / [rad].
        half_sitting: angle at half-sitting [rad].
    """

    name: str
    axis: tuple[float, float, float]
    range: tuple[float, float]  # [rad]
    velocity_limit: float  # [rad] / [s]
    torque_limit: float  # [N m]
    armature: float  # [kg m²]
    kp: float  # [N m] / [rad]
    kv: float  # [N m s] / [rad]
    half_sitting: float = 0.0  # [rad]

    def __post_init__(self) -> None:
        low, high = self.range
        if not low < high:
            raise RobotError(f"joint {self.name!r}: range {self.range} is empty")
        if not low <= self.half_sitting <= high:
            raise RobotError(
                f"joint {self.name!r}: half-sitting {self.half_sitting} outside range {self.range}"
            )


@dataclass(frozen=True)
class SoleContact:
    """Contact parameters of the sole boxes (MuJoCo's meaning; see its documentation).

    Attributes:
        friction: sliding, torsional and rolling friction coefficients.
        solref: (time constant [s], damping ratio) of the contact constraint.
        solimp: (d0, dwidth, width [m], midpoint, power) impedance of the constraint.
    """

    friction: tuple[float, float, float] = (SOLE_FRICTION, 0.005, 0.0001)
    solref: tuple[float, float] = (0.02, 1.0)  # ([s], [-])
    solimp: tuple[float, float, float, float, float] = (0.9, 0.95, 0.001, 0.5, 2.0)

    def __post_init__(self) -> None:
        if len(self.friction) != 3 or not all(f >= 0 for f in self.friction):
            raise RobotError(f"contact.friction={self.friction}: need 3 coefficients >= 0")
        if self.friction[0] <= 0:
            raise RobotError(f"contact.friction[0]={self.friction[0]} must be > 0 (sliding)")
        if len(self.solref) != 2 or not self.solref[0] > 0:
            raise RobotError(f"contact.solref={self.solref}: need (timeconst > 0, dampratio)")
        if len(self.solimp) != 5 or not 0 < self.solimp[0] <= self.solimp[1] < 1:
            raise RobotError(
                f"contact.solimp={self.solimp}: need 5 values with 0 < d0 <= dwidth < 1"
            )


def box_inertia(mass: float, size: Sequence[float]) -> list[float]:
    """Principal inertia of a uniform solid box of full side lengths ``size`` [kg m²]."""
    x, y, z = size
    return [mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12]


def cylinder_inertia(mass: float, radius: float, length: float) -> list[float]:
    """Principal inertia of a uniform solid cylinder along z [kg m²]."""
    side = mass * (3 * radius * radius + length * length) / 12
    return [side, side, 0.5 * mass * radius * radius]


def new_robot_spec(model_name: str) -> mujoco.MjSpec:
    """An empty robot spec: radians, explicit inertias only, 1 ms implicitfast physics."""
    spec = mujoco.MjSpec()
    spec.modelname = model_name
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    # Inertias come from the link descriptions, never from the (simplified) geoms.
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.timestep = 0.001
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    return spec


def set_inertial(
    body: mujoco.MjsBody, mass: float, com: Sequence[float], inertia: Sequence[float]
) -> None:
    """Give ``body`` an explicit inertial: mass [kg], CoM in body [m], principal inertia [kg m²]."""
    body.mass = mass
    body.ipos = list(com)
    body.inertia = list(inertia)
    body.explicitinertial = True


def add_joint(spec: mujoco.MjSpec, body: mujoco.MjsBody, joint: JointSpec) -> None:
    """Add ``joint`` as a hinge of ``body`` and a position servo driving it."""
    body.add_joint(
        name=joint.name,
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=list(joint.axis),
        range=list(joint.range),
        armature=joint.armature,
    )
    act = spec.add_actuator(name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.set_to_position(kp=joint.kp, kv=joint.kv)
    act.ctrlrange = list(joint.range)
    act.forcerange = [-joint.torque_limit, joint.torque_limit]


def add_visual_geom(body: mujoco.MjsBody, **kwargs: object) -> mujoco.MjsGeom:
    """A geom that is only drawn (no collision, no mass)."""
    geom = body.add_geom(contype=0, conaffinity=0, group=VISUAL_GEOM_GROUP, **kwargs)
    geom.rgba = kwargs.get("rgba", [0.7, 0.7, 0.75, 1.0])  # type: ignore[assignment]
    return geom


def add_fall_geom(body: mujoco.MjsBody, **kwargs: object) -> mujoco.MjsGeom:
    """A geom that collides with the floor only: touching the floor with it is a fall."""
    geom = body.add_geom(contype=0, conaffinity=1, group=FALL_GEOM_GROUP, **kwargs)
    if "rgba" not in kwargs:
        geom.rgba = [0.55, 0.6, 0.7, 1.0]
    return geom


def add_foot(
    ankle_roll_body: mujoco.MjsBody,
    foot: names.FootNames,
    sole: SoleGeometry,
    ankle_height: float,
    mass: float,
    com: Sequence[float],
    inertia: Sequence[float],
    *,
    sole_offset: Sequence[float] = (0.0, 0.0),
    contact: SoleContact | None = None,
    pos: Sequence[float] = (0.0, 0.0, 0.0),
    quat_wxyz: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
) -> mujoco.MjsBody:
    """Add the welded foot body: box sole, ankle F/T site, sole site.

    The sole site (the foot frame the controller targets) is on the sole
    bottom at ``sole_offset`` from the point below the ankle; the F/T site is
    directly above it at the ankle's height, so the sensor-to-sole distance is
    ``ankle_height`` whatever the offset.

    Args:
        ankle_roll_body: the last leg link (after the ankle-roll joint); its
            origin must be the ankle joint centre with axes aligned to the foot.
        foot: names of this foot.
        sole: sole geometry.
        ankle_height: ankle centre above the sole bottom [m].
        mass: mass of the foot below the F/T sensor [kg] (may be 0).
        com: its centre of mass in the foot frame [m].
        inertia: its principal inertia [kg m²].
        sole_offset: sole reference point (x, y) from the ankle, foot frame [m].
        contact: sole contact parameters (None: friction 1, MuJoCo's solref/solimp).
        pos: the ankle centre in ``ankle_roll_body`` [m].
        quat_wxyz: the foot axes in ``ankle_roll_body`` (w, x, y, z).

    Returns:
        The foot body.
    """
    body = ankle_roll_body.add_body(name=foot.foot_body, pos=list(pos))
    if tuple(quat_wxyz) != (1.0, 0.0, 0.0, 0.0):
        body.quat = list(quat_wxyz)
    # An explicit inertial even when massless: Pinocchio needs one on every body.
    set_inertial(body, mass, com, inertia)
    dx, dy = (float(v) for v in sole_offset)
    center_x = float(sole.center_in_sole[0]) + dx
    geom = body.add_geom(
        name=foot.sole_geom,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.5 * sole.length, 0.5 * sole.width, 0.5 * SOLE_THICKNESS],
        pos=[center_x, dy, -ankle_height + 0.5 * SOLE_THICKNESS],
        contype=2,
        conaffinity=3,
        group=SOLE_GEOM_GROUP,
        friction=[SOLE_FRICTION, 0.005, 0.0001],
        rgba=[0.2, 0.2, 0.25, 1.0],
    )
    if contact is not None:
        geom.friction = list(contact.friction)
        geom.solref = list(contact.solref)
        geom.solimp = list(contact.solimp)
    body.add_site(name=foot.ankle_ft_site, pos=[dx, dy, 0], size=[0.01, 0.01, 0.01])
    body.add_site(name=foot.sole_site, pos=[dx, dy, -ankle_height], size=[0.01, 0.01, 0.01])
    return body


def add_imu_site(base_body: mujoco.MjsBody, pos: Sequence[float]) -> None:
    """Add the IMU site to the floating base, axes of the base."""
    base_body.add_site(name=names.IMU_SITE, pos=list(pos), size=[0.01, 0.01, 0.01])


def add_sensors(spec: mujoco.MjSpec) -> None:
    """Add the ankle force/torque sensors and the waist IMU (sites must exist)."""
    site = mujoco.mjtObj.mjOBJ_SITE
    for foot in names.FEET:
        spec.add_sensor(
            name=foot.force_sensor,
            type=mujoco.mjtSensor.mjSENS_FORCE,
            objtype=site,
            objname=foot.ankle_ft_site,
        )
        spec.add_sensor(
            name=foot.torque_sensor,
            type=mujoco.mjtSensor.mjSENS_TORQUE,
            objtype=site,
            objname=foot.ankle_ft_site,
        )
    spec.add_sensor(
        name=names.IMU_GYRO, type=mujoco.mjtSensor.mjSENS_GYRO, objtype=site, objname=names.IMU_SITE
    )
    spec.add_sensor(
        name=names.IMU_ACCELEROMETER,
        type=mujoco.mjtSensor.mjSENS_ACCELEROMETER,
        objtype=site,
        objname=names.IMU_SITE,
    )
    spec.add_sensor(
        name=names.IMU_FRAMEQUAT,
        type=mujoco.mjtSensor.mjSENS_FRAMEQUAT,
        objtype=site,
        objname=names.IMU_SITE,
    )


# [m] the half-sitting soles may differ this much in height (an SRDF's rounded
# angles: iCub's differ by 0.8 µm); the left one is put on the floor.
SOLE_HEIGHT_TOLERANCE = 1e-4


def finish_robot(spec: mujoco.MjSpec, joints: Sequence[JointSpec]) -> mujoco.MjSpec:
    """Add the sensors, velocity limits and half-sitting keyframe; check the result.

    The keyframe puts the base upright at the height where both soles touch
    the floor plane z = 0.

    Args:
        spec: robot spec with bodies, joints, servos, feet and IMU site.
        joints: the actuated joints, in actuator order.

    Returns:
        The same spec, completed.
    """
    add_sensors(spec)
    spec.add_numeric(
        name=VELOCITY_LIMITS_NUMERIC, data=[j.velocity_limit for j in joints], size=len(joints)
    )
    model = spec.compile()
    actuators = [model.actuator(i).name for i in range(model.nu)]
    if actuators != [j.name for j in joints]:
        raise RobotError(f"actuator order {actuators} differs from the joint list")
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    for joint in joints:
        data.qpos[model.jnt_qposadr[model.joint(joint.name).id]] = joint.half_sitting
    mujoco.mj_kinematics(model, data)
    sole_z = [data.site(foot.sole_site).xpos[2] for foot in names.FEET]
    if abs(sole_z[0] - sole_z[1]) > SOLE_HEIGHT_TOLERANCE:
        raise RobotError(
            f"half-sitting soles at different heights {[float(z) for z in sole_z]} m "
            f"(more than {SOLE_HEIGHT_TOLERANCE} m apart): the half-sitting must be symmetric"
        )
    qpos = data.qpos.copy()
    qpos[2] -= sole_z[0]
    spec.add_key(
        name=HALF_SITTING_KEY,
        qpos=qpos.tolist(),
        ctrl=[j.half_sitting for j in joints],
    )
    return spec


def halfsitting_qpos(model: mujoco.MjModel) -> np.ndarray:
    """The half-sitting keyframe's qpos (MuJoCo layout, base quaternion wxyz), shape (nq,)."""
    key = model.key(HALF_SITTING_KEY)
    return np.array(key.qpos, dtype=float)
