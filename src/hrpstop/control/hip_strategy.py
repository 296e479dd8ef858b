"""The hip strategy: centroidal angular momentum for the ZMP the standing sole cannot hold.

The stabilizer's DCM feedback asks for a ZMP p (:attr:`Stabilizer.dcm_zmp`). While p
lies in the soles the ankle (the CoP loop) serves it; beyond them the ZMP stays on the
edge and, in the linear inverted pendulum, the DCM error grows. What moves the point
the ground reaction passes through is the rate of the angular momentum about the CoM,
L̇: with the centroidal moment pivot (CMP) r = p_zmp + (L̇_y, −L̇_x) / (m g), the CoM obeys
c̈ = ω² (c − r). So in single support, when p leaves the standing sole by e (world,
horizontal), this asks for

    L̇_x = −m g e_y,   L̇_y = m g e_x,

bounded by :attr:`HipStrategyParams.max_rate`, integrated into a reference L bounded by
:attr:`HipStrategyParams.max_momentum`. The angular momentum comes from turning the
upper body (a flywheel with a stop). Its travel is the integral H = ∫ L dt of the
reference, whatever joints the IK turns for it: H / I is the angle an upper body of
inertia I about the hips (:func:`upper_body_inertia`) has turned. On each axis it is
bounded by I θ_max (:attr:`HipStrategyParams.max_tilt`): L is braked at the largest
rate as soon as the travel it would reach in stopping, H + L |L| / (2 r_max), passes
that bound. Once p is back in the sole, the reference brings the travel back,
L → −H / T_ret (:attr:`HipStrategyParams.return_time`), at a low rate
(:attr:`HipStrategyParams.return_rate`, a CMP 9 mm off on kairo), since bringing the
body back is an L̇ the other way; the strategy lets go once H and L are back to
nothing. While engaged the whole-body IK tracks the reference with the
angular-momentum rows weighted by :attr:`HipStrategyParams.weight` and the waist's
orientation task at :attr:`HipStrategyParams.waist_weight` (with the waist held at
its usual weight the IK finds a tenth of the lateral L in the arms: kairo has no chest
roll); the rest of the time L is as the IK's gains say (free by default), so a walk
whose desired ZMP stays in its soles is not changed by it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from hrpstop.constants import GRAVITY
from hrpstop.control.ik_interface import FootTarget, WholeBodyTargets
from hrpstop.control.kinematic_structure import support_chain_joints
from hrpstop.control.stabilizer import Stabilizer, base_roll_pitch
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.errors import ConfigError, check_positive
from hrpstop.robots.description import RobotDescription, SoleGeometry

__all__ = [
    "HipStrategy",
    "HipStrategyParams",
    "hip_strategy_of",
    "summary_of",
    "upper_body_inertia",
    "waist_tilt",
]


@dataclass(frozen=True)
class HipStrategyParams:
    """Bounds and IK weights of the hip strategy."""

    max_rate: float = 20.0  # [N m], the largest |L̇| asked (a CMP 35 mm off on kairo)
    max_momentum: float = 3.0  # [N m s], the largest |L| asked
    max_tilt: float = 0.1  # [rad], the largest travel H / I of the upper body
    return_time: float = 0.3  # [s], time constant of the travel's return
    return_rate: float = 5.0  # [N m], the largest |L̇| of the return
    weight: float = 300.0  # [1] on L / M [m²/s] in the IK while engaged
    waist_weight: float = 1.0  # [1] on the waist's rotation rate in the IK meanwhile
    # [m] the ankle is saturated on an edge while the measured ZMP is this close to it (the
    # judge's edge band): only then does a desired ZMP beyond that edge engage the strategy.
    # A late stop's DCM feedback asks beyond the sole with the CoP 24 mm inside; there the
    # L̇ only moved the CoP, onto the edge (kairo's map3d sweep: least margin -10.7 mm).
    edge_band: float = 0.005
    off_tilt: float = 0.005  # [rad] and ...
    off_momentum: float = 0.05  # [N m s]: let go once the travel and L are below these

    def __post_init__(self) -> None:
        for key in ("max_rate", "max_momentum", "max_tilt", "return_time", "return_rate",
                    "weight", "waist_weight", "edge_band", "off_tilt", "off_momentum"):  # fmt: skip
            check_positive(key, getattr(self, key))


def upper_body_inertia(model: pin.Model, q: np.ndarray, sole_frames: Iterable[str]) -> np.ndarray:
    """The rotational inertia [kg m²] (3, 3) of all but the legs, about the hips' centre.

    The legs are the joints on the chains from the base to ``sole_frames``; the hips'
    centre is the midpoint of those chains' first joints, at configuration ``q``.
    """
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    legs = set(support_chain_joints(model, sole_frames))
    firsts = [j for j in legs if model.parents[j] not in legs]
    centre = np.mean([data.oMi[j].translation for j in firsts], axis=0)
    inertia = np.zeros((3, 3))
    for j in range(1, model.njoints):
        if j in legs:
            continue
        body = model.inertias[j]
        rot = data.oMi[j].rotation
        r = data.oMi[j].act(body.lever) - centre
        inertia += rot @ body.inertia @ rot.T
        inertia += body.mass * (float(r @ r) * np.eye(3) - np.outer(r, r))
    return inertia


def hip_strategy_of(
    config: WalkingConfig, robot: RobotDescription, model: pin.Model, q: np.ndarray, solver: str
) -> HipStrategy | None:
    """The hip strategy a walking controller with ``config`` runs (None: off).

    ``q`` is where the robot stands (for the upper body's inertia), ``solver`` the IK's.
    """
    if not config.hip_strategy:  # on, the config has checked that the stabilizer is
        return None
    params = config.hip_strategy_params
    return HipStrategy.for_robot(robot, model, q, config.control_dt, solver, params)  # type: ignore[arg-type]


def summary_of(hip: HipStrategy | None) -> dict[str, float | None]:
    """A run's summary keys: ``hip_strategy_time`` [s] engaged and its peak |L| [N m s].

    Both None when the strategy is off.
    """
    if hip is None:
        return {"hip_strategy_time": None, "hip_strategy_peak_momentum": None}
    return {
        "hip_strategy_time": hip.engaged_ticks * hip.dt,
        "hip_strategy_peak_momentum": hip.peak_momentum,
    }


def waist_tilt(q: np.ndarray) -> np.ndarray:
    """The waist's roll and pitch [rad] (world x, y) in a Pinocchio configuration ``q``."""
    x, y, z, w = (float(v) for v in q[3:7])
    return base_roll_pitch(np.array([w, x, y, z]))


class HipStrategy:
    """The reference centroidal angular momentum of the hip strategy, tick by tick.

    Args:
        sole: The sole geometry (the standing sole's edges bound the ankle's reach).
        mass: Robot mass [kg].
        inertia_xy: The upper body's inertia about the hips' centre, about world x and
            y [kg m²] (:func:`upper_body_inertia`).
        dt: Control period [s].
        params: Bounds and weights.
    """

    def __init__(
        self,
        sole: SoleGeometry,
        mass: float,
        inertia_xy: tuple[float, float],
        dt: float,
        params: HipStrategyParams | None = None,
    ) -> None:
        self.params = HipStrategyParams() if params is None else params
        self.weight = mass * GRAVITY  # [N]
        self.inertia = np.array(inertia_xy, dtype=float)
        check_positive("inertia_xy", float(self.inertia.min()))
        self.dt = dt
        self._box = (-sole.ankle_to_heel, sole.ankle_to_toe, 0.5 * sole.width)
        self.momentum_in_world = np.zeros(3)  # reference L about the CoM [N m s]
        self.travel = np.zeros(2)  # H = ∫ L dt about world x, y [N m s²]
        self.excess_in_world = np.zeros(2)  # the desired ZMP beyond the sole [m]
        self.engaged = False  # the IK tracks the reference (and the waist gives way)
        self.engaged_ticks = 0  # ticks engaged so far
        self.peak_momentum = 0.0  # the largest |L| asked so far [N m s]

    def excess(
        self,
        zmp_in_world: np.ndarray,
        foot_xy_yaw: np.ndarray,
        measured_zmp_in_world: np.ndarray | None = None,
    ) -> np.ndarray:
        """How far ``zmp_in_world`` lies beyond the sole at ``foot_xy_yaw`` (world) [m].

        With ``measured_zmp_in_world``, only where the ankle is saturated: an edge counts
        only while the measured ZMP is within :attr:`HipStrategyParams.edge_band` of it.
        """
        x, y, yaw = (float(v) for v in foot_xy_yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = float(zmp_in_world[0]) - x, float(zmp_in_world[1]) - y
        local_x, local_y = c * dx + s * dy, -s * dx + c * dy
        back, front, half = self._box
        ex = local_x - min(max(local_x, back), front)
        ey = local_y - min(max(local_y, -half), half)
        if measured_zmp_in_world is not None:
            mx, my = float(measured_zmp_in_world[0]) - x, float(measured_zmp_in_world[1]) - y
            if not (math.isfinite(mx) and math.isfinite(my)):
                return np.zeros(2)
            meas_x, meas_y = c * mx + s * my, -s * mx + c * my
            band = self.params.edge_band
            if not ((ex > 0 and meas_x > front - band) or (ex < 0 and meas_x < back + band)):
                ex = 0.0
            if not ((ey > 0 and meas_y > half - band) or (ey < 0 and meas_y < -half + band)):
                ey = 0.0
        return np.array([c * ex - s * ey, s * ex + c * ey])

    def update(
        self,
        zmp_in_world: np.ndarray,
        standing_xy_yaw: np.ndarray | None,
        measured_zmp_in_world: np.ndarray | None = None,
    ) -> None:
        """One tick.

        Args:
            zmp_in_world: The DCM feedback's desired ZMP (x, y) [m].
            standing_xy_yaw: The one standing foot's pose (x, y, yaw); None unless
                exactly one foot carries the robot.
            measured_zmp_in_world: The F/T-measured ZMP (x, y) [m]: the strategy acts on an
                edge only while it is there (None: on the desired ZMP alone).
        """
        p, dt = self.params, self.dt
        e = (
            np.zeros(2)
            if standing_xy_yaw is None
            else self.excess(zmp_in_world, standing_xy_yaw, measured_zmp_in_world)
        )
        self.excess_in_world = e
        if not self.engaged and not e.any():
            return  # idle: L and the travel are zero, and stay so (most ticks of a walk)
        L, H = self.momentum_in_world.copy(), self.travel
        need = (-self.weight * float(e[1]), self.weight * float(e[0]))  # L̇ about x, y [N m]
        for k in range(2):
            lk, hk, h_max = float(L[k]), float(H[k]), float(self.inertia[k]) * p.max_tilt
            if need[k]:
                rate = min(max(need[k], -p.max_rate), p.max_rate)
            else:  # the travel back, slowly
                rate = min(max((-hk / p.return_time - lk) / dt, -p.return_rate), p.return_rate)
            new = min(max(lk + dt * rate, -p.max_momentum), p.max_momentum)
            stop = hk + new * abs(new) / (2.0 * p.max_rate)  # the travel where L is 0
            if abs(stop) > h_max and stop * new > 0:  # brake instead, at the largest rate
                brake = dt * p.max_rate
                new = max(lk - brake, 0.0) if lk > 0 else min(lk + brake, 0.0)
            L[k] = new
            H[k] = hk + dt * new
        # Engaged by a ZMP beyond the sole, and until the travel and L are back to nothing.
        settled = bool(
            np.all(np.abs(H) <= self.inertia * p.off_tilt) and np.abs(L).max() <= p.off_momentum
        )
        self.engaged = bool(e.any() or (self.engaged and not settled))
        if not self.engaged:
            L, H = np.zeros(3), np.zeros(2)
        self.momentum_in_world, self.travel = L, H
        if self.engaged:
            self.engaged_ticks += 1
            self.peak_momentum = max(self.peak_momentum, float(np.linalg.norm(L)))

    @classmethod
    def for_robot(
        cls,
        robot: RobotDescription,
        model: pin.Model,
        q: np.ndarray,
        dt: float,
        solver: str,
        params: HipStrategyParams | None = None,
    ) -> HipStrategy:
        """The hip strategy of ``robot`` standing at ``q``, for an IK with ``solver``."""
        if solver != "qp":
            raise ConfigError(
                f"the hip strategy weights the IK's angular-momentum rows each tick, which the "
                f"{solver!r} IK does not take; valid: the 'qp' IK (IkGains.solver)"
            )
        inertia = upper_body_inertia(model, q, [f.sole_site for f in robot.feet])
        return cls(robot.sole, robot.mass, (inertia[0, 0], inertia[1, 1]), dt, params)

    def observe(
        self, stabilizer: Stabilizer, feet: dict[str, FootTarget], measured_zmp: np.ndarray
    ) -> None:
        """One tick, after the stabilizer's.

        Args:
            stabilizer: Its DCM feedback's ZMP and the feet it loaded, this tick.
            feet: This tick's feet targets.
            measured_zmp: The F/T-measured ZMP (x, y) in world [m].
        """
        loaded = stabilizer.loaded
        standing = None
        if loaded["left"] != loaded["right"]:
            standing = feet["left" if loaded["left"] else "right"].pose_xyz_yaw[[0, 1, 3]]
        self.update(np.asarray(stabilizer.dcm_zmp), standing, measured_zmp)

    def ik_targets(self, targets: WholeBodyTargets) -> WholeBodyTargets:
        """``targets`` with this tick's request while engaged; unchanged otherwise.

        The request: L, its rows' weight, the waist's lower weight; and a swing foot
        that stays a hard constraint (it does not yield to its leg's limits), so that L
        comes from the upper body, not from the swing leg.
        """
        if not self.engaged:
            return targets
        p = self.params
        feet = {s: dataclasses.replace(f, swinging=False) for s, f in targets.feet.items()}
        return dataclasses.replace(
            targets,
            feet=feet,
            angular_momentum_in_world=self.momentum_in_world,
            angular_momentum_weight=p.weight,
            waist_weight=p.waist_weight,
        )

    def asked_tilt(self, q: np.ndarray) -> np.ndarray:
        """The waist tilt [rad] (roll, pitch) this strategy has asked for: the IK's, while engaged.

        A measured lean less this is the lean nobody asked for (the landing's to compensate).
        """
        return waist_tilt(q) if self.engaged else np.zeros(2)
