r"""Whole-body inverse kinematics by Resolved Momentum Control (Kajita et al., IROS 2003).

Every control tick the generalized velocity ``v`` (Pinocchio's free-flyer layout,
base twist in the base frame) solves one quadratic program
(:mod:`hrpstop.control.qp`, DAQP by default):

.. math::

    \min_v \; \| S\,(A_G v - h^{ref}) \|^2_{W}
        + w_b^2 \| J_{base}^{\omega} v - \omega^{ref}_{base} \|^2
        + w_p^2 \| v_{upper} - k_p (q^{hs}_{upper} - q_{upper}) \|^2 + \epsilon \|v\|^2

    \text{s.t.}\quad J_{foot} v = \dot x^{ref}_{foot} + k_f e_{foot} \quad\text{(both feet)}

    \max(-\dot q^{max}, \gamma (q^{min} + m - q)) \le v_{joints}
        \le \min(\dot q^{max}, \gamma (q^{max} - m - q)),\quad \gamma \le 1/\Delta t

* :math:`A_G` is Pinocchio's centroidal momentum matrix (``computeCentroidalMap``):
  :math:`A_G v = (P, L)`, the linear momentum and the angular momentum about the
  CoM, world frame (:mod:`hrpstop.control.momentum`).
* :math:`h^{ref} = (M(\dot c^{ref} + k_c(c^{ref} - c)),\; L^{ref})`; ``L^{ref}`` is the
  target's :attr:`WholeBodyTargets.angular_momentum_in_world` (0 when None).
* ``S`` is the momentum selection matrix (:attr:`IkGains.momentum_selection`);
  :attr:`IkGains.free_angular_momentum` drops the L rows (Kajita's "free" components).
* The feet are equality constraints: the top priority. The upper body (the joints
  off every base-to-sole chain, :mod:`hrpstop.control.kinematic_structure`) holds
  half-sitting (kept :attr:`IkGains.posture_clearance` inside each range) only
  through a weak posture term, so it is free to realise L: the arms swing and the
  chest turns against the legs.
* **Default: L free** (``free_angular_momentum=True``), chosen by measurement: the
  L task halves the angular momentum of a walk but costs support margin, and TALOS
  falls at most of the weights tried (``docs/rmc.md``).
* Joint position and velocity limits are bounds of the same QP. When they cannot
  hold together with the feet, the QP is solved again with the feet as a heavily
  weighted cost; the foot-task residual of every solve is reported
  (:attr:`IkResult.foot_task_residual`), never hidden.

``IkGains(solver="pinv", free_angular_momentum=True)`` keeps the previous two-level
damped pseudo-inverse (CoM task, velocity scaling and position clipping) for comparison.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from hrpstop.constants import CONTROL_DT
from hrpstop.control.ik_interface import IkGains, IkResult, WholeBodyTargets
from hrpstop.control.kinematic_structure import (
    support_chain_joints,
    trunk_joints,
    upper_body_joints,
)
from hrpstop.control.qp import QpSolver
from hrpstop.robots.description import RobotDescription

__all__ = ["WholeBodyIK"]


def _yaw_rotation(yaw: float) -> np.ndarray:
    """Rotation about world z by ``yaw`` [rad]."""
    c, s = math.cos(yaw), math.sin(yaw)
    out = np.eye(3)
    out[0, 0], out[0, 1], out[1, 0], out[1, 1] = c, -s, s, c
    return out


def _at_bounds(joint_v: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Which joint rates sit on their lower or upper bound (to a relative 1e-6)."""
    tol = 1e-6 * np.maximum(1.0, np.abs(high))
    return (joint_v >= high - tol) | (joint_v <= low + tol)


class WholeBodyIK:
    """Resolved Momentum Control on a Pinocchio model of ``robot``.

    Args:
        robot: The robot description (joint names, limits, frames).
        model: Its Pinocchio model (from the same MJCF).
        q: Initial configuration (nq,).
        gains: IK gains, weights and solver.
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
        upper_names = set(upper_body_joints(model, [f.sole_site for f in robot.feet]))
        self.upper_body = tuple(n for n in robot.joint_names if n in upper_names)
        self._upper = np.array(
            [i for i, n in enumerate(robot.joint_names) if n in upper_names], dtype=int
        )
        trunk = set(trunk_joints(model, [f.sole_site for f in robot.feet]))
        self.trunk = tuple(n for n in self.upper_body if n in trunk)
        self._half_sitting = np.asarray(robot.half_sitting, dtype=float)
        # Posture task rows (weighted selection of the upper-body joints), built once.
        self._posture_w = np.array(
            [
                self.gains.trunk_posture_weight
                if robot.joint_names[i] in trunk
                else self.gains.posture_weight
                for i in self._upper
            ]
        )
        self._posture_rows = np.zeros((self._upper.size, model.nv))
        self._posture_rows[np.arange(self._upper.size), self._joint_v[self._upper]] = (
            self._posture_w
        )
        self._sole_half_length = 0.5 * float(robot.sole.length)  # [m]
        # Pieces of the QP that only depend on the gains, built once.
        g = self.gains
        self._momentum_w = g.selection_weights / self.mass  # (6,) rows of A_G / M
        self._momentum_w_col = self._momentum_w[:, None]
        self._momentum_w_mass = self._momentum_w * self.mass
        self._upper_v = self._joint_v[self._upper]
        self._posture_w2 = self._posture_w**2
        self._posture_w2_kp = self._posture_w2 * g.posture
        self._neg_vel_limit = -self._vel_limit
        lo_u, hi_u = self._q_low[self._upper], self._q_high[self._upper]
        clear = np.minimum(g.posture_clearance, 0.5 * (hi_u - lo_u))
        self._half_sitting_upper = np.clip(
            self._half_sitting[self._upper], lo_u + clear, hi_u - clear
        )
        self._h_diag = np.full(model.nv, g.damping)
        self._diag = np.arange(model.nv)
        self._h_diag[self._upper_v] += self._posture_w2
        self._rows = np.zeros((9, model.nv))
        self._rows_rhs = np.zeros(9)
        self._q_low_m = self._q_low + g.limit_margin
        self._q_high_m = self._q_high - g.limit_margin
        self._qp = QpSolver(self.gains.qp_backend, model.nv, 6 * len(self.foot_frames))
        # Each leg's joints (robot.joint_names indices): a swing foot yields to their limits.
        index = {n: i for i, n in enumerate(robot.joint_names)}
        self._leg_joints = {
            foot.side: np.array(
                [index[model.names[j]] for j in support_chain_joints(model, [foot.sole_site])]
            )
            for foot in robot.feet
        }
        self._qp_yield: QpSolver | None = None  # the feet but one as constraints, built on use
        self._yaw_cache: dict[float, np.ndarray] = {}  # reference yaw rotations, read-only
        self._feet_buffers: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._lb = np.full(model.nv, -np.inf)
        self._ub = np.full(model.nv, np.inf)

    # ---- kinematics helpers ------------------------------------------------------------
    def update(self, q: np.ndarray | None = None) -> None:
        """Compute kinematics, Jacobians and the centroidal map at ``q`` (default: own q)."""
        q = self.q if q is None else q
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        pin.computeCentroidalMap(self.model, self.data, q)
        # The CoM from the placements just computed (no third forward-kinematics pass).
        pin.centerOfMass(self.model, self.data, pin.KinematicLevel.POSITION, False)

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

    def momentum_matrix(self) -> np.ndarray:
        """Centroidal momentum matrix A_G (6, nv) at the last :meth:`update`: A_G v = (P, L)."""
        return self.data.Ag.copy()

    def joint_angles(self, q: np.ndarray | None = None) -> np.ndarray:
        """Actuated joint angles in ``robot.joint_names`` order [rad]."""
        q = self.q if q is None else q
        return q[self._joint_q].copy()

    # ---- task pieces ---------------------------------------------------------------------
    def _feet_task(self, targets: WholeBodyTargets) -> tuple[np.ndarray, np.ndarray]:
        """Rows (6 n_feet, nv) and right-hand side of the foot velocity task.

        The arrays are buffers of this IK, overwritten by the next call.
        """
        k_f = self.gains.foot
        feet = targets.feet
        buffers = self._feet_buffers.get(len(feet))
        if buffers is None:
            n = len(feet)
            buffers = (np.empty((6 * n, self.model.nv)), np.empty(6 * n))
            self._feet_buffers[n] = buffers
        jac, rhs = buffers
        yaw_matrix = self._yaw_matrix
        data, model, world = self.data, self.model, pin.LOCAL_WORLD_ALIGNED
        placements, frames, log3 = data.oMf, self.foot_frames, pin.log3
        i = 0
        for side, target in feet.items():
            frame = frames[side]
            pose = placements[frame]
            rot = pose.rotation
            pose_ref, rate_ref = target.pose_xyz_yaw, target.rate_xyz_yaw
            ref = yaw_matrix(float(pose_ref[3]))
            if target.roll_pitch != (0.0, 0.0):
                roll, pitch = target.roll_pitch
                ref = ref @ pin.rpy.rpyToMatrix(roll, pitch, 0.0)
            rhs[i : i + 3] = rate_ref[:3] + k_f * (pose_ref[:3] - pose.translation)
            rhs[i + 3 : i + 6] = k_f * (rot @ log3(rot.T @ ref))  # in world
            rhs[i + 5] += rate_ref[3]
            jac[i : i + 6] = pin.getFrameJacobian(model, data, frame, world)
            i += 6
        return jac, rhs

    def _yaw_matrix(self, yaw: float) -> np.ndarray:
        """Rotation about world z by ``yaw`` [rad], read-only, cached for the walk's few yaws."""
        rot = self._yaw_cache.get(yaw)
        if rot is None:
            if len(self._yaw_cache) >= 64:  # a turning walk: keep the cache small
                self._yaw_cache.clear()
            rot = self._yaw_cache[yaw] = _yaw_rotation(yaw)
            rot.flags.writeable = False
        return rot

    def _waist_task(self, targets: WholeBodyTargets) -> tuple[np.ndarray, np.ndarray]:
        base_rot = self.data.oMi[1].rotation
        ref = self._yaw_matrix(float(targets.waist_yaw))
        waist_err = base_rot @ pin.log3(base_rot.T @ ref)
        j_base = pin.getJointJacobian(self.model, self.data, 1, pin.LOCAL_WORLD_ALIGNED)
        return j_base[3:], self.gains.waist * waist_err

    def _foot_residual(self, jac: np.ndarray, rhs: np.ndarray, v: np.ndarray, dt: float) -> float:
        err = (jac @ v - rhs).tolist()  # per foot: linear (3), angular (3)
        half = self._sole_half_length
        worst = max(
            math.hypot(*err[i : i + 3]) + half * math.hypot(*err[i + 3 : i + 6])
            for i in range(0, len(err), 6)
        )
        return worst * dt

    # ---- one tick ------------------------------------------------------------------------
    def solve(self, targets: WholeBodyTargets, dt: float) -> IkResult:
        """Compute the velocity for ``targets``, integrate it over ``dt`` and return the result."""
        if self.gains.solver == "pinv":
            from hrpstop.control.wholebody_pinv import solve_pinv

            return solve_pinv(self, targets, dt)
        return self._solve_qp(targets, dt)

    def _solve_qp(self, targets: WholeBodyTargets, dt: float) -> IkResult:
        g = self.gains
        self.update()
        j_feet, b_feet = self._feet_task(targets)
        # Momentum rows (P/M, L/M) = A_G v / M, weighted by S; then the waist rows.
        rows = self._rows  # (9, nv), reused
        r = self._rows_rhs  # (9,)
        w_col, w_mass = self._momentum_w_col, self._momentum_w_mass
        if targets.angular_momentum_weight is not None:
            w_mass = w_mass.copy()
            w_mass[3:] = np.asarray(g.momentum_selection[3:]) * targets.angular_momentum_weight
            w_col = (w_mass / self.mass)[:, None]
        np.multiply(w_col, self.data.Ag, out=rows[:6])
        r[:3] = targets.com_velocity_in_world + g.com * (targets.com_in_world - self.data.com[0])
        if targets.angular_momentum_in_world is None:
            r[3:6] = 0.0
        else:
            r[3:6] = np.asarray(targets.angular_momentum_in_world, dtype=float) / self.mass
        r[:6] *= w_mass
        j_base, b_base = self._waist_task(targets)
        ww = g.waist_weight if targets.waist_weight is None else targets.waist_weight
        np.multiply(ww, j_base, out=rows[6:])
        np.multiply(ww, b_base, out=r[6:])
        H = rows.T @ rows  # (nv, nv)
        H[self._diag, self._diag] += self._h_diag  # damping + diagonal posture rows
        c = -(rows.T @ r)  # (nv,)
        qj = self.q[self._joint_q]
        if self._upper.size:
            # Posture rows w_p e_j v = w_p k_p (q_hs - q): contributes -w_p² k_p (q_hs - q).
            q_err = self._half_sitting_upper - qj[self._upper]
            c[self._upper_v] -= self._posture_w2_kp * q_err
        # Joint limits as bounds on v: velocity, and position approached at rate γ.
        gamma = min(g.limit_gain, 1.0 / dt)  # [1/s]
        low = np.maximum(self._neg_vel_limit, gamma * (self._q_low_m - qj))
        high = np.minimum(self._vel_limit, gamma * (self._q_high_m - qj))
        np.minimum(low, high, out=low)  # a joint already outside its range may only come back
        self._lb[self._joint_v] = low
        self._ub[self._joint_v] = high
        sol = self._qp.solve(H, c, j_feet, b_feet, self._lb, self._ub)
        relaxed = not sol.solved
        v = at_bound = joint_v = None
        if sol.solved:
            # Clipping moves only rates outside their bounds onto them, so which joints
            # are at a bound is the same before and after it: one test serves both the
            # yield and the report.
            v = np.minimum(np.maximum(sol.x, self._lb), self._ub)  # solver tolerance (≈1e-9)
            joint_v = v[self._joint_v]
            at_bound = _at_bounds(joint_v, low, high)
        yielding = self._yielding_rows(targets, at_bound)
        if yielding is not None:
            # A swing foot's own leg is at a limit (or the feet and the limits cannot hold
            # together): that foot's rows become a weighted cost; the standing foot stays hard.
            ws = g.yield_foot_weight**2
            j_s, b_s = j_feet[yielding], b_feet[yielding]
            hard = ~yielding
            if self._qp_yield is None:
                self._qp_yield = QpSolver(g.qp_backend, self.model.nv, int(hard.sum()))
            sol = self._qp_yield.solve(
                H + ws * (j_s.T @ j_s), c - ws * (j_s.T @ b_s),
                j_feet[hard], b_feet[hard], self._lb, self._ub,
            )  # fmt: skip
            relaxed = not sol.solved
            v = at_bound = None
        if relaxed:
            # The feet and the limits cannot hold together: keep the limits, make the
            # feet a heavily weighted cost, and report the residual.
            ws = g.soft_foot_weight
            nv = self.model.nv
            soft = QpSolver(g.qp_backend, nv, 0)
            sol2 = soft.solve(
                H + ws * (j_feet.T @ j_feet), c - ws * (j_feet.T @ b_feet),
                np.zeros((0, nv)), np.zeros(0), self._lb, self._ub,
            )  # fmt: skip
            sol = sol2 if sol2.solved else None
        if at_bound is None:
            x = np.zeros(self.model.nv) if sol is None else sol.x
            v = np.minimum(np.maximum(x, self._lb), self._ub)  # solver tolerance (≈1e-9)
            joint_v = v[self._joint_v]
            at_bound = _at_bounds(joint_v, low, high)
        residual = self._foot_residual(j_feet, b_feet, v, dt)
        at_limit = np.flatnonzero(at_bound)
        names = self.robot.joint_names
        limited = tuple([names[i] for i in at_limit.tolist()]) if at_limit.size else ()
        q_next = pin.integrate(self.model, self.q, v * dt)
        self.q = q_next
        return IkResult(
            q_next.copy(), v, q_next[self._joint_q], joint_v, 1.0, limited, residual, relaxed,
            yielding is not None,
        )  # fmt: skip

    def _yielding_rows(
        self, targets: WholeBodyTargets, at_bound: np.ndarray | None
    ) -> np.ndarray | None:
        """Foot rows to soften: those of a swing foot whose leg has a joint at a bound.

        Args:
            targets: The tick's targets (which feet swing).
            at_bound: Which joints (``robot.joint_names`` order) are at a bound in the
                solution with every foot hard; None when that QP was infeasible, and
                then the first swing foot's rows are softened whatever its leg.

        Returns a boolean mask over the foot rows, or None when every swing leg is clear
        (or when no foot stands, so that softening one would leave nothing hard).
        """
        if not self.gains.swing_foot_yields:
            return None
        feet = targets.feet
        swinging = [t.swinging for t in feet.values()]
        if not any(swinging) or all(swinging):
            return None
        for k, (side, swings) in enumerate(zip(feet, swinging, strict=True)):
            if swings and (at_bound is None or at_bound[self._leg_joints[side]].any()):
                mask = np.zeros(6 * len(feet), dtype=bool)
                mask[6 * k : 6 * k + 6] = True
                return mask
        return None

    def converge(
        self, targets: WholeBodyTargets, dt: float = CONTROL_DT, iterations: int = 400
    ) -> float:
        """Iterate :meth:`solve` on fixed targets (a static solve); return the CoM error [m]."""
        for _ in range(iterations):
            self.solve(targets, dt)
        self.update()
        return float(np.linalg.norm(targets.com_in_world - self.com()))
