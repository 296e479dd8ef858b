"""The closed loop, once: a walking controller and its simulated robot ticking together.

Each tick: the controller's pattern generator, swing feet and IK give joint
references; an optional disturbance pushes the waist; the servos track the
references for one control period of physics; the sensors are read; the
controller's stabilizer gets the measurement (noisy and delayed when the
disturbance says so; the returned measurement is the true one).

:meth:`Session.snapshot` / :meth:`Session.restore` save and return to a tick
exactly (physics, controller and disturbance state continue bit for bit), so a
sweep walks once and starts every trial from the command tick. Every closed-loop
run in hrpstop (:func:`hrpstop.runs.walk.run_plan`, the stop runs and sweeps) goes
through this class.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import numpy as np

from hrpstop.control.walking import TickOutput, WalkingController
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.errors import SimulationError
from hrpstop.pattern.gait import FootstepPlan
from hrpstop.robots import loading
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.measurement import Measurement
from hrpstop.sim.disturbances import Disturbance, DisturbanceState
from hrpstop.sim.simulator import Simulator

__all__ = ["SETTLE_TIME", "Session", "SessionSnapshot"]

SETTLE_TIME = 0.5  # [s] standing under servo control before the plan's clock starts


@dataclass
class SessionSnapshot:
    """A saved tick of a :class:`Session`."""

    controller: dict
    sim: np.ndarray
    last_out: TickOutput | None
    last_meas: Measurement | None
    ticks: int
    disturbance: DisturbanceState | None = None


class Session:
    """A walking controller driving the simulated robot, tick by tick.

    Args:
        robot: The robot.
        plan: The footstep plan to walk.
        config: Walking-controller parameters.
        model: Scene model to simulate (default: the robot's plain scene, or the
            disturbance's modified scene).
        settle: Stand under servo control this long before the plan's clock starts [s].
        disturbance: Pushes, model error, sensor noise/delay, floor changes.
        push_reference_time: Plan time [s] the push timing counts from.
        spec: The :class:`mujoco.MjSpec` ``model`` was compiled from (for the
            scene's MJCF in a state file; default: rebuilt from the robot or the
            disturbance).
    """

    def __init__(
        self,
        robot: RobotDescription,
        plan: FootstepPlan,
        config: WalkingConfig | None = None,
        model: Any = None,
        settle: float = SETTLE_TIME,
        disturbance: Disturbance | None = None,
        push_reference_time: float = 0.0,
        spec: Any = None,
    ) -> None:
        self.robot = robot
        self.controller = WalkingController(robot, loading.pinocchio_model(robot), plan, config)
        if model is None and disturbance is not None and disturbance.changes_model:
            model = disturbance.scene_model(robot)
            spec = disturbance.scene_spec(robot)
        self.sim = Simulator(
            robot,
            control_dt=self.controller.dt,
            model=model,
            spec=spec,
            ramp_feedforward=self.controller.config.ramp_feedforward,
        )
        self.sim.reset(self.controller.initial_q)
        self.disturbance: DisturbanceState | None = None
        if disturbance is not None:
            self.disturbance = DisturbanceState(
                disturbance, self.sim.model.body(robot.base_body).id, self.controller.dt
            )
            self.disturbance.reference_time = push_reference_time
        hold = self.controller.ik.joint_angles()
        for _ in range(round(settle / self.controller.dt)):
            self.sim.step(hold)
        self.last_out: TickOutput | None = None
        self.last_meas: Measurement | None = self.sim.measure()
        self.ticks = 0

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.controller.dt

    @property
    def time(self) -> float:
        """Plan-clock time of the controller [s]."""
        return self.controller.generator.time

    def tick(self) -> tuple[TickOutput, Measurement]:
        """One control period: controller, disturbance, servos, sensors, stabilizer feedback."""
        c = self.controller
        out = c.tick()
        dist = self.disturbance
        if dist is not None:
            dist.apply_forces(self.sim.data, out.time - c.dt, c.dt)
        self.sim.step(out.ik.joint_angles, out.ik.joint_velocities)
        meas = self.sim.measure()
        c.feedback(meas if dist is None else dist.filter(meas))
        self.last_out, self.last_meas = out, meas
        self.ticks += 1
        return out, meas

    def advance_to(self, time: float) -> Measurement:
        """Tick until the plan clock reaches ``time`` [s]; return the last measurement.

        Raises:
            SimulationError: If ``time`` is in the past or the robot falls on the way.
        """
        n = round((time - self.time) / self.dt)
        if n < 0:
            raise SimulationError(f"cannot advance to t={time} s: already at t={self.time} s")
        for _ in range(n):
            _, meas = self.tick()
            if meas.fell:
                raise SimulationError(
                    f"the robot fell while walking to t={time} s: {meas.fall_reason}"
                )
        assert self.last_meas is not None
        return self.last_meas

    def snapshot(self) -> SessionSnapshot:
        """Save this tick."""
        return SessionSnapshot(
            self.controller.snapshot(),
            self.sim.snapshot(),
            self.last_out,
            self.last_meas,
            self.ticks,
            copy.deepcopy(self.disturbance),
        )

    def restore(self, snap: SessionSnapshot) -> None:
        """Return to a saved tick (the snapshot stays usable)."""
        self.controller.restore(snap.controller)
        self.sim.restore(snap.sim)
        self.last_out, self.last_meas, self.ticks = snap.last_out, snap.last_meas, snap.ticks
        self.disturbance = copy.deepcopy(snap.disturbance)
