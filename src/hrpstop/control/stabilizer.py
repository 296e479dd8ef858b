r"""A switchable stabilizer for position-controlled walking (in the manner of HRP-2's).

The robot's joints are stiff position servos (kairo's legs: kp = 30000 N m/rad),
so the stabilizer acts through small offsets of the feet targets of the
whole-body IK, computed each tick from the measurement. Its loops (each one off
when its gain is 0; gains in :class:`StabilizerGains`, reasons in
``docs/balance.md``):

1. **DCM feedback** picks the desired ZMP
   :math:`p_d = p^{ref} + k_\xi (\xi_m - \xi^{ref})`, with the divergent
   component of motion :math:`\xi = c + \dot c / \omega`, clipped into the
   support region a margin inside the soles in contact.
2. **Wrench distribution** (closed form): each loaded foot's desired CoP is
   :math:`p_d` clipped into its sole with a margin; in double support the
   vertical-force split is the one that puts the combined CoP closest to
   :math:`p_d` on the segment between the two foot CoPs, each foot keeping at least
   ``min_share`` of the load (a preload, so that a foot that has just landed stays down).
3. **Foot force difference control** (double support) raises or lowers the feet
   against each other so that the measured split matches the wanted one.
4. **Foot CoP (damping) control** tilts each loaded sole so that its measured CoP
   moves toward its desired CoP. Written as Kajita's damping control
   :math:`\dot\theta = \Delta\tau / D - \theta / T_{leak}`, with
   :math:`D = k_p^{ankle} T_{cop}`: with a rigid foot the ankle servo's stiffness
   turns a sole tilt into ankle torque, so :math:`T_{cop}` is the loop's time
   constant (≥ 50 ms: with the 5 ms control period and the servo's own lag a
   faster loop cannot work; the earlier gains of 3-8 rad/(m s) were time
   constants of 2-6 ms, which is why the robot fell with them).
5. **Body-inclination control** (IMU): each loaded foot's sole tilt also
   integrates the waist's measured roll and pitch, weighted by the foot's share
   of the vertical force, so that the servo deflection that leans the whole robot
   over its support foot is taken out; with a leak.
6. **State feedback** (in :class:`~hrpstop.control.walking.WalkingController`)
   pulls the pattern generator's cart state toward the measured CoM position and
   (filtered) velocity by a fraction ``state_feedback`` per tick. A robot's
   default (:func:`stabilizer_gains_for`) scales it with the sole: the cart's
   lag behind a drifting CoM must fit in the sole's half-width.

Contact state comes from the F/T vertical forces with hysteresis
(:class:`~hrpstop.control.contact.ContactHysteresis`), not from the simulator's
contact list.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hrpstop.constants import GRAVITY
from hrpstop.control.contact import ContactHysteresis
from hrpstop.errors import ConfigError, check_positive
from hrpstop.robots.description import RobotDescription, SoleGeometry
from hrpstop.robots.measurement import Measurement

__all__ = [
    "FootCorrection",
    "Stabilizer",
    "StabilizerGains",
    "base_roll_pitch",
    "stabilizer_gains_for",
]

SIDES = ("left", "right")


@dataclass(frozen=True)
class StabilizerGains:
    """Gains of the stabilizer (a loop whose gain is 0 is off)."""

    dcm: float = 2.0  # k_ξ [1]: ZMP shift per DCM error (2: DCM error decays at rate ω)
    cop: float = 1.0  # [1] foot CoP (damping) control scale (1: time constant cop_time; 0: off)
    cop_time: float = 0.05  # [s] T_cop of the damping control (>= 0.05)
    cop_leak: float = 0.4  # [s] time constant back to a flat sole
    cop_margin: float = 0.02  # [m] desired CoPs this far inside the sole edges
    max_tilt: float = 0.1  # [rad]
    attitude: float = 0.0  # [1/s] body-inclination loop: sole tilt rate per waist tilt
    attitude_leak: float = 1.0  # [s]
    force: float = 2e-5  # [m] / ([N] [s]) foot height rate per force-split error
    force_leak: float = 0.3  # [s]
    # [s] time constant of the low-pass on the F/T vertical forces that the force-difference
    # loop compares (0: the raw forces). A landing's impact is a pulse of one control
    # period (435-1336 N on kairo and TALOS), not a force split to correct: read raw, the
    # loop lifted the landing foot by 0.12 mm in one tick and it bounced (docs/balance.md).
    force_filter: float = 0.02
    max_dz: float = 0.02  # [m]
    state_feedback: float = 0.01  # [1] per tick: blend of the measured CoM state into the cart's
    velocity_filter: float = 0.2  # [1] low-pass factor of the measured CoM velocity
    # [m] the cart's ZMP is kept this far inside the planned support polygon (None: not
    # limited). The state feedback pulls the cart toward the measured CoM, and the
    # preview control then asks for the ZMP that brings the cart back to the plan;
    # on a 6 cm sole that ZMP left the sole by 13 mm (docs/balance.md).
    cart_zmp_margin: float | None = 0.0
    contact_on: float = 0.10  # [1] of the weight: a foot is in contact above this force
    contact_off: float = 0.03  # [1] of the weight: ... and leaves contact below this one
    # [1] least vertical-force share of a foot in double contact: a foot that has just
    # landed keeps a preload instead of being lifted off by the force-difference loop
    # (TALOS 10 steps: margin 0 -> 5.2 mm, kairo unchanged; docs/balance.md).
    min_share: float = 0.05

    def __post_init__(self) -> None:
        for key in ("cop_leak", "max_tilt", "force", "force_leak", "max_dz", "attitude_leak",
                    "contact_on"):  # fmt: skip
            check_positive(key, getattr(self, key))
        if not 0.0 <= self.state_feedback <= 1.0:
            raise ConfigError(f"state_feedback={self.state_feedback}; valid: [0, 1]")
        if not 0.0 < self.velocity_filter <= 1.0:
            raise ConfigError(f"velocity_filter={self.velocity_filter}; valid: (0, 1]")
        for key in ("cop", "dcm", "attitude", "cop_margin", "force_filter"):
            if not getattr(self, key) >= 0:
                raise ConfigError(f"{key}={getattr(self, key)} must be >= 0")
        if self.cart_zmp_margin is not None and not self.cart_zmp_margin >= 0:
            raise ConfigError(
                f"cart_zmp_margin={self.cart_zmp_margin} must be >= 0 [m], or None (no limit)"
            )
        if self.cop_time < 0.05:
            raise ConfigError(
                f"cop_time={self.cop_time} s: the CoP loop needs a time constant of at "
                "least 0.05 s (ten control periods)"
            )
        if not 0.0 <= self.min_share < 0.5:
            raise ConfigError(f"min_share={self.min_share}; valid: [0, 0.5)")
        if not 0.0 <= self.contact_off < self.contact_on:
            raise ConfigError(f"contact_off={self.contact_off} must be in [0, contact_on)")


@dataclass(frozen=True)
class FootCorrection:
    """Offsets added to one foot's target."""

    dz: float = 0.0  # [m]
    roll: float = 0.0  # [rad]
    pitch: float = 0.0  # [rad]


def base_roll_pitch(quat_wxyz: np.ndarray) -> np.ndarray:
    """Roll and pitch (world x, y axes, small-angle rotation vector) of the waist [rad].

    The horizontal part of the rotation that takes the world z axis onto the
    waist's z axis: (roll, pitch) > 0 when the waist leans toward -y / +x.
    """
    w, x, y, z = np.asarray(quat_wxyz, dtype=float).tolist()
    # Waist z axis in the world (third column of the rotation matrix).
    zx = 2.0 * (x * z + w * y)
    zy = 2.0 * (y * z - w * x)
    zz = 1.0 - 2.0 * (x * x + y * y)
    return np.array([math.atan2(-zy, zz), math.atan2(zx, zz)])


def stabilizer_gains_for(robot: RobotDescription) -> StabilizerGains:
    """The stabilizer's gains for ``robot``: the defaults scaled to its sole, then its file's.

    ``state_feedback`` is kairo's (0.01 per tick, a time constant of 0.5 s) divided
    by :attr:`~hrpstop.robots.description.RobotDescription.sole_scale`. The cart
    lags a CoM that drifts from the plan by the drift rate times that time
    constant, and the lag has to fit in the sole: a sole of half kairo's
    half-width gets half the time constant. kairo keeps 0.01, TALOS gets 0.0115,
    Unitree G1's 6 cm sole 0.023 (with kairo's 0.01 the cart drifted 10 mm from
    G1's CoM over a stop step and the ZMP sat on the sole's outer edge for
    0.9 s; models/g1/NOTES.md). A robot file's ``[walking.stabilizer]`` wins.
    """
    scaled = {"state_feedback": StabilizerGains().state_feedback / robot.sole_scale}
    return StabilizerGains(**{**scaled, **dict(robot.stabilizer_defaults)})


class Stabilizer:
    """State and update of the stabilizer.

    Args:
        sole: Sole geometry (for clipping desired CoPs into the sole).
        omega: LIPM natural frequency sqrt(g / z_c) [1/s].
        mass: Robot mass [kg].
        dt: Control period [s].
        gains: Gains.
        ankle_stiffness: Position-servo stiffness of the ankle pitch and roll joints
            [N m] / [rad] (the damping control's D = stiffness · cop_time).
    """

    def __init__(
        self,
        sole: SoleGeometry,
        omega: float,
        mass: float,
        dt: float,
        gains: StabilizerGains | None = None,
        ankle_stiffness: float = 30000.0,
    ) -> None:
        check_positive("ankle_stiffness", ankle_stiffness)
        self.sole = sole
        self.omega = omega
        self.weight = mass * GRAVITY
        self.dt = dt
        self.gains = StabilizerGains() if gains is None else gains
        self.ankle_stiffness = ankle_stiffness
        self.tilt = {"left": np.zeros(2), "right": np.zeros(2)}  # (roll, pitch) [rad]
        self.dz = 0.0  # z_left - z_right offset [m]
        self._last_com: tuple[float, float] | None = None  # (x, y) [m]
        self.com_velocity = np.zeros(2)  # filtered measured CoM velocity [m/s]
        self.desired_zmp = np.zeros(2)
        self.dcm_zmp = (0.0, 0.0)  # the DCM feedback's ZMP before the soles bound it [m]
        self.loaded = {"left": True, "right": True}  # the feet the distribution loaded
        # The force-difference loop's low-passed vertical forces (left - right, sum) [N].
        self._force_diff, self._force_total = 0.0, self.weight
        self.desired_share = {"left": 0.5, "right": 0.5}  # [1] of the vertical force, per foot
        self.desired_cop = {s: np.full(2, np.nan) for s in SIDES}  # world [m]
        g = self.gains
        self.contact = ContactHysteresis(g.contact_on * self.weight, g.contact_off * self.weight)
        self.contact.state[:] = True  # the robot starts standing on both feet

    def _sole_box(self, margin: float) -> tuple[float, float, float]:
        """The sole's box ``margin`` inside its edges: back and front x, half-width [m]."""
        back, front = -self.sole.ankle_to_heel + margin, self.sole.ankle_to_toe - margin
        return back, front, 0.5 * self.sole.width - margin

    def distribute(
        self, p_x: float, p_y: float, feet_xy_yaw: dict[str, np.ndarray], loaded: dict[str, bool]
    ) -> tuple[dict[str, float], dict[str, np.ndarray], np.ndarray, dict[str, np.ndarray]]:
        """The wrench distribution of a desired ZMP (p_x, p_y) [m] over the loaded feet.

        Each foot's CoP is the ZMP clipped into its sole ``cop_margin`` inside the edges;
        in double support the vertical-force split puts the combined CoP closest to the
        ZMP on the segment between them, each foot keeping at least ``min_share``.

        Returns:
            Each foot's share of the vertical force, its CoP (world) [m], the combined
            CoP [m], and each foot's world-to-sole rotation (2-D).
        """
        g = self.gains
        both = loaded["left"] and loaded["right"]
        back, front, half = self._sole_box(g.cop_margin)
        rot_t, cops = {}, {}
        for side in SIDES:
            x, y, yaw = np.asarray(feet_xy_yaw[side], dtype=float).tolist()
            c, s_ = math.cos(yaw), math.sin(yaw)
            rot_t[side] = np.array([[c, s_], [-s_, c]])  # world -> sole (2-D)
            local_x, local_y = (rot_t[side] @ np.array([p_x - x, p_y - y])).tolist()
            local = np.array([min(max(local_x, back), front), min(max(local_y, -half), half)])
            cops[side] = np.array([x, y]) + rot_t[side].T @ local
        if both:
            seg = cops["right"] - cops["left"]
            alpha = float(
                np.dot(np.array([p_x, p_y]) - cops["left"], seg) / max(np.dot(seg, seg), 1e-9)
            )  # share of the right foot
            alpha = min(max(alpha, 0.0), 1.0)
            alpha = min(max(alpha, g.min_share), 1.0 - g.min_share)
            (left_x, left_y), (seg_x, seg_y) = cops["left"].tolist(), seg.tolist()
            p_d = np.array([left_x + alpha * seg_x, left_y + alpha * seg_y])
        else:
            alpha = 0.0 if loaded["left"] else 1.0
            support = "left" if loaded["left"] else "right"
            p_d = cops[support] if (loaded["left"] or loaded["right"]) else np.array([p_x, p_y])
        return {"left": 1.0 - alpha, "right": alpha}, cops, p_d, rot_t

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
        # The 2-D vectors are Python floats (a numpy call on two numbers costs more than
        # the arithmetic), except in the matrix and dot products: numpy's BLAS may fuse
        # their multiply-adds, so they stay numpy's, whose results these are.
        g = self.gains
        dt, omega = self.dt, self.omega
        com_x, com_y = _xy(meas.com_in_world)
        if self._last_com is None:
            vel_x, vel_y = 0.0, 0.0
        else:
            a = g.velocity_filter
            last_x, last_y = self._last_com
            vel_x, vel_y = self.com_velocity.tolist()
            vel_x = a * ((com_x - last_x) / dt) + (1 - a) * vel_x
            vel_y = a * ((com_y - last_y) / dt) + (1 - a) * vel_y
        self._last_com = (com_x, com_y)
        self.com_velocity = np.array([vel_x, vel_y])
        fz = np.asarray(meas.normal_force, dtype=float)
        self.contact.update(fz)
        fz = fz.tolist()
        in_contact = dict(zip(SIDES, self.contact.state.tolist(), strict=True))
        loaded = {s: in_contact[s] and not swinging[s] for s in SIDES}
        both = loaded["left"] and loaded["right"]
        # 1. DCM feedback.
        ref_x, ref_y = _xy(com_ref)
        ref_vx, ref_vy = _xy(com_vel_ref)
        zmp_x, zmp_y = _xy(zmp_ref)
        p_x = zmp_x + g.dcm * ((com_x + vel_x / omega) - (ref_x + ref_vx / omega))
        p_y = zmp_y + g.dcm * ((com_y + vel_y / omega) - (ref_y + ref_vy / omega))
        # 2. Wrench distribution: each loaded foot's desired CoP inside its sole, and the
        # vertical-force split that brings the combined CoP closest to p_d.
        share, cops, p_d, rot_t = self.distribute(p_x, p_y, feet_xy_yaw, loaded)
        self.desired_zmp = p_d
        self.dcm_zmp = (p_x, p_y)  # before the soles bound it (the hip strategy's input)
        self.loaded = loaded
        # The desired vertical-force share of each foot (none when nothing is loaded).
        any_loaded = loaded["left"] or loaded["right"]
        self.desired_share = share if any_loaded else {s: 0.0 for s in SIDES}
        # 3. Foot force difference control, on the low-passed forces.
        if g.force_filter > 0:
            a = dt / (g.force_filter + dt)
            self._force_diff += a * ((fz[0] - fz[1]) - self._force_diff)
            self._force_total += a * ((fz[0] + fz[1]) - self._force_total)
        else:
            self._force_diff, self._force_total = fz[0] - fz[1], fz[0] + fz[1]
        if both:
            diff_des = self._force_total * (share["left"] - share["right"])  # f_l - f_r wanted
            self.dz += dt * (-g.force * (diff_des - self._force_diff) - self.dz / g.force_leak)
        else:
            self.dz -= dt * self.dz / g.force_leak
        self.dz = min(max(float(self.dz), -g.max_dz), g.max_dz)
        # 5. Body inclination from the IMU (world axes).
        if g.attitude > 0:
            quat = meas.base_orientation_in_world
            lean = np.zeros(2) if quat is None else base_roll_pitch(quat)
            fz_total = max(sum(fz[i] for i, s in enumerate(SIDES) if loaded[s]), 1e-9)
        cop_gain = g.cop / (self.ankle_stiffness * g.cop_time)  # [rad/s] / [N m]
        out = {}
        for i, side in enumerate(SIDES):
            rate_x, rate_y = 0.0, 0.0  # sole tilt rate (roll, pitch) [rad/s]
            leak = g.cop_leak
            if loaded[side]:
                self.desired_cop[side] = cops[side]
                # 4. Damping control: CoP toward the toe (err_x > 0) -> toe up (pitch < 0);
                # toward the left edge (err_y > 0) -> left edge up (roll > 0).
                cop_meas = meas.foot_zmp_in_world[i]
                finite = math.isfinite(cop_meas[0]) and math.isfinite(cop_meas[1])
                if g.cop > 0 and finite and fz[i] > 0:
                    err_x, err_y = (rot_t[side] @ (cop_meas - cops[side])).tolist()
                    rate_x += cop_gain * (fz[i] * err_y)  # fz · err: torque error [N m]
                    rate_y += cop_gain * -(fz[i] * err_x)
                # 5. The waist leans forward (pitch > 0): pitch the sole target forward
                # too, which rotates the real body back about the flat foot.
                if g.attitude > 0:
                    gain = g.attitude * (fz[i] / fz_total)  # weighted by the foot's share
                    lean_x, lean_y = (rot_t[side] @ lean).tolist()
                    rate_x += gain * lean_x
                    rate_y += gain * lean_y
                    leak = min(leak, g.attitude_leak)
            else:
                self.desired_cop[side] = np.array([np.nan, np.nan])
                leak = min(leak, g.attitude_leak, 0.05)  # an unloaded foot goes flat quickly
            tilt = self.tilt[side]
            roll, pitch = tilt.tolist()
            roll = min(max(roll + dt * (rate_x - roll / leak), -g.max_tilt), g.max_tilt)
            pitch = min(max(pitch + dt * (rate_y - pitch / leak), -g.max_tilt), g.max_tilt)
            tilt[0], tilt[1] = roll, pitch
            dz = 0.5 * self.dz if side == "left" else -0.5 * self.dz
            out[side] = FootCorrection(dz=dz, roll=roll, pitch=pitch)
        return out


def _xy(v: np.ndarray) -> tuple[float, float]:
    """The first two components of ``v`` as Python floats."""
    return float(v[0]), float(v[1])
