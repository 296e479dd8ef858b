"""MuJoCo simulation of a humanoid under joint position servos, with measurements.

Physics runs at the scene's step (1 ms); the servos receive new joint-angle
references every control period (5 ms), as on HRP-2. Each control tick the
simulator can report the ZMP measured from the ankle force/torque sensors, the
support polygon of the soles in contact, and whether the robot fell.

What counts as a fall is :class:`hrpstop.sim.failure.FallCriteria`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from hrpstop.constants import CONTROL_DT
from hrpstop.errors import ConfigError, SimulationError
from hrpstop.robots import loading
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.measurement import Measurement
from hrpstop.sim.failure import FallCriteria, environment_pairs_reason
from hrpstop.sim.feet_reading import FeetReader, FeetReading, foot_zmp_array
from hrpstop.sim.sensing import FeetSensing, convex_hull_vertices, polygon_margin

__all__ = ["Simulator"]


def _all_finite(values: np.ndarray) -> bool:
    """Whether every value of a 1-D array is finite, as ``np.isfinite(values).all()``.

    A NaN or an infinity makes the sum NaN or infinite, so a finite sum (the usual
    case, and cheaper to get than the element test) proves every value finite; only
    a non-finite sum, which may also be an overflow, needs the element test.
    """
    return math.isfinite(sum(values.tolist())) or bool(np.isfinite(values).all())


class Simulator:
    """A robot in its MuJoCo scene, driven by joint-angle references.

    Args:
        robot: The robot description.
        control_dt: Control period [s]; a whole number of physics steps.
        fall: Fall criteria.
        model: A scene model of this robot to use instead of the default scene
            (e.g. with obstacles or sensors added); it must hold the same robot.
        interpolate: Ramp the joint references linearly over each control period
            (first-order hold) instead of holding each for the whole period.
        ramp_feedforward: With ``interpolate``, ramp the velocity feed-forward
            ``(kv / kp) q̇_ref`` over the period too, from the last tick's to this
            tick's (default), instead of holding it (False, the servo model before
            2026-12-17). Held, it steps by ``kv Δq̇_ref`` at every tick; on a robot
            whose torque limits bind (iCub's 24 N m ankles) the steps saturate the
            servos (models/icub/NOTES.md).
        spec: The :class:`mujoco.MjSpec` ``model`` was compiled from, for
            :meth:`scene_xml` (default: the robot's plain scene, rebuilt).
    """

    def __init__(
        self,
        robot: RobotDescription,
        control_dt: float = CONTROL_DT,
        fall: FallCriteria | None = None,
        model: mujoco.MjModel | None = None,
        interpolate: bool = True,
        spec: mujoco.MjSpec | None = None,
        ramp_feedforward: bool = True,
    ) -> None:
        self.robot = robot
        self.scene_spec = spec
        self.interpolate = interpolate
        self.ramp_feedforward = ramp_feedforward
        self._last_refs: np.ndarray | None = None
        self._last_feed: np.ndarray | None = None  # the ramp's starting feed-forward [rad]
        self.model = loading.mujoco_model(robot) if model is None else model
        self.data = mujoco.MjData(self.model)
        self.mapping = loading.joint_mapping(robot)
        self.sensing = FeetSensing.from_model(self.model)
        self.fall = FallCriteria() if fall is None else fall
        physics_dt = float(self.model.opt.timestep)
        n_sub = control_dt / physics_dt
        if abs(n_sub - round(n_sub)) > 1e-9 or round(n_sub) < 1:
            raise ConfigError(
                f"control_dt={control_dt} s must be a whole multiple of the physics step "
                f"{physics_dt} s"
            )
        self.n_substeps = round(n_sub)
        # The interpolation's fraction of the period at each substep, i / n, as a column;
        # and step's work buffer for the servo inputs of every substep [rad].
        n = self.n_substeps
        self._substep_fractions = np.array([[i / n] for i in range(1, n + 1)])
        self._substep_inputs = np.empty((n, self.model.nu))
        self.control_dt = control_dt
        actuated = [
            self.model.joint(int(self.model.actuator_trnid[a, 0])).name
            for a in range(self.model.nu)
        ]
        if tuple(actuated) != tuple(robot.joint_names):
            raise SimulationError(
                f"robot {robot.name!r}: actuator order {actuated} differs from joint_names"
            )
        self._base_body = self.model.body(robot.base_body).id
        self._joint_qpos_adr = self.model.jnt_qposadr[self.model.actuator_trnid[:, 0]]
        self._sole_geoms = {self.model.geom(f.sole_geom).id for f in robot.feet}
        self._nominal_base_height = robot.base_height
        self._kv_over_kp = np.array([g.kv / g.kp for g in robot.servo_gains])
        self._no_feed = np.zeros(self.model.nu)  # the feed-forward without rate references
        self._environment = self.sensing.environment_geom_ids
        self._feet = FeetReader(self.model, robot, self._environment)

    def reset(self, q: np.ndarray) -> None:
        """Put the robot at Pinocchio configuration ``q``, at rest, servos holding it."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.mapping.q_to_qpos(q)
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)
        self.data.ctrl[:] = self.joint_angles()
        self._last_refs = None
        self._last_feed = None

    def joint_angles(self) -> np.ndarray:
        """Measured actuated joint angles in ``robot.joint_names`` order [rad]."""
        return self.data.qpos[self._joint_qpos_adr]  # indexing by an array copies

    def step(self, joint_refs: np.ndarray, joint_velocity_refs: np.ndarray | None = None) -> None:
        """Send joint-angle (and optionally rate) references and advance one control period.

        MuJoCo's position servo applies ``kp (ctrl - q) - kv q̇``; sending
        ``ctrl = q_ref + (kv / kp) q̇_ref`` makes it the PD servo with velocity
        feed-forward of a real robot, ``kp (q_ref - q) + kv (q̇_ref - q̇)``, so moving
        joints do not lag their references by ``kv q̇ / kp``.
        """
        refs = np.asarray(joint_refs, dtype=float)
        if refs.shape != self._no_feed.shape or not _all_finite(refs):
            raise SimulationError(
                f"joint references must be {self.model.nu} finite angles; got shape {refs.shape}"
            )
        feed = self._no_feed
        if joint_velocity_refs is not None:
            feed = self._kv_over_kp * np.asarray(joint_velocity_refs, dtype=float)
        model, data = self.model, self.data
        ctrl = data.ctrl  # the servo inputs, written in place below
        if not self.interpolate or self._last_refs is None:
            np.add(refs, feed, out=ctrl)
            mujoco.mj_step(model, data, nstep=self.n_substeps)
        elif self.ramp_feedforward:
            # The whole servo input ramps: reference and feed-forward together,
            # ctrl = start + (end - start) (i / n) at substep i.
            start = self._last_refs + (
                self._no_feed if self._last_feed is None else self._last_feed
            )
            inputs = self._substep_inputs  # (n, nu): row i - 1 for substep i
            np.multiply((refs + feed) - start, self._substep_fractions, out=inputs)
            np.add(start, inputs, out=inputs)
            for row in inputs:
                ctrl[:] = row
                mujoco.mj_step(model, data)
        else:
            # First-order hold: the reference moves from the last one to the new one over
            # the period, instead of jumping at its start. With the jump (zero-order hold)
            # a stiff servo sees a sawtooth error of amplitude q̇ · control_dt each period,
            # which on kairo's legs (kp 30000) makes the ground force swing between about
            # 650 N and 250 N within every 5 ms (and the end-of-period F/T sample reads
            # the low end). ctrl = last + (refs - last) (i / n) + feed at substep i.
            last = self._last_refs
            inputs = self._substep_inputs
            np.multiply(refs - last, self._substep_fractions, out=inputs)
            np.add(last, inputs, out=inputs)
            np.add(inputs, feed, out=inputs)
            for row in inputs:
                ctrl[:] = row
                mujoco.mj_step(model, data)
        self._last_refs = refs.copy()
        self._last_feed = feed  # a fresh array each tick (or the shared zeros): no copy
        if not _all_finite(data.qacc):
            raise SimulationError(f"the physics diverged at t={data.time:.3f} s")

    @property
    def joint_refs(self) -> np.ndarray | None:
        """The references [rad] of the last step (the ramp's start in the next), None before."""
        return None if self._last_refs is None else self._last_refs.copy()

    def scene_xml(self) -> str:
        """The simulated scene as MJCF (:func:`hrpstop.sim.scene_file.scene_xml`)."""
        from hrpstop.robots.scene import build_scene_spec
        from hrpstop.sim.scene_file import scene_xml

        spec = self.scene_spec
        return scene_xml(
            self.model, build_scene_spec(self.robot.mjcf_path) if spec is None else spec
        )

    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return float(self.data.time)

    def _read_feet(self) -> FeetReading:
        """This tick's foot quantities in plain floats (:class:`FeetReader`)."""
        return self._feet.read(self.data)

    def _feet_fast(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Ground force in world (2, 3), per-foot ZMP (2, 2), contact (2,), corners (2, 4, 2).

        :meth:`_read_feet` as arrays, the form :meth:`_reference_feet` returns.
        """
        feet = self._read_feet()
        return (
            np.array(feet.force),
            foot_zmp_array(feet.zmp),
            np.array(feet.contact),
            np.array(feet.corners),
        )

    def _reference_feet(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What :meth:`_feet_fast` computes, through :class:`~hrpstop.sim.sensing.FeetSensing`."""
        meas = self.sensing.measure(self.data)
        contact = self.sensing.soles_in_contact(self.model, self.data)
        return (
            meas.force_in_world,
            meas.zmp_in_world,
            contact,
            self.sensing.sole_corners_in_world(self.data),
        )

    def _gyro(self) -> np.ndarray:
        """Angular velocity of the waist in its own frame [rad/s] (a perfect gyro)."""
        vel = np.empty(6)  # mj_objectVelocity writes all six
        mujoco.mj_objectVelocity(
            self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, self._base_body, vel, 1
        )
        return vel[:3]

    def measure(self) -> Measurement:
        """Read the sensors and the contact state."""
        d = self.data
        feet = self._read_feet()
        left, right = feet.contact
        if left and right:
            vertices = convex_hull_vertices(feet.corners[0] + feet.corners[1])
        elif left or right:
            vertices = feet.corners[0 if left else 1]  # a box sole's corners are already CCW
        else:
            vertices = []
        polygon = np.array(vertices, dtype=float).reshape(-1, 2)
        # Combine only the feet that touch the floor: a swinging foot's sensor reads
        # the foot's own inertia, which is not a ground reaction. The sums start at
        # 0.0 as NumPy's do (sum(w z) / sum(w) over the loaded feet).
        weight_sum = moment_x = moment_y = 0.0
        loaded = False
        for on, force, foot_zmp in zip(feet.contact, feet.force, feet.zmp, strict=True):
            w = force[2]
            if on and w > 0 and foot_zmp is not None:
                zx, zy = foot_zmp
                if math.isfinite(zx) and math.isfinite(zy):
                    loaded = True
                    moment_x += w * zx
                    moment_y += w * zy
                    weight_sum += w
        if loaded:
            zmp_x, zmp_y = moment_x / weight_sum, moment_y / weight_sum
        else:
            zmp_x = zmp_y = math.nan
        finite = math.isfinite(zmp_x) and math.isfinite(zmp_y)
        if len(vertices) >= 3 and finite:
            margin = polygon_margin(zmp_x, zmp_y, vertices)
        else:
            margin = -math.inf if len(vertices) < 3 else math.nan
        body = self._base_body
        base_pos = d.xpos[body].copy()
        cos_tilt = float(d.xmat[body, 8])  # world z of the waist's z axis
        tilt = float(np.arccos(min(max(cos_tilt, -1.0), 1.0)))
        reason = self.fall.base_reason(base_pos[2], self._nominal_base_height, tilt)
        if reason is None:
            reason = environment_pairs_reason(
                self.model, feet.contact_pairs, self._environment, self._sole_geoms
            )
        return Measurement(
            time=float(d.time),
            zmp_in_world=np.array([zmp_x, zmp_y]),
            foot_zmp_in_world=foot_zmp_array(feet.zmp),
            normal_force=np.array([feet.force[0][2], feet.force[1][2]]),
            in_contact=np.array(feet.contact),
            support_polygon_in_world=polygon,
            support_margin=margin,
            com_in_world=d.subtree_com[0].copy(),
            base_position_in_world=base_pos,
            base_tilt=tilt,
            fell=reason is not None,
            fall_reason=reason,
            base_orientation_in_world=d.xquat[self._base_body].copy(),  # wxyz (MuJoCo's order)
            base_angular_velocity_in_base=self._gyro(),
            joint_angles=self.joint_angles(),
        )

    # ---- snapshots (sweeps restart trials from a saved tick) -----------------------------
    def snapshot(self) -> np.ndarray:
        """The full integration state (MuJoCo ``mjSTATE_INTEGRATION``), for :meth:`restore`."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        # The interpolation's starting reference and feed-forward are part of the state
        # too (NaN: none).
        none = np.full(self.model.nu, np.nan)
        last = none if self._last_refs is None else self._last_refs
        feed = none if self._last_feed is None else self._last_feed
        return np.concatenate([state, last, feed])

    def restore(self, state: np.ndarray) -> None:
        """Return to a :meth:`snapshot`; the physics continues exactly as it would have."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        size = mujoco.mj_stateSize(self.model, spec)
        nu = self.model.nu
        if state.shape != (size + 2 * nu,):
            raise SimulationError(
                f"snapshot of shape {state.shape} does not fit this model ({size + 2 * nu} values)"
            )
        mujoco.mj_setState(self.model, self.data, state[:size], spec)
        last, feed = state[size : size + nu], state[size + nu :]
        self._last_refs = None if np.isnan(last).any() else last.copy()
        self._last_feed = None if np.isnan(feed).any() else feed.copy()
        mujoco.mj_forward(self.model, self.data)
