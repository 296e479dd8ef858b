"""The whole-body IK's previous solver, kept for comparison (``IkGains(solver="pinv")``).

Two priority levels by damped pseudo-inverses (the feet, then the CoM, the waist, L
when selected and the upper-body posture in the feet's null space), the joint velocity
limits by scaling the whole step down, and the position limits by clipping after
integration (which can break the foot constraint; the residual says by how much).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from hrpstop.control.ik_interface import IkResult, WholeBodyTargets

if TYPE_CHECKING:
    from hrpstop.control.wholebody import WholeBodyIK

__all__ = ["solve_pinv"]


def _damped_pinv(jac: np.ndarray, damping: float) -> np.ndarray:
    """J^T (J J^T + λ I)^-1."""
    jjt = jac @ jac.T
    jjt[np.diag_indices_from(jjt)] += damping
    return np.linalg.solve(jjt, jac).T


def solve_pinv(ik: WholeBodyIK, targets: WholeBodyTargets, dt: float) -> IkResult:
    """One tick of ``ik`` by the previous solver: ``ik.q`` integrated over ``dt``."""
    g = ik.gains
    ik.update()
    nv = ik.model.nv
    j1, b1 = ik._feet_task(targets)
    j1_pinv = _damped_pinv(j1, 1e-8)
    v1 = j1_pinv @ b1
    n1 = np.eye(nv) - j1_pinv @ j1
    rows, rhs = [], []
    com_err = targets.com_in_world - ik.com()
    rows.append(ik.com_jacobian())
    rhs.append(targets.com_velocity_in_world + g.com * com_err)
    j_base, b_base = ik._waist_task(targets)
    rows.append(g.waist_weight * j_base)
    rhs.append(g.waist_weight * b_base)
    w_l = g.selection_weights[3:]
    if w_l.any():
        l_ref = (
            np.zeros(3)
            if targets.angular_momentum_in_world is None
            else np.asarray(targets.angular_momentum_in_world, float)
        )
        rows.append(w_l[:, None] * ik.data.Ag[3:] / ik.mass)
        rhs.append(w_l * l_ref / ik.mass)
    if ik._upper.size:
        q_err = ik._half_sitting_upper - ik.q[ik._joint_q[ik._upper]]
        rows.append(ik._posture_rows)
        rhs.append(ik._posture_w * g.posture * q_err)
    j2 = np.vstack(rows)
    b2 = np.concatenate(rhs)
    j2n = j2 @ n1
    v = v1 + n1 @ (_damped_pinv(j2n, 1e-8) @ (b2 - j2 @ v1))
    joint_v = v[ik._joint_v]
    ratios = np.abs(joint_v) / ik._vel_limit
    worst = float(ratios.max())
    scale = 1.0 if worst <= 1.0 else 1.0 / worst
    limited = [ik.robot.joint_names[i] for i in np.nonzero(ratios > 1.0)[0]]
    v = v * scale
    q_next = pin.integrate(ik.model, ik.q, v * dt)
    joints = q_next[ik._joint_q]
    clipped = np.clip(joints, ik._q_low, ik._q_high)
    limited += [
        ik.robot.joint_names[i]
        for i in np.nonzero(clipped != joints)[0]
        if ik.robot.joint_names[i] not in limited
    ]
    q_next[ik._joint_q] = clipped
    # The velocity actually realised (scaled and clipped) against the foot task.
    v_real = pin.difference(ik.model, ik.q, q_next) / dt
    residual = ik._foot_residual(j1, b1, v_real, dt)
    ik.q = q_next
    return IkResult(
        q_next.copy(),
        v,
        clipped.copy(),
        v[ik._joint_v].copy(),
        scale,
        tuple(limited),
        residual,
    )
