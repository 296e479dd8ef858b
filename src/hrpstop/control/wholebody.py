r"""Whole-body inverse kinematics by Resolved Momentum Control (Kajita et al., IROS 2003).

Every control tick, the joint velocities ``v`` (Pinocchio's free-flyer layout,
base twist in the base frame) are chosen in two priority levels:

1. **Feet** (exact, up to damping): the support foot stays fixed and the swing
   foot follows its trajectory, :math:`J_{foot} v = \dot x^{ref}_{foot} + k_f e_{foot}`.
2. **Momentum and posture** (least squares in the null space of level 1):

   * linear momentum :math:`A_G^{lin} v = M (\dot c^{ref} + k_c (c^{ref} - c))`,
     i.e. the whole-body CoM follows the pattern generator's cart;
   * the waist (base) orientation is held upright with the heading of the feet;
   * the angular momentum about the CoM is **left free** (weight 0 by default):
     the upper-body joints hold their half-sitting posture instead, as HRP-2's
     walking pattern does. A non-zero ``angular_momentum`` weight asks for
     :math:`A_G^{ang} v = 0` as well.

:math:`A_G` is Pinocchio's centroidal momentum matrix. ``v`` is integrated on the
configuration manifold into the next joint-angle references. Joint velocity limits
scale the whole step down (keeping its direction) and joint position limits clamp
the result; both are reported.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from hrpstop.constants import CONTROL_DT
from hrpstop.errors import ConfigError, check_positive
from hrpstop.robots.description import RobotDescription

__all__ = ["FootTarget", "IkGains", "IkResult", "WholeBodyIK", "WholeBodyTargets"]


@dataclass(frozen=True)
class IkGains:
    """Feedback gains and weights of the whole-body IK."""

    foot: float = 100.0  # [1/s], foot pose error feedback
    com: float = 100.0  # [1/s], CoM position error feedback
    waist: float = 50.0  # [1/s], waist orientation error feedback
    posture: float = 10.0  # [1/s], upper-body posture feedback
    waist_weight: float = 1.0  # [1]
    posture_weight: float = 0.1  # [1]
    angular_momentum: float = 0.0  # [1], 0 leaves the angular momentum free
    damping: float = 1e-8  # [1], damped pseudo-inverse regulariser

    def __post_init__(self) -> None:
        for key in ("foot", "com", "waist", "posture", "damping"):
            check_positive(key, getattr(self, key))
        for key in ("waist_weight", "posture_weight", "angular_momentum"):
            if not getattr(self, key) >= 0:
                raise ConfigError(f"{key}={getattr(self, key)} must be >= 0")


@dataclass(frozen=True)
class FootTarget:
    """Where a sole frame should be: (x, y, z, yaw) and its rate, in world.

    ``roll_pitch`` tilts the sole about its own x and y axes (the stabilizer's
    ankle compliance); the walking pattern itself keeps the soles flat.
    """

    pose_xyz_yaw: np.ndarray  # (4,) [m, m, m, rad]
    rate_xyz_yaw: np.ndarray  # (4,) [m/s, m/s, m/s, rad/s]
    roll_pitch: tuple[float, float] = (0.0, 0.0)  # [rad] about the sole's x, then y


@dataclass(frozen=True)
class WholeBodyTargets:
    """Targets of one tick."""

    com_in_world: np.ndarray  # (3,) [m]
    com_velocity_in_world: np.ndarray  # (3,) [m/s]
    feet: dict[str, FootTarget]  # by side
    waist_yaw: float = 0.0  # [rad]


@dataclass(frozen=True)
class IkResult:
    """The IK's output for one tick."""

    q: np.ndarray  # Pinocchio configuration (nq,)
    v: np.ndarray  # velocity used (nv,)
    joint_angles: np.ndarray  # actuated joints in robot.joint_names order [rad]
    joint_velocities: np.ndarray  # their rates [rad/s]
    velocity_scale: float  # 1 when no velocity limit bound, < 1 when one did
    limited_joints: tuple[str, ...] = field(default=())  # joints at a velocity or position limit


def _yaw_rotation(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _damped_pinv(jac: np.ndarray, damping: float) -> np.ndarray:
    """J^T (J J^T + λ I)^-1."""
    jjt = jac @ jac.T
    jjt[np.diag_indices_from(jjt)] += damping
    return np.linalg.solve(jjt, jac).T


class WholeBodyIK:
    """Resolved Momentum Control on a Pinocchio model of ``robot``.

    Args:
        robot: The robot description (joint names, limits, frames).
        model: Its Pinocchio model (from the same MJCF).
        q: Initial configuration (nq,).
        gains: IK gains and weights.
    """

    def __init__(
        self,
        robot: RobotDescription,
        model: pin.Model,
        q: np.ndarray,
        gains: IkGains | None = None,
    ) -> None:
        self.robot = robot
        self.model = model
        self.data = model.createData()
        self.gains = IkGains() if gains is None else gains
        self.q = np.array(q, dtype=float)
        self.mass = float(sum(inertia.mass for inertia in model.inertias))
        self.foot_frames = {foot.side: model.getFrameId(foot.sole_site) for foot in robot.feet}
        self._joint_q = np.array(
            [model.joints[model.getJointId(n)].idx_q for n in robot.joint_names]
        )
        self._joint_v = np.array(
            [model.joints[model.getJointId(n)].idx_v for n in robot.joint_names]
        )
        self._vel_limit = np.asarray(robot.velocity_limits, dtype=float)
        limits = np.asarray(robot.position_limits, dtype=float)
        self._q_low, self._q_high = limits[:, 0], limits[:, 1]
        leg_words = ("hip", "knee", "ankle", "leg")
        self._upper = np.array(
            [i for i, n in enumerate(robot.joint_names) if not any(w in n for w in leg_words)],
            dtype=int,
        )
        self._half_sitting = np.asarray(robot.half_sitting, dtype=float)
        # Posture task rows (weighted selection of the upper-body joints), built once.
        self._posture_rows = np.zeros((self._upper.size, model.nv))
        self._posture_rows[np.arange(self._upper.size), self._joint_v[self._upper]] = (
            self.gains.posture_weight
        )

    # ---- kinematics helpers ------------------------------------------------------------
    def update(self, q: np.ndarray | None = None) -> None:
        """Compute kinematics, Jacobians and the centroidal map at ``q`` (default: own q)."""
        q = self.q if q is None else q
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        pin.computeCentroidalMap(self.model, self.data, q)
        pin.centerOfMass(self.model, self.data, q, False)

    def com(self) -> np.ndarray:
        """Whole-body CoM [m] at the last :meth:`update`."""
        return self.data.com[0].copy()

    def foot_pose(self, side: str) -> pin.SE3:
        """Sole-frame placement at the last :meth:`update`."""
        return self.data.oMf[self.foot_frames[side]]

    def foot_jacobian(self, side: str) -> np.ndarray:
        """Sole-frame Jacobian (6, nv), world-aligned, at the last :meth:`update`."""
        return pin.getFrameJacobian(
            self.model, self.data, self.foot_frames[side], pin.LOCAL_WORLD_ALIGNED
        )

    def com_jacobian(self) -> np.ndarray:
        """CoM Jacobian (3, nv) = A_G[:3] / M, at the last :meth:`update`."""
        return self.data.Ag[:3] / self.mass

    def joint_angles(self, q: np.ndarray | None = None) -> np.ndarray:
        """Actuated joint angles in ``robot.joint_names`` order [rad]."""
        q = self.q if q is None else q
        return q[self._joint_q].copy()

    # ---- one tick ------------------------------------------------------------------------
    def solve(self, targets: WholeBodyTargets, dt: float) -> IkResult:
        """Compute the velocity for ``targets``, integrate it over ``dt`` and return the result."""
        g = self.gains
        self.update()
        nv = self.model.nv
        # Level 1: both feet.
        rows, rhs = [], []
        for side, target in targets.feet.items():
            pose = self.foot_pose(side)
            rot_ref = _yaw_rotation(float(target.pose_xyz_yaw[3]))
            if target.roll_pitch != (0.0, 0.0):
                roll, pitch = target.roll_pitch
                rot_ref = rot_ref @ pin.rpy.rpyToMatrix(roll, pitch, 0.0)
            pos_err = target.pose_xyz_yaw[:3] - pose.translation
            rot_err = pose.rotation @ pin.log3(pose.rotation.T @ rot_ref)  # in world
            twist = np.concatenate(
                [target.rate_xyz_yaw[:3], [0.0, 0.0, target.rate_xyz_yaw[3]]]
            ) + g.foot * np.concatenate([pos_err, rot_err])
            rows.append(self.foot_jacobian(side))
            rhs.append(twist)
        j1 = np.vstack(rows)
        b1 = np.concatenate(rhs)
        j1_pinv = _damped_pinv(j1, g.damping)
        v1 = j1_pinv @ b1
        n1 = np.eye(nv) - j1_pinv @ j1
        # Level 2: CoM (linear momentum), waist, optional angular momentum, posture.
        rows, rhs = [], []
        com_err = targets.com_in_world - self.com()
        rows.append(self.com_jacobian())
        rhs.append(targets.com_velocity_in_world + g.com * com_err)
        base_rot = self.data.oMi[1].rotation
        waist_err = base_rot @ pin.log3(base_rot.T @ _yaw_rotation(targets.waist_yaw))
        j_base = pin.getJointJacobian(self.model, self.data, 1, pin.LOCAL_WORLD_ALIGNED)[3:]
        rows.append(g.waist_weight * j_base)
        rhs.append(g.waist_weight * g.waist * waist_err)
        if g.angular_momentum > 0:
            rows.append(g.angular_momentum * self.data.Ag[3:] / self.mass)
            rhs.append(np.zeros(3))
        if self._upper.size:
            q_err = self._half_sitting[self._upper] - self.q[self._joint_q[self._upper]]
            rows.append(self._posture_rows)
            rhs.append(g.posture_weight * g.posture * q_err)
        j2 = np.vstack(rows)
        b2 = np.concatenate(rhs)
        j2n = j2 @ n1
        v = v1 + n1 @ (_damped_pinv(j2n, g.damping) @ (b2 - j2 @ v1))
        # Limits.
        joint_v = v[self._joint_v]
        ratios = np.abs(joint_v) / self._vel_limit
        worst = float(ratios.max())
        scale = 1.0 if worst <= 1.0 else 1.0 / worst
        limited = [self.robot.joint_names[i] for i in np.nonzero(ratios > 1.0)[0]]
        v = v * scale
        q_next = pin.integrate(self.model, self.q, v * dt)
        joints = q_next[self._joint_q]
        clipped = np.clip(joints, self._q_low, self._q_high)
        limited += [
            self.robot.joint_names[i]
            for i in np.nonzero(clipped != joints)[0]
            if self.robot.joint_names[i] not in limited
        ]
        q_next[self._joint_q] = clipped
        self.q = q_next
        return IkResult(
            q_next.copy(), v, clipped.copy(), v[self._joint_v].copy(), scale, tuple(limited)
        )

    def converge(
        self, targets: WholeBodyTargets, dt: float = CONTROL_DT, iterations: int = 400
    ) -> float:
        """Iterate :meth:`solve` on fixed targets (a static solve); return the CoM error [m]."""
        for _ in range(iterations):
            self.solve(targets, dt)
        self.update()
        return float(np.linalg.norm(targets.com_in_world - self.com()))
