"""Check that MuJoCo and Pinocchio read the same robot from its MJCF.

The simulator is MuJoCo; the walking controller's inverse kinematics is
Pinocchio, built from the same MJCF by ``pinocchio.buildModelFromMJCF``. Any
frame that path moves (a site on a welded body whose offset is dropped, a
rotated inertial, a missed armature) makes the IK steer the feet to the wrong
place without any error. :func:`compare_engines` puts both models in the same
configurations and compares every named frame, the mass and the CoM.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from hrpstop.errors import RobotError
from hrpstop.robots import names
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.loading import mujoco_model, new_data, pinocchio_model

__all__ = ["FRAME_TOLERANCE", "EngineComparison", "compare_engines", "compare_models"]

FRAME_TOLERANCE = 1e-6  # [m] largest allowed frame position difference between the engines
MASS_TOLERANCE = 1e-6  # [kg]


@dataclass(frozen=True)
class EngineComparison:
    """How far MuJoCo and Pinocchio disagree on a robot.

    Attributes:
        frames: number of frames compared (bodies and sites present in both).
        configurations: number of configurations compared (half-sitting + random).
        max_frame_error: largest position difference over frames and configurations [m].
        worst_frame: the frame where it occurs.
        mass_mujoco: total mass in MuJoCo [kg].
        mass_pinocchio: total mass in Pinocchio [kg].
        max_com_error: largest CoM difference over the configurations [m].
        sole_frames: the sole-site position difference of each foot at half-sitting [m].
    """

    frames: int
    configurations: int
    max_frame_error: float  # [m]
    worst_frame: str
    mass_mujoco: float  # [kg]
    mass_pinocchio: float  # [kg]
    max_com_error: float  # [m]
    sole_frames: dict[str, float] = field(default_factory=dict)  # [m]

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready values."""
        return {
            "frames": self.frames,
            "configurations": self.configurations,
            "max_frame_error": self.max_frame_error,
            "worst_frame": self.worst_frame,
            "mass_mujoco": self.mass_mujoco,
            "mass_pinocchio": self.mass_pinocchio,
            "max_com_error": self.max_com_error,
            "sole_frames": dict(self.sole_frames),
        }


def _configurations(model: mujoco.MjModel, qpos0: np.ndarray, n_random: int, seed: int) -> list:
    rng = np.random.default_rng(seed)
    configs = [qpos0.copy()]
    for _ in range(n_random):
        qpos = qpos0.copy()
        quat_wxyz = rng.normal(size=4)
        qpos[3:7] = quat_wxyz / np.linalg.norm(quat_wxyz)
        qpos[0:3] += rng.uniform(-0.3, 0.3, 3)
        for j in range(model.njnt):
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
                low, high = model.jnt_range[j] if model.jnt_limited[j] else (-np.pi, np.pi)
                qpos[model.jnt_qposadr[j]] = rng.uniform(low, high)
        configs.append(qpos)
    return configs


def compare_engines(
    robot: RobotDescription,
    *,
    n_random: int = 3,
    seed: int = 0,
    tolerance: float = FRAME_TOLERANCE,
) -> EngineComparison:
    """Compare the frames, mass and CoM of ``robot`` in MuJoCo and Pinocchio.

    See :func:`compare_models`; the sole sites must be Pinocchio frames.

    Raises:
        RobotError: as :func:`compare_models`, with the robot's name and file.
    """
    pin_model = pinocchio_model(robot)
    for foot in names.FEET:
        if not pin_model.existFrame(foot.sole_site):
            raise RobotError(
                f"robot {robot.name!r}: Pinocchio's model of {robot.mjcf_path} has no frame "
                f"{foot.sole_site!r}; the IK could not target the {foot.side} sole"
            )
    mj_model = mujoco_model(robot)
    qpos0 = new_data(robot, mj_model).qpos.copy()
    try:
        return compare_models(
            mj_model, pin_model, qpos0, n_random=n_random, seed=seed, tolerance=tolerance
        )
    except RobotError as error:
        raise RobotError(f"robot {robot.name!r} ({robot.mjcf_path}): {error}") from None


def compare_models(
    mj_model: mujoco.MjModel,
    pin_model: Any,
    qpos0: np.ndarray,
    *,
    n_random: int = 3,
    seed: int = 0,
    tolerance: float = FRAME_TOLERANCE,
) -> EngineComparison:
    """Compare a MuJoCo model and the Pinocchio model read from the same MJCF.

    Every MuJoCo body and site whose name is also a Pinocchio frame is
    compared at ``qpos0`` and at ``n_random`` random configurations (random
    base pose, hinges uniform in their ranges).

    Raises:
        RobotError: naming the frame (or the mass, or the CoM) and the
            difference, if the engines disagree by more than ``tolerance`` [m]
            (the mass by :data:`MASS_TOLERANCE` [kg]).
    """
    import pinocchio as pin

    from hrpstop.robots.mapping import JointMapping

    mapping = JointMapping.from_models(mj_model, pin_model)
    mj_data = mujoco.MjData(mj_model)
    pin_data = pin_model.createData()
    pairs: list[tuple[str, str, int, int]] = []  # (name, kind, mujoco id, pinocchio frame id)
    for kind, count, obj, frame_type in (
        ("body", mj_model.nbody, mj_model.body, pin.FrameType.BODY),
        ("site", mj_model.nsite, mj_model.site, pin.FrameType.OP_FRAME),
    ):
        for i in range(count):
            name = obj(i).name
            # By type: a body may share its name with a joint (a base link "root").
            if name and pin_model.existFrame(name, frame_type):
                pairs.append((name, kind, i, pin_model.getFrameId(name, frame_type)))
            elif name and pin_model.existFrame(name):
                pairs.append((name, kind, i, pin_model.getFrameId(name)))
    mass_mj = float(mj_model.body_subtreemass[0])
    mass_pin = float(sum(inertia.mass for inertia in pin_model.inertias))
    if abs(mass_mj - mass_pin) > MASS_TOLERANCE:
        raise RobotError(
            f"total mass {mass_mj:.6f} kg in MuJoCo but {mass_pin:.6f} kg in Pinocchio"
        )
    worst, worst_name, com_error, sole = 0.0, "", 0.0, {}
    sole_sites = {foot.sole_site for foot in names.FEET}
    configs = _configurations(mj_model, np.asarray(qpos0, float), n_random, seed)
    for k, qpos in enumerate(configs):
        mj_data.qpos[:] = qpos
        mujoco.mj_kinematics(mj_model, mj_data)
        mujoco.mj_comPos(mj_model, mj_data)
        q = mapping.qpos_to_q(qpos)
        pin.framesForwardKinematics(pin_model, pin_data, q)
        com_pin = pin.centerOfMass(pin_model, pin_data, q)
        com_error = max(com_error, float(np.linalg.norm(com_pin - mj_data.subtree_com[0])))
        for name, kind, i, f in pairs:
            pos_mj = mj_data.xpos[i] if kind == "body" else mj_data.site_xpos[i]
            error = float(np.linalg.norm(pin_data.oMf[f].translation - pos_mj))
            if k == 0 and name in sole_sites:
                sole[name] = error
            if error > worst:
                worst, worst_name = error, f"{kind} {name!r}"
    if worst > tolerance:
        raise RobotError(
            f"{worst_name} is {worst * 1e3:.3f} mm apart in MuJoCo and Pinocchio "
            f"(tolerance {tolerance * 1e3:.3f} mm): the MJCF holds something Pinocchio's "
            "reader changes (e.g. a site on a body welded to a welded body)"
        )
    if com_error > tolerance:
        raise RobotError(
            f"the CoM is {com_error * 1e3:.3f} mm apart in MuJoCo and Pinocchio "
            f"(tolerance {tolerance * 1e3:.3f} mm)"
        )
    return EngineComparison(
        frames=len(pairs),
        configurations=len(configs),
        max_frame_error=worst,
        worst_frame=worst_name,
        mass_mujoco=mass_mj,
        mass_pinocchio=mass_pin,
        max_com_error=com_error,
        sole_frames=sole,
    )
