"""The walking controller: pattern generator + swing feet + whole-body IK, per 5 ms tick.

Data flows one way: the footstep plan gives the ZMP reference and the feet
trajectories; the pattern generator gives the CoM; the whole-body IK turns the
CoM and the feet into joint-angle references for the servos. A new plan can be
installed at any tick (:meth:`WalkingController.replace_plan`): the ZMP reference
is swapped in the preview window and a foot in mid-swing is re-planned with a
cubic spline that keeps its position and velocity continuous.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from hrpstop.constants import GRAVITY
from hrpstop.control.cart_limit import CartZmpLimit
from hrpstop.control.contact import ContactHysteresis
from hrpstop.control.deflection import DeflectionCompensation, observe_tick_loads
from hrpstop.control.estimation import KinematicInertialEstimator
from hrpstop.control.hip_strategy import hip_strategy_of
from hrpstop.control.ik_interface import (
    FootTarget,
    IkGains,
    IkResult,
    WholeBodyTargets,
    ik_gains_for,
)
from hrpstop.control.landing import LandingCompensation, TouchdownTiming
from hrpstop.control.stabilizer import Stabilizer, base_roll_pitch, stabilizer_gains_for
from hrpstop.control.support_rules import swing_phase, swings_for_stabilizer
from hrpstop.control.swing import CubicSegment, FootTrajectory
from hrpstop.control.swing import pose4 as _pose4
from hrpstop.control.swing_speed import leg_columns, replan_speed_ratio
from hrpstop.control.walking_config import (
    WalkingConfig,
    ankle_stiffness,
    half_sitting_configuration,
)
from hrpstop.control.wholebody import WholeBodyIK
from hrpstop.pattern.gait import FootstepPlan, Phase, Step, other_foot
from hrpstop.pattern.generator import PatternGenerator, PatternSample
from hrpstop.pattern.preview import PreviewGains
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.measurement import Measurement

SIDES = ("left", "right")

__all__ = ["TickOutput", "WalkingController", "ankle_stiffness"]


@dataclass(frozen=True)
class TickOutput:
    """What one control tick produced."""

    time: float  # [s]
    pattern: PatternSample
    com_target_in_world: np.ndarray  # (3,) [m]
    feet: dict[str, FootTarget]
    ik: IkResult


class WalkingController:
    """Turns a footstep plan into joint-angle references, tick by tick.

    Args:
        robot: The robot.
        model: Its Pinocchio model.
        plan: The footstep plan to walk (its feet start poses are where the robot stands).
        config: Controller parameters.
        ik_gains: Whole-body IK gains.
    """

    def __init__(
        self,
        robot: RobotDescription,
        model: pin.Model,
        plan: FootstepPlan,
        config: WalkingConfig | None = None,
        ik_gains: IkGains | None = None,
    ) -> None:
        self.robot = robot
        self.config = WalkingConfig() if config is None else config
        if ik_gains is None:
            ik_gains = self.config.ik_gains  # type: ignore[assignment]
        if ik_gains is None:
            ik_gains = ik_gains_for(robot)  # the robot's (its file's [walking.ik])
        self.ik = WholeBodyIK(robot, model, half_sitting_configuration(robot, model), ik_gains)
        self.plan = plan
        self.dt = self.config.control_dt
        # Stand: put the soles on the plan's start poses and the CoM over their midpoint,
        # at the cart-table's z_c.
        params = self.config.preview_params(robot)
        self.ik.update()
        self.com_height = params.com_height
        start = {"left": _pose4(plan.left_start), "right": _pose4(plan.right_start)}
        mid = 0.5 * (start["left"][:2] + start["right"][:2])
        self.standing_targets = WholeBodyTargets(
            com_in_world=np.array([mid[0], mid[1], self.com_height]),
            com_velocity_in_world=np.zeros(3),
            feet={s: FootTarget(p, np.zeros(4)) for s, p in start.items()},
            waist_yaw=0.5 * (plan.left_start.yaw + plan.right_start.yaw),
        )
        self.ik.converge(self.standing_targets, self.dt)
        self.initial_q = self.ik.q.copy()
        self.gains = PreviewGains.from_params(params)
        self.generator = PatternGenerator(self.gains, plan.zmp_reference(), mid)
        self.feet = {side: FootTrajectory(start[side]) for side in ("left", "right")}
        self._add_swings(plan, after=-np.inf)
        self.momentum_ff = None
        self._com_offset = (np.zeros(2), np.zeros(2))  # its CoM offset [m], velocity [m/s]
        if self.config.momentum_feedforward:
            from hrpstop.control.momentum_feedforward import (
                MomentumFeedforward,
                angular_momentum_map,
            )

            k_map = angular_momentum_map(self.ik, self.standing_targets, self.dt)
            self.momentum_ff = MomentumFeedforward(k_map, robot.mass, self.gains)
            self.momentum_ff.plan(self.generator, self.feet, plan.end_time)
        self.stabilizer = None
        if self.config.stabilizer:
            stabilizer_gains = self.config.stabilizer_gains
            if stabilizer_gains is None:
                stabilizer_gains = stabilizer_gains_for(robot)  # scaled to its sole, its file's
            self.stabilizer = Stabilizer(
                robot.sole,
                self.gains.params.omega,
                robot.mass,
                self.dt,
                stabilizer_gains,  # type: ignore[arg-type]
                ankle_stiffness=ankle_stiffness(robot, model),
            )
        self.step_adjustment = None
        if self.config.step_adjustment_on:
            from hrpstop.control.step_adjustment import StepAdjustment

            self.step_adjustment = StepAdjustment(
                robot.sole,
                self.gains.params.omega,
                self.config.step_adjustment_params,  # type: ignore[arg-type]
            )
        self.hip = hip_strategy_of(self.config, robot, model, self.ik.q, self.ik.gains.solver)
        margin = None if self.stabilizer is None else self.stabilizer.gains.cart_zmp_margin
        self.cart_limit = None if margin is None else CartZmpLimit(robot.sole, margin)
        self._corrections: dict = {}
        self.landing = LandingCompensation(self.dt) if self.config.landing else None
        self.touchdown = (
            TouchdownTiming(self.dt, self.config.touchdown_params)  # type: ignore[arg-type]
            if self.config.touchdown_timing
            else None
        )
        weight = robot.mass * 9.81
        self.contact = ContactHysteresis(0.10 * weight, 0.03 * weight)  # from the F/T forces
        self.contact.state[:] = True
        self._swing_z = {"left": 0.0, "right": 0.0}
        self.estimator = KinematicInertialEstimator(
            robot, model, self.initial_q, self.dt, data=self.ik.data
        )
        self.deflection = None
        if self.config.deflection_mode != "off":
            self.deflection = DeflectionCompensation.for_robot(robot, model, self.dt, self.ik.data)
        self._last_out: TickOutput | None = None
        self._leg_columns = leg_columns(robot, model)  # for replan_speed_ratio

    # ---- plan ------------------------------------------------------------------------------
    def _add_swings(self, plan: FootstepPlan, after: float) -> None:
        for step in plan.steps:
            if step.liftoff_time >= after:
                self.feet[step.foot].add_swing(
                    step.liftoff_time,
                    step.landing_time,
                    _pose4(step.target),
                    self.config.lift_height,
                )

    def replace_plan(self, plan: FootstepPlan) -> dict[str, CubicSegment]:
        """Follow ``plan`` from the current tick on.

        The ZMP reference is swapped in the preview window; each foot drops its
        future segments; a foot in mid-swing whose step changed is re-planned with
        a cubic spline to its new landing.

        Returns:
            The re-planned swing segments by side (empty when no foot was in the air).
        """
        t = self.generator.time
        self.generator.replace_reference(plan.zmp_reference())
        replanned: dict[str, CubicSegment] = {}
        for side, traj in self.feet.items():
            current = self._swinging_step(plan, side, t)
            if current is not None and traj.is_swinging(t):
                replanned[side] = traj.replan(
                    t, current.landing_time, _pose4(current.target), self.config.lift_height
                )
            else:
                traj.hold(t)
        self._add_swings(plan, after=t)
        self.plan = plan
        if self.momentum_ff is not None:
            self.momentum_ff.plan(self.generator, self.feet, plan.end_time)
        return replanned

    def _swinging_step(self, plan: FootstepPlan, side: str, t: float) -> Step | None:
        return next(
            (s for s in plan.steps if s.foot == side and s.liftoff_time < t < s.landing_time), None
        )

    def replan_speed_ratio(self, plan: FootstepPlan, n_samples: int = 20) -> float:
        """Joint-speed need of re-planning the swing foot to ``plan``.

        See :func:`hrpstop.control.swing_speed.replan_speed_ratio`.
        """
        return replan_speed_ratio(self, plan, n_samples)

    def phase(self) -> Phase:
        """The plan's phase at the current time."""
        return self.plan.phase_at(self.generator.time)

    # ---- tick ------------------------------------------------------------------------------
    def tick(self) -> TickOutput:
        """Advance one control period and return the joint references for the servos."""
        sample = self.generator.step()
        t = sample.time
        if self.momentum_ff is not None:
            self._com_offset = self.momentum_ff.step(self.generator.tick - 1)
        feet = {}
        sampled = {side: traj.sample(t) for side, traj in self.feet.items()}
        if self.cart_limit is not None:
            standing = [p for s, (p, _) in sampled.items() if not self.feet[s].is_swinging(t)]
            xy_yaw = [(float(p[0]), float(p[1]), float(p[3])) for p in standing]
            if self.cart_limit.apply(self.generator.controller, sample.zmp_in_world, xy_yaw):
                sample = self.generator.sample_of_state(sample)
        for side, traj in self.feet.items():
            pose, rate = sampled[side]
            corr = self._corrections.get(side)
            roll, pitch = 0.0, 0.0  # [rad] added about the sole's x and y
            if corr is not None:
                pose = pose.copy()
                pose[2] += corr.dz
                roll, pitch = roll + float(corr.roll), pitch + float(corr.pitch)
            if self.touchdown is not None:
                swing = traj.last_swing(t)
                if swing is not None:
                    base, base_rate = sampled[side]  # the swing's own height, not corrected
                    in_contact = bool(self.contact.state[SIDES.index(side)])
                    near = in_contact and t < swing[1]  # the hold asks how far it has to go
                    travel = traj.distance_to_landing(swing[1], base) if near else 0.0  # [m]
                    dz, dz_rate = self.touchdown.delta_z(
                        side, t, swing[0], swing[1], in_contact, float(base[2]),
                        float(base_rate[2]), travel,
                    )  # fmt: skip
                    if dz or dz_rate:
                        pose, rate = pose.copy(), rate.copy()
                        pose[2] += dz
                        rate[2] += dz_rate
                self._swing_z[side] = float(pose[2])  # before the lean compensation
            if self.landing is not None:
                other = other_foot(side)
                pose, extra = self.landing.correct(
                    side, self._swing_phase(side, t), pose, sampled[other][0][:3]
                )
                roll, pitch = roll + float(extra[0]), pitch + float(extra[1])
            feet[side] = FootTarget(pose, rate, (roll, pitch), self._swinging(side, t))
        dc, dc_rate = self._com_offset
        com = np.empty(3)
        np.add(sample.com_in_world, dc, out=com[:2])
        com[2] = self.com_height
        com_vel = np.zeros(3)
        np.add(sample.com_velocity_in_world, dc_rate, out=com_vel[:2])
        yaw = 0.5 * (feet["left"].pose_xyz_yaw[3] + feet["right"].pose_xyz_yaw[3])
        targets = WholeBodyTargets(com, com_vel, feet, yaw)
        if self.hip is not None:
            targets = self.hip.ik_targets(targets)
        result = self.ik.solve(targets, self.dt)
        if self.deflection is not None:
            offsets = self.deflection.offsets(result.q)
            result = dataclasses.replace(result, joint_angles=result.joint_angles + offsets)
        self._last_out = TickOutput(t, sample, com, feet, result)
        return self._last_out

    def _swing_phase(self, side: str, t: float) -> float | None:
        """Progress in [0, 1] of ``side``'s swing at ``t``; None when it stands (swing_phase)."""
        return swing_phase(self.feet[side], t)

    def _swinging(self, side: str, t: float) -> bool:
        """Whether ``side`` swings at ``t`` for the stabilizer (swings_for_stabilizer)."""
        in_contact = bool(self.contact.state[SIDES.index(side)])
        return swings_for_stabilizer(self.config, self.feet[side], t, in_contact)

    def feedback(self, meas: Measurement) -> None:
        """Hand the latest measurement to the stabilizer (no-op when it is off)."""
        # The CoM from encoders, IMU and feet; the truth is read only for the error
        # report, or used instead when com_source == "truth".
        targets = None
        if self._last_out is not None and self.config.anchor_on_plan:
            targets = np.array([self._last_out.feet[s].pose_xyz_yaw[:3] for s in SIDES])
        est = self.estimator.update(meas, truth=meas.com_in_world, feet_targets=targets)
        if self.config.com_source == "estimate":
            meas = meas.with_com(est)
        events = self.contact.update(meas.normal_force)
        if self.touchdown is not None and self._last_out is not None:
            self.touchdown.observe(self._last_out.time, dict(zip(SIDES, events, strict=True)),
                                   self.feet, self._swing_z)  # fmt: skip
        if self.landing is not None and meas.base_orientation_in_world is not None:
            lean = base_roll_pitch(meas.base_orientation_in_world)
            if self.hip is not None:  # less the lean the hip strategy asks for
                lean = lean - self.hip.asked_tilt(self.ik.q)
            self.landing.observe(lean)
        if self.deflection is not None and self.config.deflection_mode == "measured":
            self._observe_deflection_loads(meas)
        if self.stabilizer is None or self._last_out is None:
            return
        out = self._last_out
        t = out.time
        dc, dc_rate = self._com_offset  # the CoM asked of the IK is the cart's plus this
        com_ref = out.pattern.com_in_world + dc
        com_vel_ref = out.pattern.com_velocity_in_world + dc_rate
        swinging = {s: self._swinging(s, t) for s in self.feet}
        self._corrections = self.stabilizer.update(
            meas,
            out.pattern.zmp_ref_in_world,
            com_ref,
            com_vel_ref,
            {s: out.feet[s].pose_xyz_yaw[[0, 1, 3]] for s in self.feet},  # sampled this tick
            swinging,
        )
        if self.hip is not None:
            self.hip.observe(self.stabilizer, out.feet, meas.zmp_in_world)
        if self.deflection is not None and self.config.deflection_mode == "planned":
            self._observe_deflection_loads(meas)
        if self.step_adjustment is not None:
            # Push recovery: a DCM error beyond the ankle's reach moves the swinging step;
            # the preview then sees the new footstep (the cart is not restarted).
            new = self.step_adjustment.check(
                self.plan, t, swinging, meas.com_in_world[:2], self.stabilizer.com_velocity,
                com_ref, com_vel_ref, out.pattern.zmp_ref_in_world,
            )  # fmt: skip
            if new is not None:
                self.replace_plan(new)
        blend = self.stabilizer.gains.state_feedback
        if blend > 0:
            # Pull the cart toward the measured CoM state; prev_state moves with it so
            # that the controller's Δx is unchanged and only the error terms react.
            c = self.generator.controller
            corr = np.zeros(c.state.shape)
            corr[0] = blend * (meas.com_in_world[:2] - dc - c.state[0])
            corr[1] = blend * (self.stabilizer.com_velocity - dc_rate - c.state[1])
            c.state = c.state + corr
            c.prev_state = c.prev_state + corr

    def _observe_deflection_loads(self, meas: Measurement) -> None:
        """Hand the deflection compensation this tick's loads (``WalkingConfig.deflection``)."""
        if self._last_out is not None:
            observe_tick_loads(
                self.deflection, self.config.deflection_mode, self.stabilizer, meas,
                self.robot.mass * GRAVITY, self._last_out.pattern, self.gains.params.omega,
            )  # fmt: skip

    # ---- snapshots (sweeps restart trials from a saved tick) -----------------------------
    def snapshot(self) -> dict:
        """A copy of the controller's whole mutable state, for a later :meth:`restore`.

        Everything the controller owns is deep-copied (pattern generator, feet
        trajectories, IK configuration, plan, stabilizer state); the robot, the
        Pinocchio model and data and the preview gains are shared, not copied: they
        are read-only, or (the Pinocchio data) recomputed at every use.
        """
        import copy

        shared = (self.robot, self.ik.model, self.ik.data, self.gains)
        return copy.deepcopy(self.__dict__, {id(o): o for o in shared})

    def restore(self, snap: dict) -> None:
        """Return to the state of a :meth:`snapshot` (the snapshot stays usable)."""
        import copy

        shared = (self.robot, self.ik.model, self.ik.data, self.gains)
        self.__dict__.update(copy.deepcopy(snap, {id(o): o for o in shared}))
