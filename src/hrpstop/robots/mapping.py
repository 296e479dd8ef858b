"""The one place that converts between MuJoCo (qpos, qvel) and Pinocchio (q, v).

Layouts, for a floating-base robot with actuated hinge joints:

============  ====================================  ====================================
slot          MuJoCo                                Pinocchio (free-flyer)
============  ====================================  ====================================
base position ``qpos[0:3]`` in world [m]            ``q[0:3]`` in world [m]
orientation   ``qpos[3:7]`` quaternion **wxyz**     ``q[3:7]`` quaternion **xyzw**
base linear   ``qvel[0:3]`` in **world** [m]/[s]    ``v[0:3]`` in the **base** frame
base angular  ``qvel[3:6]`` in the base frame       ``v[3:6]`` in the base frame
joints        by joint name (same order in practice, not assumed)
============  ====================================  ====================================

Both engines put the base linear velocity at the base origin (not the CoM).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from hrpstop.errors import RobotError

__all__ = [
    "JointMapping",
    "quat_wxyz_to_rotation",
    "quat_wxyz_to_xyzw",
    "quat_xyzw_to_wxyz",
]


_WXYZ_TO_XYZW = [1, 2, 3, 0]
_XYZW_TO_WXYZ = [3, 0, 1, 2]


def quat_wxyz_to_xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    """Reorder quaternions (..., 4) from (w, x, y, z) to (x, y, z, w)."""
    return np.asarray(quat_wxyz, dtype=float)[..., _WXYZ_TO_XYZW]


def quat_xyzw_to_wxyz(quat_xyzw: np.ndarray) -> np.ndarray:
    """Reorder quaternions (..., 4) from (x, y, z, w) to (w, x, y, z)."""
    return np.asarray(quat_xyzw, dtype=float)[..., _XYZW_TO_WXYZ]


def _rotation_rows(quat_wxyz: np.ndarray) -> list[list[float]]:
    """The rows of :func:`quat_wxyz_to_rotation` of one quaternion (4,), as Python floats.

    The same operations in the same order as the batched version (its norm sums the
    squares from w to z), so the result is the same to the bit, in a tenth of the time.
    """
    w, x, y, z = quat_wxyz.tolist()
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]


def quat_wxyz_to_rotation(quat_wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4) in (w, x, y, z) order."""
    q = np.asarray(quat_wxyz, dtype=float)
    if q.shape == (4,):
        return np.array(_rotation_rows(q))
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    rot = np.stack(
        [
            1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    )  # fmt: skip
    return rot.reshape((*q.shape[:-1], 3, 3))


@dataclass(frozen=True)
class JointMapping:
    """Index maps between a MuJoCo model and a Pinocchio model of the same robot.

    Build it with :meth:`from_models`. All methods accept single vectors or
    batches (leading dimensions).

    Attributes:
        nq: configuration size (same in both engines).
        nv: velocity size (same in both engines).
        joint_qpos: MuJoCo qpos index of each Pinocchio q slot after the base, (nq - 7,).
        joint_q: the matching Pinocchio q indices, (nq - 7,).
        joint_qvel: MuJoCo qvel index of each Pinocchio v slot after the base, (nv - 6,).
        joint_v: the matching Pinocchio v indices, (nv - 6,).
    """

    nq: int
    nv: int
    joint_qpos: np.ndarray  # (nq - 7,)
    joint_q: np.ndarray  # (nq - 7,)
    joint_qvel: np.ndarray  # (nv - 6,)
    joint_v: np.ndarray  # (nv - 6,)

    @classmethod
    def from_models(cls, mj_model: mujoco.MjModel, pin_model: object) -> JointMapping:
        """Match the joints of both models by name.

        Args:
            mj_model: MuJoCo model whose first joint is the base free joint.
            pin_model: ``pinocchio.Model`` whose joint 1 is a free-flyer.

        Raises:
            RobotError: if the models do not hold the same joints.
        """
        if mj_model.njnt == 0 or mj_model.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE:
            raise RobotError("the MuJoCo model's first joint must be the base free joint")
        if pin_model.njoints < 2 or pin_model.joints[1].shortname() != "JointModelFreeFlyer":
            raise RobotError("the Pinocchio model's first joint must be a free-flyer")
        if (mj_model.nq, mj_model.nv) != (pin_model.nq, pin_model.nv):
            raise RobotError(
                f"MuJoCo has nq={mj_model.nq}, nv={mj_model.nv} but Pinocchio has "
                f"nq={pin_model.nq}, nv={pin_model.nv}"
            )
        qpos, q, qvel, v = [], [], [], []
        for j in range(2, pin_model.njoints):
            name = pin_model.names[j]
            joint = pin_model.joints[j]
            if joint.nq != 1 or joint.nv != 1:
                raise RobotError(f"joint {name!r} is not a 1-DoF joint; only hinges are mapped")
            try:
                mj_joint = mj_model.joint(name)
            except KeyError:
                raise RobotError(f"Pinocchio joint {name!r} is not in the MuJoCo model") from None
            qpos.append(int(mj_model.jnt_qposadr[mj_joint.id]))
            qvel.append(int(mj_model.jnt_dofadr[mj_joint.id]))
            q.append(joint.idx_q)
            v.append(joint.idx_v)
        as_int = lambda xs: np.array(xs, dtype=int)  # noqa: E731
        return cls(mj_model.nq, mj_model.nv, as_int(qpos), as_int(q), as_int(qvel), as_int(v))

    def qpos_to_q(self, qpos: np.ndarray) -> np.ndarray:
        """MuJoCo qpos (..., nq), base quaternion wxyz -> Pinocchio q, base quaternion xyzw."""
        qpos = np.asarray(qpos, dtype=float)
        q = np.empty_like(qpos)
        q[..., 0:3] = qpos[..., 0:3]
        q[..., 3:7] = quat_wxyz_to_xyzw(qpos[..., 3:7])
        q[..., self.joint_q] = qpos[..., self.joint_qpos]
        return q

    def q_to_qpos(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio q (..., nq), base quaternion xyzw -> MuJoCo qpos, base quaternion wxyz."""
        q = np.asarray(q, dtype=float)
        qpos = np.empty_like(q)
        qpos[..., 0:3] = q[..., 0:3]
        qpos[..., 3:7] = quat_xyzw_to_wxyz(q[..., 3:7])
        qpos[..., self.joint_qpos] = q[..., self.joint_q]
        return qpos

    def qvel_to_v(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """MuJoCo qvel (..., nv) at ``qpos`` -> Pinocchio v (base linear velocity to base frame)."""
        qvel = np.asarray(qvel, dtype=float)
        qpos = np.asarray(qpos, dtype=float)
        v = np.empty_like(qvel)
        if qvel.ndim == 1 and qpos.ndim == 1:
            # One state (a run's every tick): Rᵀ qvel[0:3] on Python floats, summed in
            # the order einsum sums (the same to the bit; tested).
            (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = _rotation_rows(qpos[3:7])
            a, b, c = qvel[0:3].tolist()
            v[0:3] = (r00 * a + r10 * b + r20 * c, r01 * a + r11 * b + r21 * c,
                      r02 * a + r12 * b + r22 * c)  # fmt: skip
        else:
            rot_base_to_world = quat_wxyz_to_rotation(qpos[..., 3:7])
            v[..., 0:3] = np.einsum("...ji,...j->...i", rot_base_to_world, qvel[..., 0:3])
        v[..., 3:6] = qvel[..., 3:6]
        v[..., self.joint_v] = qvel[..., self.joint_qvel]
        return v

    def v_to_qvel(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Pinocchio v (..., nv) at ``q`` -> MuJoCo qvel (base linear velocity to world frame)."""
        v = np.asarray(v, dtype=float)
        quat_wxyz = quat_xyzw_to_wxyz(np.asarray(q, dtype=float)[..., 3:7])
        rot_base_to_world = quat_wxyz_to_rotation(quat_wxyz)
        qvel = np.empty_like(v)
        qvel[..., 0:3] = np.einsum("...ij,...j->...i", rot_base_to_world, v[..., 0:3])
        qvel[..., 3:6] = v[..., 3:6]
        qvel[..., self.joint_qvel] = v[..., self.joint_v]
        return qvel
