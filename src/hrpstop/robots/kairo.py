"""Kairo, an HRP-2-class humanoid, built with :class:`mujoco.MjSpec`.

The paper's robot is HRP-2, whose models are not public. Kairo reproduces
HRP-2's published figures (Kaneko et al., ICRA 2004) where they exist and fills
in the rest with reasoned estimates:

* **Legs**: thigh 0.30 m, shank 0.30 m, ankle joint centre 0.105 m above the
  sole (HRP-2 figures). Six joints per leg, in HRP-2's order: hip yaw (z), hip
  roll (x), hip pitch (y), knee (y), ankle pitch (y), ankle roll (x). The hip
  yaw axes are 0.06 m either side of the pelvis centre (HRP-2); a 0.02 m crotch
  offset then puts the hip roll/pitch centres, and the legs, at ±0.08 m, so the
  0.138 m wide soles leave a 0.022 m gap between the feet at half-sitting
  (with the legs at ±0.06 m the laterally centred soles would overlap).
* **Sole**: 0.2172 m x 0.138 m with the ankle 0.059 m in front of the heel,
  so the toe is 0.158 m in front of the ankle. The paper quotes "0.1357 m
  and 0.059 m" for the sole; 0.1357 + 0.059 is not 0.2172, and the pair reads
  best as HRP-2's ankle-to-front and ankle-to-inner-edge margins of a sole
  that is laterally off-centre. We use the full published outline, centred
  laterally on the ankle (the description's ``SoleGeometry`` has no lateral
  offset) and with the 0.059 m heel distance, because downstream support
  polygons and criteria margins are computed from the description, not
  from the paper's numbers.
* **Mass** 58 kg and **height** 1.54 m (HRP-2 with batteries). The split
  over links (see ``_MASS``) is an estimate: HRP-2 carries its computers and
  batteries in the chest and backpack, so the chest is the heaviest link
  (14.6 kg); thighs hold two large motors each (4.8 kg), shanks one (2.6 kg).
  Each inertia is that of a uniform solid box (or cylinder) with the link's
  outer dimensions, which is what a designer would estimate before CAD.
* **Half-sitting**: hip pitch -0.4538 rad, knee 0.8727 rad, ankle pitch
  -0.4189 rad (HRP-2's values), waist about 0.77 m above the floor.

Joint axes and signs (all axes in the child link frame, which is aligned with
the waist at the zero posture: x forward, y left, z up):

* pitch joints turn about +y, so a *negative* hip pitch swings the thigh
  forward, a *positive* knee bends the knee (shank backward) and a negative
  ankle pitch lifts the toes; the half-sitting angles sum to zero, so the feet
  are flat and the torso upright;
* roll joints turn about +x: positive hip roll swings the leg to the robot's
  left; yaw joints about +z (counter-clockwise seen from above);
* arms: shoulder pitch (y, positive swings the arm backward), shoulder roll
  (x, positive to the left), shoulder yaw (z), elbow (y, negative bends the
  forearm forward), wrist yaw (z), wrist pitch (y); the hands are welded.

Servos: MuJoCo ``position`` actuators, torque = kp (q_ref - q) - kv dq,
saturated at the joint torque limit. Leg gains kp = 30000 N m/rad (a 1 mrad
error costs 30 N m) and kv = 800 N m s/rad, as stiff as HRP-2's high-gain PD
loops behind harmonic drives. They were raised from 6000/300 after walking in
MuJoCo: with 6000 the robot rocked on its soles (ankle sway near 2 Hz excited
by each transfer) and fell after 3-4 steps; with 30000/800 it walks 10 steps.
The walking controller sends ``q_ref + (kv / kp) q̇_ref`` so that the servo acts
as a PD with velocity feed-forward. kv is applied implicitly by the
``implicitfast`` integrator, which keeps the 1 ms step stable even for the
light distal links. Rotor armature is rotor inertia x gear ratio² (about 1e-5 kg m²
x 100-160² for the leg drives).

The generated file is committed at ``models/kairo/kairo.xml``; regenerate it
with ``python -m hrpstop.robots.kairo`` (a test checks that it does not drift).
An installed package has no ``models/`` folder: :func:`kairo_mjcf_path` then
builds the same file into hrpstop's cache on first use.
"""

from __future__ import annotations

from pathlib import Path

import mujoco

from hrpstop.robots import names
from hrpstop.robots.description import GaitSuggestion, SoleGeometry
from hrpstop.robots.kairo_joints import (
    arm_joints,
    chest_joints,
    kairo_joints,
    leg_joints,
    neck_joints,
)
from hrpstop.robots.mjcf_parts import (
    JointSpec,
    add_fall_geom,
    add_foot,
    add_imu_site,
    add_joint,
    add_visual_geom,
    box_inertia,
    cylinder_inertia,
    finish_robot,
    new_robot_spec,
    set_inertial,
)

__all__ = [
    "ANKLE_HEIGHT",
    "BASE_BODY",
    "KAIRO_GAIT",
    "KAIRO_MJCF_PATH",
    "KAIRO_SOLE",
    "TORSO_BODY",
    "build_kairo_spec",
    "kairo_joints",
    "kairo_mjcf_path",
    "kairo_xml",
    "write_kairo",
]

KAIRO_MJCF_PATH = Path(__file__).resolve().parents[3] / "models" / "kairo" / "kairo.xml"
"""The committed, generated MJCF (repository ``models/kairo/kairo.xml``; absent when installed)."""
_BUILDER_SOURCES = ("kairo.py", "kairo_joints.py", "mjcf_parts.py", "names.py", "description.py")

BASE_BODY = "waist"
TORSO_BODY = "chest"

THIGH_LENGTH = 0.30  # [m]
SHANK_LENGTH = 0.30  # [m]
ANKLE_HEIGHT = 0.105  # [m] ankle joint centre above the sole bottom
HIP_YAW_LATERAL = 0.06  # [m] hip yaw axis from the pelvis centre
CROTCH_LATERAL = 0.02  # [m] hip roll/pitch centre outward of the hip yaw axis
HIP_BELOW_WAIST = 0.1213  # [m] hip roll/pitch centre below the waist origin
WAIST_HALF_SITTING = 0.77  # [m] waist origin above the floor at half-sitting (about)
KAIRO_SOLE = SoleGeometry(length=0.2172, width=0.138, ankle_to_heel=0.059)

KAIRO_GAIT = GaitSuggestion(
    step_length=0.2,  # [m] the paper's gait
    single_support=0.8,  # [s]
    double_support=0.1,  # [s]
    step_width=2 * (HIP_YAW_LATERAL + CROTCH_LATERAL),  # [m] feet below the hips
)

# kairo's stabilizer gains that differ from the package's (the robot file's
# [walking.stabilizer] of a built-in robot). The foot force difference loop's gain
# [m / (N s)]: with kairo's split stiffness of about 2.2e5 N/m (the vertical-force
# difference per foot-height difference, measured standing) it is a time constant of
# 0.13 s, against 0.23 s with the package's 2e-5, which cannot move the load within the
# 0.1 s double support: the lifting foot still carried a third of the weight at its
# lift-off. 5e-5 (0.09 s) puts late stops' ZMP on the sole edge; TALOS keeps 2e-5,
# whose landings bounce under a faster loop (docs/balance.md, "The force-difference
# loop's gain per robot").
KAIRO_STABILIZER = (("force", 3.5e-5),)

# Link masses [kg]; they sum to 58.0 kg (HRP-2 with batteries).
_MASS = {
    "waist": 7.0,  # pelvis frame, two hip-yaw drives, IMU
    "hip_yaw_link": 0.9,
    "hip_roll_link": 1.1,
    "thigh": 4.8,  # hip pitch and knee drives
    "shank": 2.6,  # ankle pitch drive
    "ankle_pitch_link": 0.6,
    "ankle_roll_link": 0.4,  # above the F/T sensor
    "foot": 1.0,  # sole plate and rubber below the F/T sensor
    "chest_yaw_link": 1.2,
    "chest": 14.6,  # computers, batteries, backpack
    "neck_yaw_link": 0.3,
    "head": 1.7,  # cameras
    "shoulder_pitch_link": 0.9,
    "shoulder_roll_link": 0.7,
    "upper_arm": 1.6,
    "elbow_link": 0.7,
    "forearm": 0.5,
    "wrist_link": 0.3,
    "hand": 0.5,
}


def _link(
    spec: mujoco.MjSpec,
    parent: mujoco.MjsBody,
    name: str,
    pos: tuple[float, float, float],
    joint: JointSpec | None,
    mass_key: str,
    com: tuple[float, float, float],
    inertia: list[float],
) -> mujoco.MjsBody:
    body = parent.add_body(name=name, pos=list(pos))
    set_inertial(body, _MASS[mass_key], com, inertia)
    if joint is not None:
        add_joint(spec, body, joint)
    return body


def _capsule(body: mujoco.MjsBody, start: list[float], end: list[float], radius: float, fall: bool):
    kind = add_fall_geom if fall else add_visual_geom
    kind(body, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[*start, *end], size=[radius, 0, 0])


def _build_leg(spec: mujoco.MjSpec, waist: mujoco.MjsBody, foot: names.FootNames, sign: float):
    side = foot.side
    j = {spec_.name.removeprefix(f"{side}_"): spec_ for spec_ in leg_joints(side, sign)}
    m = _MASS
    hip_yaw = _link(
        spec, waist, f"{side}_hip_yaw_link", (0, sign * HIP_YAW_LATERAL, 0), j["hip_yaw"],
        "hip_yaw_link", (0, 0, -0.06), box_inertia(m["hip_yaw_link"], (0.1, 0.08, 0.12)),
    )  # fmt: skip
    hip_roll = _link(
        spec, hip_yaw, f"{side}_hip_roll_link", (0, sign * CROTCH_LATERAL, -HIP_BELOW_WAIST),
        j["hip_roll"], "hip_roll_link", (0, 0, 0), box_inertia(m["hip_roll_link"], (0.1, 0.1, 0.1)),
    )  # fmt: skip
    thigh = _link(
        spec, hip_roll, f"{side}_thigh", (0, 0, 0), j["hip_pitch"], "thigh", (0, 0, -0.12),
        cylinder_inertia(m["thigh"], 0.06, THIGH_LENGTH),
    )  # fmt: skip
    _capsule(thigh, [0, 0, -0.06], [0, 0, -THIGH_LENGTH + 0.04], 0.055, fall=True)
    shank = _link(
        spec, thigh, f"{side}_shank", (0, 0, -THIGH_LENGTH), j["knee"], "shank", (0, 0, -0.13),
        cylinder_inertia(m["shank"], 0.05, SHANK_LENGTH),
    )  # fmt: skip
    # The knee capsule is what hits the floor first when the robot kneels or falls.
    _capsule(shank, [0, 0, 0.02], [0, 0, -SHANK_LENGTH + 0.07], 0.05, fall=True)
    ankle_pitch = _link(
        spec, shank, f"{side}_ankle_pitch_link", (0, 0, -SHANK_LENGTH), j["ankle_pitch"],
        "ankle_pitch_link", (0, 0, 0), box_inertia(m["ankle_pitch_link"], (0.08, 0.08, 0.06)),
    )  # fmt: skip
    ankle_roll = _link(
        spec, ankle_pitch, f"{side}_ankle_roll_link", (0, 0, 0), j["ankle_roll"],
        "ankle_roll_link", (0, 0, -0.02), box_inertia(m["ankle_roll_link"], (0.08, 0.08, 0.04)),
    )  # fmt: skip
    add_visual_geom(ankle_roll, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.04, 0, 0])
    foot_mass = m["foot"]
    foot_body = add_foot(
        ankle_roll, foot, KAIRO_SOLE, ANKLE_HEIGHT, foot_mass,
        (0.04, 0.0, -0.085), box_inertia(foot_mass, (KAIRO_SOLE.length, KAIRO_SOLE.width, 0.04)),
    )  # fmt: skip
    add_visual_geom(
        foot_body, type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.06, 0.05, 0.03], pos=[0.02, 0, -0.06]
    )
    return [j[k] for k in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")]


def _build_arm(spec: mujoco.MjSpec, chest: mujoco.MjsBody, side: str, sign: float):
    j = {spec_.name.removeprefix(f"{side}_"): spec_ for spec_ in arm_joints(side, sign)}
    m = _MASS
    upper, fore = 0.25, 0.25  # [m] upper arm and forearm lengths
    sp = _link(
        spec, chest, f"{side}_shoulder_pitch_link", (0.0, sign * 0.21, 0.33), j["shoulder_pitch"],
        "shoulder_pitch_link", (0, 0, 0), box_inertia(m["shoulder_pitch_link"], (0.08, 0.08, 0.08)),
    )  # fmt: skip
    sr = _link(
        spec, sp, f"{side}_shoulder_roll_link", (0, 0, 0), j["shoulder_roll"],
        "shoulder_roll_link", (0, 0, -0.03),
        box_inertia(m["shoulder_roll_link"], (0.07, 0.07, 0.08)),
    )  # fmt: skip
    ua = _link(
        spec, sr, f"{side}_upper_arm", (0, 0, 0), j["shoulder_yaw"], "upper_arm", (0, 0, -0.12),
        cylinder_inertia(m["upper_arm"], 0.045, upper),
    )  # fmt: skip
    _capsule(ua, [0, 0, -0.03], [0, 0, -upper + 0.03], 0.045, fall=True)
    el = _link(
        spec, ua, f"{side}_elbow_link", (0, 0, -upper), j["elbow"], "elbow_link", (0, 0, -0.05),
        cylinder_inertia(m["elbow_link"], 0.04, 0.1),
    )  # fmt: skip
    fa = _link(
        spec, el, f"{side}_forearm", (0, 0, -0.1), j["wrist_yaw"], "forearm", (0, 0, -0.07),
        cylinder_inertia(m["forearm"], 0.035, fore - 0.1),
    )  # fmt: skip
    _capsule(el, [0, 0, 0], [0, 0, -fore + 0.03], 0.04, fall=True)
    wr = _link(
        spec, fa, f"{side}_wrist_link", (0, 0, -(fore - 0.1)), j["wrist_pitch"], "wrist_link",
        (0, 0, 0), box_inertia(m["wrist_link"], (0.05, 0.05, 0.05)),
    )  # fmt: skip
    hand = wr.add_body(name=f"{side}_hand", pos=[0, 0, -0.03])
    set_inertial(hand, m["hand"], (0, 0, -0.05), box_inertia(m["hand"], (0.06, 0.04, 0.1)))
    add_fall_geom(hand, type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.02, 0.05], pos=[0, 0, -0.05])
    return [j[k] for k in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow",
                           "wrist_yaw", "wrist_pitch")]  # fmt: skip


def build_kairo_spec() -> mujoco.MjSpec:
    """Build kairo as an :class:`mujoco.MjSpec` (robot only, no floor)."""
    spec = new_robot_spec("kairo")
    m = _MASS
    waist = spec.worldbody.add_body(name=BASE_BODY, pos=[0, 0, WAIST_HALF_SITTING])
    waist.add_freejoint(name=names.BASE_FREE_JOINT)
    set_inertial(waist, m["waist"], (0.0, 0.0, -0.02), box_inertia(m["waist"], (0.16, 0.26, 0.16)))
    add_fall_geom(waist, type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.08, 0.13, 0.07], pos=[0, 0, -0.02])
    add_imu_site(waist, (0.0, 0.0, 0.0))

    joints = _build_leg(spec, waist, names.LEFT, 1.0)
    joints += _build_leg(spec, waist, names.RIGHT, -1.0)

    chest_j = {j.name: j for j in chest_joints()}
    chest_yaw = _link(
        spec, waist, "chest_yaw_link", (0, 0, 0.1), chest_j["chest_yaw"], "chest_yaw_link",
        (0, 0, 0.03), box_inertia(m["chest_yaw_link"], (0.12, 0.16, 0.06)),
    )  # fmt: skip
    # The backpack (batteries) sits behind the chest, so the chest CoM is slightly back.
    chest = _link(
        spec, chest_yaw, TORSO_BODY, (0, 0, 0), chest_j["chest_pitch"], "chest", (-0.022, 0, 0.2),
        box_inertia(m["chest"], (0.28, 0.34, 0.4)),
    )  # fmt: skip
    add_fall_geom(
        chest, type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.13, 0.16, 0.17], pos=[-0.02, 0, 0.2]
    )
    joints += [chest_j["chest_yaw"], chest_j["chest_pitch"]]

    neck_j = {j.name: j for j in neck_joints()}
    neck = _link(
        spec, chest, "neck_yaw_link", (0, 0, 0.434), neck_j["neck_yaw"], "neck_yaw_link",
        (0, 0, 0.02), box_inertia(m["neck_yaw_link"], (0.05, 0.05, 0.05)),
    )  # fmt: skip
    head = _link(
        spec, neck, "head", (0, 0, 0.0), neck_j["neck_pitch"], "head", (0.01, 0, 0.08),
        box_inertia(m["head"], (0.18, 0.18, 0.2)),
    )  # fmt: skip
    add_fall_geom(head, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.1, 0, 0], pos=[0.01, 0, 0.08])
    joints += [neck_j["neck_yaw"], neck_j["neck_pitch"]]

    joints += _build_arm(spec, chest, "left", 1.0)
    joints += _build_arm(spec, chest, "right", -1.0)
    expected = [j.name for j in kairo_joints()]
    if [j.name for j in joints] != expected:  # pragma: no cover - a programming error
        raise RuntimeError("kairo joint order differs from kairo_joints()")
    return finish_robot(spec, joints)


def kairo_xml() -> str:
    """The MJCF text of a fresh kairo build (what ``models/kairo/kairo.xml`` must hold)."""
    header = "<!-- Generated by hrpstop.robots.kairo; do not edit by hand. -->\n"
    return header + build_kairo_spec().to_xml()


def kairo_mjcf_path(directory: Path | str | None = None) -> Path:
    """Kairo's MJCF: the repository's ``models/kairo/kairo.xml``, or a build in the cache.

    The cached build is named by a hash of the builder's source files and of
    the MuJoCo version, so a changed builder writes a new file.

    Args:
        directory: cache directory (default :func:`hrpstop.cache.cache_dir`);
            given, the repository file is not used.
    """
    import hashlib

    from hrpstop.cache import cache_dir

    if directory is None and KAIRO_MJCF_PATH.is_file():
        return KAIRO_MJCF_PATH
    digest = hashlib.sha256(mujoco.__version__.encode())
    here = Path(__file__).resolve().parent
    for name in _BUILDER_SOURCES:
        digest.update((here / name).read_bytes())
    path = cache_dir(directory) / f"kairo-{digest.hexdigest()[:16]}.xml"
    if not path.is_file():
        try:
            write_kairo(path)
        except OSError as error:
            from hrpstop.errors import RobotError

            raise RobotError(f"cannot write kairo's generated model to {path}: {error}") from error
    return path


def write_kairo(path: Path = KAIRO_MJCF_PATH) -> Path:
    """Write a fresh kairo build to ``path`` atomically; return the path."""
    import os
    import tempfile

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".kairo-", suffix=".xml")
    with os.fdopen(fd, "w") as stream:
        stream.write(kairo_xml())
    os.replace(tmp, path)
    return path


if __name__ == "__main__":
    print(write_kairo())
