"""Kinematic-inertial CoM estimation: joint encoders, IMU orientation and the support feet.

The controller must not read the simulator's CoM. :class:`KinematicInertialEstimator`
rebuilds the floating-base configuration each tick:

* joint angles from the encoders (:attr:`Measurement.joint_angles`);
* the waist orientation from the IMU (:attr:`Measurement.base_orientation_in_world`,
  wxyz; Pinocchio's ``q[3:7]`` is xyzw);
* the waist position such that the feet in contact (F/T hysteresis) sit where
  they were when they became loaded (each foot's *anchor*), averaged with the
  feet's shares of the vertical force. A foot in the air has its anchor follow
  its estimated position, so at touchdown it is anchored where it landed.

The CoM is Pinocchio's at that configuration; its velocity is a filtered finite
difference. The measured (F/T) ZMP of the same tick is kept with them
(:attr:`KinematicInertialEstimator.zmp_in_world`): with the CoM it gives the
cart-table acceleration, so the three are the estimated state the stop method
``online-estimated`` starts its criteria from. The estimate drifts as a real one
does (a slipping foot moves its anchor with it only through the other foot);
:attr:`KinematicInertialEstimator.error` holds the last difference to the truth
when the caller hands it in, for reports.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hrpstop.control.contact import ContactHysteresis
from hrpstop.errors import ConfigError
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.measurement import Measurement

__all__ = ["KinematicInertialEstimator"]


class KinematicInertialEstimator:
    """CoM position and velocity from encoders, IMU and the support feet.

    Args:
        robot: The robot.
        model: Its Pinocchio model.
        q0: Configuration the robot starts at (its feet on the floor where it stands).
        dt: Control period [s].
        velocity_filter: Low-pass factor of the finite-difference CoM velocity, (0, 1].
        data: Pinocchio data to compute in (e.g. the IK's, which it recomputes before
            each use; sharing it keeps controller snapshots cheap).
    """

    def __init__(
        self,
        robot: RobotDescription,
        model: pin.Model,
        q0: np.ndarray,
        dt: float,
        velocity_filter: float = 0.2,
        data: pin.Data | None = None,
    ) -> None:
        if not 0.0 < velocity_filter <= 1.0:
            raise ConfigError(f"velocity_filter={velocity_filter}; valid: (0, 1]")
        self.model = model
        self.data = model.createData() if data is None else data
        self.dt = dt
        self.alpha = velocity_filter
        self._joint_q = np.array(
            [model.joints[model.getJointId(n)].idx_q for n in robot.joint_names]
        )
        self._frames = [model.getFrameId(f.sole_site) for f in robot.feet]  # left, right
        weight = robot.mass * 9.81
        self.contact = ContactHysteresis(0.10 * weight, 0.03 * weight)
        self.contact.state[:] = True
        self.q = np.array(q0, dtype=float)
        pin.framesForwardKinematics(model, self.data, self.q)
        self.anchor = np.array([self.data.oMf[f].translation for f in self._frames])  # (2, 3)
        self.com = pin.centerOfMass(model, self.data, self.q).copy()
        self.com_velocity = np.zeros(3)
        self.zmp_in_world = np.full(2, np.nan)  # measured ZMP of the last update [m]; NaN: none
        self.error: np.ndarray | None = None  # estimate - truth (3,) [m], when given
        self.error_sq_sum = 0.0  # of the horizontal error [m²]
        self.error_count = 0
        self.max_error = 0.0  # horizontal [m]
        self._started = False

    def update(
        self,
        meas: Measurement,
        truth: np.ndarray | None = None,
        feet_targets: np.ndarray | None = None,
    ) -> np.ndarray:
        """Estimate the CoM (3,) [m] from ``meas``; ``truth`` only fills :attr:`error`.

        With ``feet_targets`` (2, 3) [m] (the planned sole positions, left then
        right), a foot in the air is anchored at its target rather than at its
        estimated position: the estimate is then relative to the footholds of the
        plan, and does not accumulate the kinematic error of each landing.
        """
        if meas.joint_angles is None or meas.base_orientation_in_world is None:
            raise ConfigError("the CoM estimator needs joint_angles and the IMU orientation")
        q = self.q
        w, x, y, z = np.asarray(meas.base_orientation_in_world, dtype=float).tolist()
        q[:7] = (0.0, 0.0, 0.0, x, y, z, w)  # the base at 0 for now; Pinocchio: xyzw
        q[self._joint_q] = meas.joint_angles
        # The joints' placements, then only the two soles' (the other frames are not used).
        pin.forwardKinematics(self.model, self.data, q)
        feet = np.array(
            [pin.updateFramePlacement(self.model, self.data, f).translation for f in self._frames]
        )  # base at 0
        fz = np.asarray(meas.normal_force, dtype=float)
        self.contact.update(fz)
        loaded = self.contact.state.tolist()
        if any(loaded):
            # Each loaded foot's share of the vertical force (a loaded foot's force is
            # above the contact's `off` >= 0, so it is not NaN).
            share = [max(f, 1e-6) if on else 0.0 for f, on in zip(fz.tolist(), loaded, strict=True)]
            total = share[0] + share[1]
            share = np.array([share[0] / total, share[1] / total])
            base = (share[:, None] * (self.anchor - feet)).sum(axis=0)
        else:  # airborne: keep the last base position
            base = self._base if self._started else np.zeros(3)
        for k in range(2):
            if not loaded[k]:
                self.anchor[k] = feet[k] + base if feet_targets is None else feet_targets[k]
        self._base = base
        q[:3] = base
        com = pin.centerOfMass(self.model, self.data, q).copy()
        if self._started:
            raw = (com - self.com) / self.dt
            self.com_velocity = self.alpha * raw + (1.0 - self.alpha) * self.com_velocity
        else:
            self.com_velocity = np.zeros(3)
        self.com = com
        self.zmp_in_world = np.array(meas.zmp_in_world[:2], dtype=float)
        self._started = True
        if truth is not None:
            self.error = com - np.asarray(truth, dtype=float)
            e = float(np.hypot(self.error[0], self.error[1]))
            self.error_sq_sum += e * e
            self.error_count += 1
            self.max_error = max(self.max_error, e)
        return com
