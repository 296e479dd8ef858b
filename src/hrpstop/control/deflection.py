r"""Servo-deflection compensation: joint references that account for the load.

A position servo holds a joint torque :math:`\tau` only with an error
:math:`\tau / k_p`. Under the robot's weight kairo's leg servos (30000 N m/rad)
deflect by a few mrad each; summed along the support leg the waist leans back
about 8 mrad and sags in single support, so the swing foot, carried by the
leaning body, lands toe-up and early. The compensation adds the expected
deflection to each joint reference,

.. math:: q^{ref} = q^{IK} + \tau / k_p, \qquad
          \tau = g(q) - \sum_i J_i(q)^\top w_i,

with :math:`g` the generalized gravity of the IK's model at its configuration
and :math:`w_i` the wrench of the ground on foot :math:`i` about its sole frame,
world axes: a vertical force at a CoP (low-pass filtered), and the horizontal
force that the reference CoM acceleration needs, shared as the vertical force is.
Only the actuated joints' rows are used. The controller
(``WalkingConfig.deflection``) hands :meth:`DeflectionCompensation.observe`
either the F/T-measured forces and CoPs (``"measured"``) or the stabilizer's
desired split of the weight and its desired CoPs (``"planned"``, a feed-forward:
the load of the next tick, before it arrives).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from hrpstop.errors import check_positive

__all__ = ["DeflectionCompensation", "DeflectionParams", "measured_loads", "planned_loads"]


@dataclass(frozen=True)
class DeflectionParams:
    """Parameters of the servo-deflection compensation."""

    gain: float = 1.0  # [1] fraction of the expected deflection added
    force_filter: float = 0.02  # [s] low-pass time constant of the measured feet forces
    max_offset: float = 0.03  # [rad] per joint

    def __post_init__(self) -> None:
        for key in ("gain", "force_filter", "max_offset"):
            check_positive(key, getattr(self, key))


class DeflectionCompensation:
    """Per-tick joint-reference offsets from the expected joint torques.

    Args:
        model: Pinocchio model of the robot (the IK's).
        joint_v: Velocity index of each actuated joint, in ``robot.joint_names`` order.
        stiffness: Servo kp of each actuated joint [N m] / [rad].
        sole_frames: Pinocchio frame id of each sole, left then right.
        dt: Control period [s].
        params: Parameters.
        data: Pinocchio data to compute in (e.g. the IK's, which it recomputes anyway).
    """

    def __init__(
        self,
        model: pin.Model,
        joint_v: np.ndarray,
        stiffness: np.ndarray,
        sole_frames: tuple[int, int],
        dt: float,
        params: DeflectionParams | None = None,
        data: pin.Data | None = None,
    ) -> None:
        self.model = model
        self.data = model.createData() if data is None else data  # scratch, recomputed
        self.joint_v = np.asarray(joint_v)
        self.stiffness = np.asarray(stiffness, dtype=float)
        self.sole_frames = sole_frames
        self.dt = dt
        self.params = DeflectionParams() if params is None else params
        self.mass = float(sum(inertia.mass for inertia in model.inertias))
        self.force = None  # (2, 3) filtered ground force per foot, world [N]
        self.cop = np.zeros((2, 2))  # filtered CoP per foot, world [m]

    @classmethod
    def for_robot(
        cls, robot: Any, model: pin.Model, dt: float, data: pin.Data | None = None
    ) -> DeflectionCompensation:
        """The compensation of ``robot``'s servos (its kp) at its soles."""
        kp = np.array([g.kp for g in robot.servo_gains])
        joint_v = np.array([model.joints[model.getJointId(n)].idx_v for n in robot.joint_names])
        frames = tuple(model.getFrameId(f.sole_site) for f in robot.feet)
        return cls(model, joint_v, kp, frames, dt, data=data)

    def observe(
        self, normal_force: np.ndarray, foot_cop: np.ndarray, com_acc_xy: np.ndarray
    ) -> None:
        """Filter this tick's measured vertical forces (2,) [N] and foot CoPs (2, 2) [m]."""
        fz = [_finite_nonnegative(f) for f in np.asarray(normal_force, dtype=float).tolist()]
        total = max(fz[0] + fz[1], 1e-9)
        acc_x, acc_y = (self.mass * np.asarray(com_acc_xy)).tolist()  # per unit share [N]
        force = np.array([[f / total * acc_x, f / total * acc_y, f] for f in fz])
        a = min(1.0, self.dt / self.params.force_filter)
        if self.force is None:
            self.force = force
        else:
            self.force = (1 - a) * self.force + a * force
        for k in range(2):
            cop = foot_cop[k]
            if fz[k] > 0 and math.isfinite(cop[0]) and math.isfinite(cop[1]):
                self.cop[k] = (1 - a) * self.cop[k] + a * np.asarray(cop)

    def offsets(self, q: np.ndarray) -> np.ndarray:
        """Joint-reference offsets [rad] at configuration ``q``, actuated joints' order."""
        if self.force is None:
            return np.zeros(self.joint_v.size)
        model, data = self.model, self.data
        tau = pin.computeGeneralizedGravity(model, data, q).copy()
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for k, frame in enumerate(self.sole_frames):
            f = self.force[k]
            if f[2] <= 0:
                continue
            origin = data.oMf[frame].translation
            arm = np.array([self.cop[k][0] - origin[0], self.cop[k][1] - origin[1], 0.0])
            wrench = np.concatenate([f, np.cross(arm, f)])
            jac = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
            tau -= jac.T @ wrench
        p = self.params
        off = p.gain * tau[self.joint_v] / self.stiffness
        return np.clip(off, -p.max_offset, p.max_offset)


def _finite_nonnegative(f: float) -> float:
    """``f`` [N] as ``np.clip(np.nan_to_num(f), 0.0, None)`` gives it, on a float.

    NaN and f <= 0 give 0.0 (never -0.0), +inf the largest float.
    """
    return min(f, sys.float_info.max) if f > 0.0 else 0.0


def measured_loads(meas: Any, weight: float) -> tuple[np.ndarray, np.ndarray]:
    """The F/T-measured vertical forces (2,) [N] and CoPs (2, 2) [m] (``"measured"``).

    A foot under 5 % of the ``weight`` [N] is taken as unloaded: a swinging foot's
    sensor reads its own inertia.
    """
    fz = np.asarray(meas.normal_force, dtype=float).tolist()
    return np.array([f if f > 0.05 * weight else 0.0 for f in fz]), meas.foot_zmp_in_world


def planned_loads(stabilizer: Any, weight: float) -> tuple[np.ndarray, np.ndarray]:
    """The loads the stabilizer wants for the next tick (``"planned"``).

    Each foot carries the ``weight`` [N] times its desired share, at its desired CoP.
    A feed-forward: the servos get the deflection as the load arrives, where the
    measured loads come one filter lag after it.
    """
    sides = ("left", "right")
    fz = np.array([weight * stabilizer.desired_share[s] for s in sides])
    cops = np.array([stabilizer.desired_cop[s] for s in sides])
    cops[~np.isfinite(cops)] = 0.0  # an unloaded foot's CoP is not used
    return fz, cops


def observe_tick_loads(
    compensation: DeflectionCompensation,
    mode: str,
    stabilizer: Any,
    meas: Any,
    weight: float,
    pattern: Any,
    omega: float,
) -> None:
    """Hand ``compensation`` one tick's loads: the stabilizer's ("planned") or the F/T sensors'.

    Args:
        compensation: The compensation to feed.
        mode: ``"planned"`` or ``"measured"`` (``WalkingConfig.deflection_mode``).
        stabilizer: The stabilizer (its force split and CoPs, for "planned").
        meas: The tick's measurement (its F/T loads, for "measured").
        weight: The robot's weight [N].
        pattern: The tick's pattern sample (its CoM and ZMP give the CoM acceleration).
        omega: LIPM natural frequency [1/s].
    """
    if mode == "planned":
        fz, cops = planned_loads(stabilizer, weight)
    else:
        fz, cops = measured_loads(meas, weight)
    acc = omega**2 * (pattern.com_in_world - pattern.zmp_in_world)
    compensation.observe(fz, cops, acc)
