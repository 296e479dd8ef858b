r"""A switchable stabilizer for position-controlled walking (in the manner of HRP-2's).

Open-loop tracking leaves the measured ZMP to whatever the contacts make of the
joint references: with both feet down the force split is set by tiny joint
errors, so at lift-off the load jumps and the robot rocks on its soles. The
stabilizer closes three loops on the measured state, each tick:

1. **DCM feedback** picks the desired ZMP
   :math:`p_d = p^{ref} + k_\xi (\xi_m - \xi^{ref})`, with the divergent
   component of motion :math:`\xi = c + \dot c / \omega` (measured CoM and its
   finite-difference velocity; the simulator's CoM stands in for an estimator).
2. **Foot force difference control** (double support) raises or lowers the feet
   against each other so that the measured split of the vertical force matches
   the split implied by where :math:`p_d` lies between the feet.
3. **Ankle damping control** (each loaded foot) tilts the sole about its x and
   y axes so that the foot's measured CoP moves toward its desired CoP
   (:math:`p_d` clipped into the sole in single support, the sole centre below the
   ankle in double support), with a leak back to flat. **Off by default**
   (``cop = 0``): on kairo, with the stiff position servos and no joint compliance
   to absorb it, a tilt of the sole target rotates the whole body about the
   ankle and made the robot fall within 4 steps for either sign of the gain
   (measured with ``cop`` = ±3, ±6, ±8 rad/(m s), with and without DCM feedback).
   Only loop 2 (with the split taken from loop 1) is active by default.

4. **State feedback** pulls the pattern generator's cart state toward the
   measured CoM position and (filtered) velocity by a fraction ``state_feedback``
   per tick (its previous state moves with it, so only eq. (1)'s error terms
   react). The preview controller then replans the CoM from where the robot
   really is. With 0.01 kairo survives 20 N s forward and 15 N s lateral waist
   pushes in single support that topple it without (it falls at 10 N s); with
   0.05 the loop is unstable.

The corrections of loops 2-3 are offsets on the feet targets of the whole-body IK.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hrpstop.constants import GRAVITY
from hrpstop.errors import ConfigError, check_positive
from hrpstop.robots.description import SoleGeometry
from hrpstop.robots.measurement import Measurement

__all__ = ["FootCorrection", "Stabilizer", "StabilizerGains"]


@dataclass(frozen=True)
class StabilizerGains:
    """Gains of the stabilizer."""

    dcm: float = 0.0  # k_ξ [1]: ZMP shift per DCM error (0: the split follows the reference)
    cop: float = 0.0  # [rad] / ([m] [s]) ankle tilt rate per CoP error at full load (off)
    cop_leak: float = 0.4  # [s] time constant back to a flat sole
    max_tilt: float = 0.1  # [rad]
    force: float = 2e-5  # [m] / ([N] [s]) foot height rate per force-split error
    force_leak: float = 0.3  # [s]
    max_dz: float = 0.02  # [m]
    state_feedback: float = 0.01  # [1] per tick: blend of the measured CoM state into the cart's
    velocity_filter: float = 0.2  # [1] low-pass factor of the measured CoM velocity

    def __post_init__(self) -> None:
        for key in ("cop_leak", "max_tilt", "force", "force_leak", "max_dz"):
            check_positive(key, getattr(self, key))
        if not 0.0 <= self.state_feedback <= 1.0:
            raise ConfigError(f"state_feedback={self.state_feedback}; valid: [0, 1]")
        if not 0.0 < self.velocity_filter <= 1.0:
            raise ConfigError(f"velocity_filter={self.velocity_filter}; valid: (0, 1]")
        if not self.cop >= 0:
            raise ConfigError(f"cop={self.cop} must be >= 0")


@dataclass(frozen=True)
class FootCorrection:
    """Offsets added to one foot's target."""

    dz: float = 0.0  # [m]
    roll: float = 0.0  # [rad]
    pitch: float = 0.0  # [rad]


class Stabilizer:
    """State and update of the stabilizer.

    Args:
        sole: Sole geometry (for clipping desired CoPs into the sole).
        omega: LIPM natural frequency sqrt(g / z_c) [1/s].
        mass: Robot mass [kg].
        dt: Control period [s].
        gains: Gains.
    """

    def __init__(
        self,
        sole: SoleGeometry,
        omega: float,
        mass: float,
        dt: float,
        gains: StabilizerGains | None = None,
    ) -> None:
        self.sole = sole
        self.omega = omega
        self.weight = mass * GRAVITY
        self.dt = dt
        self.gains = StabilizerGains() if gains is None else gains
        self.tilt = {"left": np.zeros(2), "right": np.zeros(2)}  # (roll, pitch) [rad]
        self.dz = 0.0  # z_left - z_right offset [m]
        self._last_com: np.ndarray | None = None
        self.com_velocity = np.zeros(2)  # filtered measured CoM velocity [m/s]
        self.desired_zmp = np.zeros(2)

    def _clip_into_sole(self, point_in_sole: np.ndarray, margin: float = 0.01) -> np.ndarray:
        back, front = -self.sole.ankle_to_heel + margin, self.sole.ankle_to_toe - margin
        half = 0.5 * self.sole.width - margin
        return np.array(
            [np.clip(point_in_sole[0], back, front), np.clip(point_in_sole[1], -half, half)]
        )

    def update(
        self,
        meas: Measurement,
        zmp_ref: np.ndarray,
        com_ref: np.ndarray,
        com_vel_ref: np.ndarray,
        feet_xy_yaw: dict[str, np.ndarray],
        swinging: dict[str, bool],
    ) -> dict[str, FootCorrection]:
        """One stabilizer tick from the latest measurement.

        Args:
            meas: Measurement after the last physics step.
            zmp_ref: Reference ZMP (x, y) [m].
            com_ref: Reference CoM (x, y) [m].
            com_vel_ref: Reference CoM velocity (x, y) [m/s].
            feet_xy_yaw: Each foot's target (x, y, yaw).
            swinging: Whether each foot is in its swing.
        """
        g = self.gains
        com = meas.com_in_world[:2]
        raw = np.zeros(2) if self._last_com is None else (com - self._last_com) / self.dt
        self._last_com = com.copy()
        a = g.velocity_filter
        self.com_velocity = raw if self._last_com is None else a * raw + (1 - a) * self.com_velocity
        vel = self.com_velocity
        dcm_err = (com + vel / self.omega) - (com_ref + com_vel_ref / self.omega)
        p_d = zmp_ref + g.dcm * dcm_err
        self.desired_zmp = p_d
        loaded = {
            s: bool(meas.in_contact[i]) and not swinging[s] for i, s in enumerate(("left", "right"))
        }
        fz = {s: float(meas.normal_force[i]) for i, s in enumerate(("left", "right"))}
        both = loaded["left"] and loaded["right"]
        # Force difference control.
        if both:
            a, b = feet_xy_yaw["left"][:2], feet_xy_yaw["right"][:2]
            seg = b - a
            alpha = float(np.clip(np.dot(p_d - a, seg) / max(np.dot(seg, seg), 1e-9), 0.0, 1.0))
            total = fz["left"] + fz["right"]
            diff_des = total * ((1.0 - alpha) - alpha)  # f_left - f_right wanted
            diff_meas = fz["left"] - fz["right"]
            self.dz += self.dt * (-g.force * (diff_des - diff_meas) - self.dz / g.force_leak)
        else:
            self.dz -= self.dt * self.dz / g.force_leak
        self.dz = float(np.clip(self.dz, -g.max_dz, g.max_dz))
        # Ankle damping control.
        out = {}
        for i, side in enumerate(("left", "right")):
            tilt = self.tilt[side]
            if loaded[side] and np.all(np.isfinite(meas.foot_zmp_in_world[i])) and fz[side] > 20.0:
                x, y, yaw = feet_xy_yaw[side]
                c, s_ = np.cos(yaw), np.sin(yaw)
                rot_t = np.array([[c, s_], [-s_, c]])
                cop = rot_t @ (meas.foot_zmp_in_world[i] - [x, y])
                want = np.zeros(2) if both else self._clip_into_sole(rot_t @ (p_d - [x, y]))
                err = cop - want
                load = fz[side] / self.weight
                # CoP toward the toe (err_x > 0): toe up (pitch < 0); toward the left
                # edge (err_y > 0): left edge up (roll > 0).
                rate = g.cop * load * np.array([err[1], -err[0]])
            else:
                rate = np.zeros(2)
            tilt += self.dt * (rate - tilt / g.cop_leak)
            np.clip(tilt, -g.max_tilt, g.max_tilt, out=tilt)
            dz = 0.5 * self.dz if side == "left" else -0.5 * self.dz
            out[side] = FootCorrection(dz=dz, roll=float(tilt[0]), pitch=float(tilt[1]))
        return out
