r"""Landing with the measured waist attitude taken into account.

The IK holds the waist upright in its own model, but the real robot leans over
its support foot by the servo deflections under load (a few mrad on kairo). A
swing foot carried by the leaning body is tilted and lowered with it: it lands
on an edge (heel or outer edge first) and early. :class:`LandingCompensation`
rotates the swing foot's target about the support sole by the opposite of the
measured lean, so that in the real world it lands flat and where planned:

.. math:: p' = o + R(-\delta)(p - o), \qquad R'_{foot} = R(-\delta) R_{foot}

with :math:`o` the support sole's origin and :math:`\delta` the waist's measured
roll and pitch (low-pass filtered). The correction fades in over the first part
of the swing (the foot leaves the floor flat) and, after the landing, fades out
with a time constant as the leg takes the load.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hrpstop.errors import ConfigError, check_positive
from hrpstop.pattern.gait import other_foot

__all__ = ["LandingCompensation", "LandingParams", "TouchdownParams", "TouchdownTiming"]


@dataclass(frozen=True)
class LandingParams:
    """Parameters of the swing-foot attitude compensation."""

    lean_filter: float = 0.02  # [s] low-pass time constant of the measured lean
    fade_in: float = 0.25  # [1] part of the swing over which the correction fades in
    fade_out: float = 0.1  # [s] time constant of its decay after the landing
    gain: float = 1.0  # [1] fraction of the lean compensated

    def __post_init__(self) -> None:
        for key in ("lean_filter", "fade_in", "fade_out", "gain"):
            check_positive(key, getattr(self, key))


def _rotation(rx: float, ry: float) -> np.ndarray:
    r"""Rotation of small-angle rotation vector (rx, ry, 0) (Rodrigues).

    :math:`R = I + \sin\theta\,[k]_\times + (1 - \cos\theta)\,[k]_\times^2`, the
    elementwise terms on floats and the square as NumPy's matrix product.
    """
    angle = math.hypot(rx, ry)
    if angle < 1e-12:
        return np.eye(3)
    k0, k1, k2 = rx / angle, ry / angle, 0.0 / angle
    sin, vers = math.sin(angle), 1 - math.cos(angle)
    kx = np.array([[0.0, -k2, k1], [k2, 0.0, -k0], [-k1, k0, 0.0]])
    vers_kx = np.array(
        [[vers * 0.0, vers * -k2, vers * k1], [vers * k2, vers * 0.0, vers * -k0],
         [vers * -k1, vers * k0, vers * 0.0]]
    )  # fmt: skip
    first = np.array(
        [[1.0 + sin * 0.0, 0.0 + sin * -k2, 0.0 + sin * k1],
         [0.0 + sin * k2, 1.0 + sin * 0.0, 0.0 + sin * -k0],
         [0.0 + sin * -k1, 0.0 + sin * k0, 1.0 + sin * 0.0]]
    )  # fmt: skip
    return first + vers_kx @ kx


class LandingCompensation:
    """Per-foot swing compensation of the measured waist lean.

    Args:
        dt: Control period [s].
        params: Parameters.
    """

    def __init__(self, dt: float, params: LandingParams | None = None) -> None:
        self.dt = dt
        self.params = LandingParams() if params is None else params
        self.lean = np.zeros(2)  # filtered (roll, pitch) of the waist [rad]
        self.weight = {"left": 0.0, "right": 0.0}

    def observe(self, lean: np.ndarray) -> None:
        """Low-pass the measured waist (roll, pitch) [rad]."""
        a = min(1.0, self.dt / self.params.lean_filter)
        self.lean = (1 - a) * self.lean + a * np.asarray(lean, dtype=float)

    def correct(
        self, side: str, swing_phase: float | None, pose: np.ndarray, pivot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The compensated target of one foot.

        Args:
            side: ``"left"`` or ``"right"``.
            swing_phase: Progress of the foot's swing in [0, 1]; None when it stands.
            pose: Its (x, y, z, yaw) target [m, rad].
            pivot: The support sole's origin (3,) [m].

        Returns:
            The new (x, y, z, yaw) and the (roll, pitch) to add about the sole's axes [rad].
        """
        p = self.params
        if swing_phase is not None:
            if swing_phase < 0.5 * p.fade_in and self.weight[side] > 0.5:
                self.weight[side] = 0.0  # a new swing starts from a flat foot
            s = min(1.0, swing_phase / p.fade_in)
            # max: a swing re-planned mid-air (a new segment, phase from 0) keeps its weight.
            self.weight[side] = max(self.weight[side], s * s * (3 - 2 * s))
        else:
            self.weight[side] *= math.exp(-self.dt / p.fade_out)
        w = self.weight[side]
        if w < 1e-6:
            return pose, np.zeros(2)
        scale = -p.gain * w
        lean_x, lean_y = self.lean.tolist()
        r_x, r_y = scale * lean_x, scale * lean_y  # world (x, y) rotation vector
        rot = _rotation(r_x, r_y)
        out = pose.copy()
        out[:3] = pivot + rot @ (pose[:3] - pivot)
        yaw = float(pose[3])
        c, s_ = math.cos(yaw), math.sin(yaw)
        roll_pitch = np.array([c * r_x + s_ * r_y, -s_ * r_x + c * r_y])  # into the sole
        return out, roll_pitch


@dataclass(frozen=True)
class TouchdownParams:
    """Parameters of the touchdown-timing adaptation of the swing height."""

    landing_speed: float = 0.03  # [m/s] descent speed of the swing foot at its planned landing
    adapt: float = 0.5  # [1] fraction of the observed height error corrected per touchdown
    max_offset: float = 0.005  # [m] bound on the learned landing height offset
    settle: float = 0.1  # [s] decay of the offset once the foot is down
    # A foot the F/T sensor sees down before its planned landing (in the last tenth of its
    # swing) stops there: its target is held at the height it had, instead of descending
    # on into the floor until the planned landing (a position target pressed into a stiff
    # contact through stiff servos: the impact pulses of docs/balance.md).
    hold_on_touchdown: bool = True
    # The offset a touchdown learns shapes the next swings, not the rest of this one (the
    # first lift-off's prior still shapes the swing it was seen in). False: the new offset
    # applies at once, a step of the target at the touchdown (0.1-0.2 mm in one tick).
    offset_per_swing: bool = True
    # [m] The hold starts only once the foot's horizontal target is within this of its
    # landing: a foot that meets the floor while a re-plan still carries it forward (a
    # late stop) is not held short of its new target. A swing re-timed in mid-air takes
    # the offset a touchdown learns at once, as if offset_per_swing were False.
    hold_within: float = 0.005
    # The first landing's prior is the lifting foot target's height above the standing
    # foot's target, each against its plan, when the F/T sensor saw the foot come free.
    # Before the first lift-off the force-difference loop has pressed the standing foot's
    # target about 0.4 mm into the floor (the long first weight shift), and that leaks
    # away over the swing; False: the lifting foot's target alone, which left it out, and
    # the first landing was 15-20 ms early (docs/balance.md).
    liftoff_relative: bool = True

    def __post_init__(self) -> None:
        if not self.landing_speed >= 0:
            raise ConfigError(f"landing_speed={self.landing_speed} must be >= 0")
        if not 0.0 <= self.adapt <= 1.0:
            raise ConfigError(f"adapt={self.adapt}; valid: [0, 1]")
        check_positive("max_offset", self.max_offset)
        check_positive("settle", self.settle)
        check_positive("hold_within", self.hold_within)


def tau_of(t: float, t0: float, t1: float) -> float:
    """Phase of ``t`` in [t0, t1], in [0, 1]."""
    return min(max((t - t0) / (t1 - t0), 0.0), 1.0)


class TouchdownTiming:
    r"""Swing-height offsets that make the foot reach the floor at the planned time.

    The real robot stands lower than its model (the soles sink into the floor and
    the legs give under load), so a foot following the nominal swing, which
    approaches the floor with zero speed, touches it tens of milliseconds early
    while its target is still about a millimetre above the floor. Two changes:

    * the foot arrives with a small descent speed :math:`v`
      (:math:`\Delta z_v = v T \tau^3 (1 - \tau)`, whose rate at :math:`\tau = 1`
      is :math:`-v`), so that a height error :math:`e` costs only :math:`e / v`;
    * the target is raised by a learned offset :math:`d` at the landing
      (:math:`d\,s(\tau)`, min-jerk), and after the planned landing keeps going
      down at :math:`v` until the F/T sensor detects the touchdown (a late
      touchdown, at most ``max_offset`` below the floor); from then on the offset
      decays to zero with ``settle``. At each touchdown :math:`d` moves toward the
      target's height above the landing at that instant (an early touchdown raises
      it, a late one lowers it). Before the first touchdown, the offset is the
      lifting foot target's height above the standing foot's target (each
      against its plan) when the F/T sensor saw the foot come free (so the first
      landing already knows how far the soles sink).

    Two rules keep the target from fighting the floor (``TouchdownParams``): a foot
    the F/T sensor sees down in the last tenth of its swing is held at the height
    its target had (``hold_on_touchdown``), and the offset a touchdown learns shapes
    the next swings, not the rest of this one (``offset_per_swing``).
    """

    def __init__(self, dt: float, params: TouchdownParams | None = None) -> None:
        self.dt = dt
        self.params = TouchdownParams() if params is None else params
        self.offset = 0.0  # d [m]
        self.errors: list[float] = []  # touchdown time errors [s] (actual - planned)
        self._after: dict[str, float | None] = {"left": None, "right": None}  # [m] after t1
        self._down = {"left": False, "right": False}  # touched down since the landing
        # The swing (t0, t1) each foot's offset was last shaped for, and the blend of a
        # re-timed swing: (re-plan time, new landing, gap [m]).
        self._swing: dict[str, tuple[float, float] | None] = {"left": None, "right": None}
        self._blend: dict[str, tuple[float, float, float] | None] = {"left": None, "right": None}
        # Per foot: the offset its current swing is shaped with [m], the height its target
        # is held at after a touchdown before the planned landing [m], the target's last
        # height in the swing [m].
        self._shaped = {"left": 0.0, "right": 0.0}
        self._held: dict[str, float | None] = {"left": None, "right": None}
        self._last_z = {"left": 0.0, "right": 0.0}
        self._retimed = {"left": False, "right": False}  # the swing was re-timed in mid-air
        # The swing (t0, t1) whose lift-off and touchdown were last learned from, per foot.
        self._liftoff_seen: dict[str, tuple[float, float] | None] = {"left": None, "right": None}
        self._touchdown_seen: dict[str, tuple[float, float] | None] = {"left": None, "right": None}

    def observe(
        self, t: float, events: dict[str, str | None], feet: dict, swing_z: dict[str, float]
    ) -> None:
        """Learn from this tick's F/T contact events (:meth:`liftoff`, :meth:`touchdown`).

        Args:
            t: The tick's time [s].
            events: Per foot, ``"liftoff"``, ``"touchdown"`` or None (contact hysteresis).
            feet: The feet's trajectories (:class:`hrpstop.control.swing.FootTrajectory`).
            swing_z: Each foot target's height this tick, before the lean compensation [m].
        """
        for side, event in events.items():
            swing = feet[side].last_swing(t)
            if event == "liftoff" and swing is not None and self._liftoff_seen[side] != swing:
                t0, t1 = swing
                if t0 <= t < t0 + 0.5 * (t1 - t0):
                    self._liftoff_seen[side] = swing
                    lift_z = feet[side].sample(t0 - 1e-9)[0][2]
                    height = swing_z[side] - lift_z
                    if self.params.liftoff_relative:
                        other = other_foot(side)
                        height -= swing_z[other] - feet[other].sample(t)[0][2]
                    self.liftoff(height)
                    if not self.errors:
                        self._shaped[side] = self.offset  # the prior shapes this swing too
                continue
            if event != "touchdown" or swing is None or self._touchdown_seen[side] == swing:
                continue
            t0, t1 = swing
            if t < t0 + 0.1 * (t1 - t0):
                continue  # chatter at lift-off
            land_z = feet[side].sample(t1 + 1e-9)[0][2]
            height = swing_z[side] - land_z
            if height > 2.0 * self.params.max_offset:
                continue  # a force spike of the foot's own inertia, far above the floor
            self._touchdown_seen[side] = swing
            self.touchdown(t, t1, height)

    def delta_z(
        self,
        side: str,
        t: float,
        t0: float | None,
        t1: float | None,
        in_contact: bool,
        z_base: float = 0.0,
        rate_base: float = 0.0,
        travel: float = 0.0,
    ) -> tuple[float, float]:
        """Height offset [m] and its rate [m/s] for ``side`` at ``t``.

        Args:
            side: The foot.
            t: Now [s].
            t0: Its current (or last) swing's planned lift-off [s]; None if none yet.
            t1: That swing's planned landing [s].
            in_contact: Whether the F/T sensor says the foot is in contact.
            z_base: The foot target's height before this offset [m] (for the hold).
            rate_base: Its rate [m/s].
            travel: Horizontal distance [m] from the foot's target to its landing (the
                hold waits for it to be under ``hold_within``).
        """
        if t0 is None or t1 is None or t <= t0:
            return 0.0, 0.0
        p = self.params
        last = self._swing[side]
        if last is None or last[0] != t0:  # a new swing
            self._shaped[side] = self.offset
            self._held[side] = None
            self._retimed[side] = False
        if t < t1:
            self._after[side] = None
            self._down[side] = in_contact and tau_of(t, t0, t1) > 0.9
            near = travel < p.hold_within
            if p.hold_on_touchdown and (
                (self._down[side] and near) or self._held[side] is not None
            ):
                # Down before the planned landing: stay where the target was.
                if self._held[side] is None:
                    self._held[side] = self._last_z[side]
                self._down[side] = True
                self._swing[side] = (t0, t1)
                return self._held[side] - z_base, -rate_base
            before = self._offset_of(side)
            retimed = last is not None and last[0] == t0 and last[1] != t1 and last[1] > t - 1e-9
            if retimed:
                self._retimed[side] = True
            z, rate = self._in_swing(side, t, t0, t1)
            if retimed:
                # Re-timed in mid-air (a stop): the profile of the new landing time
                # starts from where the old one was, the gap fading out by the landing.
                old, _ = self._in_swing(side, t, t0, last[1], before)
                self._blend[side] = (t, t1, old - z)
            self._swing[side] = (t0, t1)
            blend = self._blend[side]
            if blend is not None and blend[1] == t1:
                tr, _, gap = blend
                span = t1 - tr
                tau = tau_of(t, tr, t1)
                z += gap * (1.0 - tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau))
                rate -= gap * 30.0 * tau**2 * (1.0 - tau) ** 2 / span
            self._last_z[side] = z_base + z
            return z, rate
        after = self._after[side]
        if after is None:  # the planned landing: from the swing's offset, or the held height
            after = self._offset_of(side)
            if self._held[side] is not None:
                after = self._held[side] - z_base
        if in_contact:
            self._down[side] = True  # latched: a bounce does not restart the descent
        if self._down[side]:
            after *= math.exp(-self.dt / p.settle)
            rate = -after / p.settle
        else:  # not down yet: keep descending, at most max_offset below the floor
            after = max(after - p.landing_speed * self.dt, -p.max_offset)
            rate = -p.landing_speed if after > -p.max_offset else 0.0
        self._after[side] = after
        return after, rate

    def _offset_of(self, side: str) -> float:
        """The landing offset [m] ``side``'s current swing is shaped with."""
        if self.params.offset_per_swing and not self._retimed[side]:
            return self._shaped[side]
        return self.offset

    def _in_swing(
        self, side: str, t: float, t0: float, t1: float, offset: float | None = None
    ) -> tuple[float, float]:
        """Offset [m] and rate [m/s] of ``side``'s swing from ``t0`` to ``t1`` at ``t`` < ``t1``."""
        p = self.params
        if offset is None:
            offset = self._offset_of(side)
        duration = t1 - t0
        tau = (t - t0) / duration
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
        ds = 30.0 * tau**2 * (1.0 - tau) ** 2 / duration
        bump = p.landing_speed * duration * tau**3 * (1.0 - tau)
        dbump = p.landing_speed * (3.0 * tau**2 - 4.0 * tau**3)
        return offset * s + bump, offset * ds + dbump

    def liftoff(self, height: float) -> None:
        """Learn from a lift-off: the F/T sensor saw the foot leave the floor.

        ``height`` [m] is the foot target's height above its lift-off pose then, less
        the standing foot target's height above its own pose
        (``TouchdownParams.liftoff_relative``). A foot whose target has to rise by
        that much above the standing one's before it comes free is one that sinks as
        much into the floor under the robot's weight, which is where the next swing
        will meet the floor. It is the prior of the first landing only: once a
        touchdown has been seen, touchdowns (which the timing is judged by, at the
        higher force threshold) alone move the offset. On kairo the first lift-off
        sees 0.89 mm (0.45 mm by the lifting foot's target alone) and the first
        touchdown 1.07 mm; on TALOS 0.94 (0.50) and 0.97 mm.
        """
        if self.errors:
            return
        p = self.params
        self.offset = float(np.clip(height, -p.max_offset, p.max_offset))

    def touchdown(self, t: float, t1: float, height: float) -> None:
        """Learn from a touchdown at ``t`` [s] of the swing planned to land at ``t1``.

        ``height`` [m] is the foot target's height above the landing pose then.
        """
        self.errors.append(t - t1)
        p = self.params
        self.offset = float(np.clip(self.offset + p.adapt * (height - self.offset),
                                    -p.max_offset, p.max_offset))  # fmt: skip
