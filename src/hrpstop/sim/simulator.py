"""MuJoCo simulation of a humanoid under joint position servos, with measurements.

Physics runs at the scene's step (1 ms); the servos receive new joint-angle
references every control period (5 ms), as on HRP-2. Each control tick the
simulator can report the ZMP measured from the ankle force/torque sensors, the
support polygon of the soles in contact, and whether the robot fell.

What counts as a fall is :class:`hrpstop.sim.failure.FallCriteria`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hrpstop.constants import CONTROL_DT
from hrpstop.errors import ConfigError, SimulationError
from hrpstop.robots import loading
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.measurement import Measurement
from hrpstop.sim.failure import FallCriteria, floor_contact_reason
from hrpstop.sim.sensing import FeetSensing, convex_hull, point_margin_in_polygon

__all__ = ["Simulator"]


def _cross(a: list[float], b: list[float]) -> tuple[float, float, float]:
    """The cross product a × b on plain floats (the same sums as the array formula)."""
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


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
        self._floor = self.sensing.floor_geom
        self._sole_geoms = {self.model.geom(f.sole_geom).id for f in robot.feet}
        self._sole_geom_ids = np.array(sorted(self._sole_geoms))
        self._nominal_base_height = robot.base_height
        self._kv_over_kp = np.array([g.kv / g.kp for g in robot.servo_gains])
        self._no_feed = np.zeros(self.model.nu)  # the feed-forward without rate references
        self._fast = self._fast_tables()

    def _fast_tables(self) -> dict:
        """Ids and constants of :meth:`_feet_fast`, read once (as FeetSensing reads them)."""
        from hrpstop.sim.sensing import MIN_NORMAL_FORCE

        m = self.model
        ft = [m.site(f.ankle_ft_site).id for f in self.robot.feet]
        bodies = [m.body(f.foot_body).id for f in self.robot.feet]
        sole_geom = np.array([m.geom(f.sole_geom).id for f in self.robot.feet])
        f_adr = [int(m.sensor(f.force_sensor).adr[0]) for f in self.robot.feet]
        t_adr = [int(m.sensor(f.torque_sensor).adr[0]) for f in self.robot.feet]
        signs = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1]], dtype=float)
        return {
            "ft_site": np.array(ft),
            "sole_site": np.array([m.site(f.sole_site).id for f in self.robot.feet]),
            "force_idx": np.concatenate([np.arange(a, a + 3) for a in f_adr]),
            "torque_idx": np.concatenate([np.arange(a, a + 3) for a in t_adr]),
            "foot_mass": np.array([m.body_subtreemass[b] for b in bodies]),
            "com_in_sensor": [  # per foot, plain floats (see _feet_fast)
                (m.body_ipos[b] - m.site_pos[s]).tolist() for b, s in zip(bodies, ft, strict=True)
            ],
            "gravity": float(np.linalg.norm(m.opt.gravity)),
            "sole_geom": sole_geom,
            "sole_geom_list": sole_geom.tolist(),
            "corner_local": signs[None] * m.geom_size[sole_geom][:, None, :],  # (2, 4, 3)
            "floor": self.sensing.floor_geom,
            "wrench": np.zeros(6),
            "min_normal": MIN_NORMAL_FORCE,
        }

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
        adr = self.model.jnt_qposadr[self.model.actuator_trnid[:, 0]]
        return self.data.qpos[adr].copy()

    def step(self, joint_refs: np.ndarray, joint_velocity_refs: np.ndarray | None = None) -> None:
        """Send joint-angle (and optionally rate) references and advance one control period.

        MuJoCo's position servo applies ``kp (ctrl - q) - kv q̇``; sending
        ``ctrl = q_ref + (kv / kp) q̇_ref`` makes it the PD servo with velocity
        feed-forward of a real robot, ``kp (q_ref - q) + kv (q̇_ref - q̇)``, so moving
        joints do not lag their references by ``kv q̇ / kp``.
        """
        refs = np.asarray(joint_refs, dtype=float)
        if refs.shape != (self.model.nu,) or not np.all(np.isfinite(refs)):
            raise SimulationError(
                f"joint references must be {self.model.nu} finite angles; got shape {refs.shape}"
            )
        feed = self._no_feed
        if joint_velocity_refs is not None:
            feed = self._kv_over_kp * np.asarray(joint_velocity_refs, dtype=float)
        if not self.interpolate or self._last_refs is None:
            self.data.ctrl[:] = refs + feed
            mujoco.mj_step(self.model, self.data, nstep=self.n_substeps)
        elif self.ramp_feedforward:
            # The whole servo input ramps: reference and feed-forward together.
            start = self._last_refs + (
                self._no_feed if self._last_feed is None else self._last_feed
            )
            end = refs + feed
            n = self.n_substeps
            for i in range(1, n + 1):
                self.data.ctrl[:] = start + (end - start) * (i / n)
                mujoco.mj_step(self.model, self.data)
        else:
            # First-order hold: the reference moves from the last one to the new one over
            # the period, instead of jumping at its start. With the jump (zero-order hold)
            # a stiff servo sees a sawtooth error of amplitude q̇ · control_dt each period,
            # which on kairo's legs (kp 30000) makes the ground force swing between about
            # 650 N and 250 N within every 5 ms (and the end-of-period F/T sample reads
            # the low end).
            last = self._last_refs
            n = self.n_substeps
            for i in range(1, n + 1):
                self.data.ctrl[:] = last + (refs - last) * (i / n) + feed
                mujoco.mj_step(self.model, self.data)
        self._last_refs = refs.copy()
        self._last_feed = feed  # a fresh array each tick (or the shared zeros): no copy
        if not np.all(np.isfinite(self.data.qacc)):
            raise SimulationError(f"the physics diverged at t={self.data.time:.3f} s")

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

    def _illegal_contact(self) -> str | None:
        return floor_contact_reason(self.model, self.data, self._floor, self._sole_geom_ids)

    def _feet_fast(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Ground force in world (2, 3), per-foot ZMP (2, 2), contact (2,), corners (2, 4, 2).

        The same quantities as :class:`~hrpstop.sim.sensing.FeetSensing` computes
        (a test holds them equal to 1e-12), in a handful of array operations: the
        measurement runs every 5 ms tick and was half of the closed loop's cost.
        """
        d = self.data
        f = self._fast
        rot = d.site_xmat[f["ft_site"]].reshape(2, 3, 3)  # site -> world
        sensed_f = d.sensordata[f["force_idx"]].reshape(2, 3)
        sensed_t = d.sensordata[f["torque_idx"]].reshape(2, 3)
        weight = f["foot_mass"][:, None] * (-f["gravity"]) * rot[:, 2, :]  # (2, 3) in site
        force_s = -sensed_f - weight
        # The cross products on plain floats: a handful of sums, cheaper than array calls.
        torque_s = -sensed_t - np.array(
            [_cross(c, w) for c, w in zip(f["com_in_sensor"], weight.tolist(), strict=True)]
        )
        force_w = np.einsum("kij,kj->ki", rot, force_s)
        torque_w = np.einsum("kij,kj->ki", rot, torque_s)
        pos = d.site_xpos[f["ft_site"]].tolist()
        z0 = d.site_xpos[f["sole_site"], 2].tolist()
        zmp = np.full((2, 2), np.nan)
        for k, (force, torque) in enumerate(zip(force_w.tolist(), torque_w.tolist(), strict=True)):
            moment = _cross(pos[k], force)
            tau_x, tau_y = torque[0] + moment[0], torque[1] + moment[1]
            fz = force[2]
            if fz > 0:
                zmp[k] = ((z0[k] * force[0] - tau_y) / fz, (tau_x + z0[k] * force[1]) / fz)
        normal = [0.0, 0.0]
        ncon = d.ncon
        if ncon:
            floor, wrench, soles = f["floor"], f["wrench"], f["sole_geom_list"]
            for i, (g1, g2) in enumerate(
                zip(d.contact.geom1[:ncon].tolist(), d.contact.geom2[:ncon].tolist(), strict=True)
            ):
                other = g2 if g1 == floor else g1 if g2 == floor else None
                if other in soles:
                    mujoco.mj_contactForce(self.model, d, i, wrench)
                    normal[soles.index(other)] += float(wrench[0])
        contact = np.array(normal) >= f["min_normal"]
        grot = d.geom_xmat[f["sole_geom"]].reshape(2, 3, 3)
        corners = d.geom_xpos[f["sole_geom"]][:, None, :2] + np.einsum(
            "kij,knj->kni", grot[:, :2, :], f["corner_local"]
        )
        return force_w, zmp, contact, corners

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
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(
            self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, self._base_body, vel, 1
        )
        return vel[:3]

    def measure(self) -> Measurement:
        """Read the sensors and the contact state."""
        d = self.data
        force_w, foot_zmp, contact, corners = self._feet_fast()
        if contact.all():
            polygon = convex_hull(corners.reshape(-1, 2))
        elif contact.any():
            polygon = corners[int(np.argmax(contact))]  # a box sole's corners are already CCW
        else:
            polygon = np.empty((0, 2))
        # Combine only the feet that touch the floor: a swinging foot's sensor reads
        # the foot's own inertia, which is not a ground reaction.
        fz = force_w[:, 2]
        loaded = contact & (fz > 0) & np.all(np.isfinite(foot_zmp), axis=1)
        if loaded.any():
            w = fz[loaded]
            zmp = (w[:, None] * foot_zmp[loaded]).sum(axis=0) / w.sum()
        else:
            zmp = np.full(2, np.nan)
        if polygon.shape[0] >= 3 and np.all(np.isfinite(zmp)):
            margin = point_margin_in_polygon(zmp, polygon)
        else:
            margin = -np.inf if polygon.shape[0] < 3 else float("nan")
        base_pos = d.xpos[self._base_body].copy()
        zaxis = d.xmat[self._base_body].reshape(3, 3)[:, 2]
        tilt = float(np.arccos(np.clip(zaxis[2], -1.0, 1.0)))
        reason = self.fall.base_reason(base_pos[2], self._nominal_base_height, tilt)
        if reason is None:
            reason = self._illegal_contact()
        return Measurement(
            time=float(d.time),
            zmp_in_world=zmp,
            foot_zmp_in_world=foot_zmp,
            normal_force=fz.copy(),
            in_contact=contact,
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
