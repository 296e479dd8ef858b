"""Disturbances for robustness trials: pushes, model error, sensor noise and delay, floor.

A :class:`Disturbance` is a frozen, seeded description recorded with each trial:

* ``push``: an impulse [N s] at the waist, in a horizontal direction [rad]
  (0 = forward, π/2 = to the left), applied as a constant force over
  ``push_duration`` starting ``push_time`` after the reference instant (the stop
  command, or the start of the walk);
* ``mass_error``: every link's mass scaled by ``1 + mass_error`` and its CoM
  shifted by ``com_error`` [m] along the link's x axis, in the simulated robot
  only (the controller keeps its nominal model);
* ``ft_noise`` [N] and ``ft_delay`` [s]: Gaussian noise on the measured vertical
  forces, ``ft_noise`` · 1e-3 [m/N]-scaled noise on the CoPs, and a delay of the
  force/torque-derived measurements by a whole number of control ticks;
* ``friction``: the floor's sliding friction coefficient (the floor is given
  the higher geom priority, so this is the sole-floor contact's coefficient);
* ``floor_tilt`` [rad] about the world y axis (positive: the floor rises ahead);
* ``step_height`` [m]: a step of that height ``step_at`` [m] ahead of the start. Up
  (positive): a platform from ``step_at`` on. Down (negative): the robot starts on a
  platform that ends at ``step_at``, the floor |step_height| below it. The platform is of
  the floor's material (its friction included) and lies on the tilted floor.

:func:`parse_disturbance` reads ``"push=40,push_dir=0,push_time=0.1,friction=0.6"``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections import deque
from dataclasses import dataclass

import mujoco
import numpy as np

from hrpstop.errors import ConfigError, check_finite
from hrpstop.robots import names
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.measurement import Measurement

__all__ = ["PLATFORM_GEOM", "Disturbance", "DisturbanceState", "parse_disturbance"]

PLATFORM_GEOM = "step"  # the step_height platform's geom


@dataclass(frozen=True)
class Disturbance:
    """One trial's disturbances (all zero/nominal by default)."""

    push: float = 0.0  # [N s] impulse at the waist
    push_dir: float = 0.0  # [rad] direction in the horizontal plane, 0 = forward (+x)
    push_time: float = 0.0  # [s] after the reference instant
    push_duration: float = 0.1  # [s]
    mass_error: float = 0.0  # [1] relative link-mass error of the simulated robot
    com_error: float = 0.0  # [m] link CoM shift of the simulated robot
    ft_noise: float = 0.0  # [N] std of the force noise
    ft_delay: float = 0.0  # [s] delay of the F/T-derived measurements
    friction: float = 1.0  # [1] floor sliding friction
    floor_tilt: float = 0.0  # [rad] about world y
    step_height: float = 0.0  # [m] platform height
    step_at: float = 0.5  # [m] where the platform starts (x)
    seed: int = 0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if f.name != "seed":
                check_finite(f.name, getattr(self, f.name))
        bounds = {
            "push": (0.0, 200.0),
            "push_duration": (0.005, 1.0),
            "mass_error": (-0.5, 0.5),
            "com_error": (-0.05, 0.05),
            "ft_noise": (0.0, 200.0),
            "ft_delay": (0.0, 0.1),
            "friction": (0.05, 2.0),
            "floor_tilt": (-0.2, 0.2),
            "step_height": (-0.05, 0.05),
        }
        for key, (lo, hi) in bounds.items():
            value = getattr(self, key)
            if not lo <= value <= hi:
                raise ConfigError(
                    f"disturbance {key}={value} is outside the valid range [{lo}, {hi}]"
                )
        if not isinstance(self.seed, int) or isinstance(self.seed, bool):
            raise ConfigError(f"disturbance seed={self.seed!r} must be an integer")

    def to_dict(self) -> dict[str, float]:
        """The parameters as a plain dict (recorded with each trial)."""
        return dataclasses.asdict(self)

    @property
    def changes_model(self) -> bool:
        """Whether the simulated model differs from the nominal scene."""
        return any(
            (
                self.mass_error,
                self.com_error,
                self.friction != 1.0,
                self.floor_tilt,
                self.step_height,
            )
        )

    def scene_spec(self, robot: RobotDescription) -> mujoco.MjSpec:
        """The spec of the simulated scene: the robot's, with the floor tilted and the step.

        The model error, friction and priority are set on the compiled model
        (:meth:`scene_model`), not here.
        """
        from hrpstop.robots.scene import build_scene_spec

        spec = build_scene_spec(robot.mjcf_path)
        floor = spec.geom(names.FLOOR_GEOM)
        half = -0.5 * self.floor_tilt  # rotate about -y so the floor rises towards +x
        tilt = [math.cos(half), 0.0, math.sin(half), 0.0]
        cos_t, sin_t = math.cos(self.floor_tilt), math.sin(self.floor_tilt)

        def on_the_floor(x: float, z: float) -> list[float]:
            """A point (x, 0, z) of the untilted scene on the tilted floor [m]."""
            return [cos_t * x - sin_t * z, 0.0, sin_t * x + cos_t * z]

        if self.floor_tilt:
            floor.quat = tilt
        if self.step_height:
            h = abs(self.step_height)
            if self.step_height > 0:  # up: the platform starts at step_at
                centre_x, centre_z = self.step_at + 2.0, h / 2.0
            else:  # down: the robot starts on the platform, the floor h below
                centre_x, centre_z = self.step_at - 2.0, -h / 2.0
                floor.pos = on_the_floor(0.0, -h)
            spec.worldbody.add_geom(
                name=PLATFORM_GEOM,
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[2.0, 2.0, h / 2.0],
                pos=on_the_floor(centre_x, centre_z),
                quat=tilt,
                contype=floor.contype,
                conaffinity=floor.conaffinity,
                friction=floor.friction,
                solref=floor.solref,
                solimp=floor.solimp,
                rgba=[0.7, 0.7, 0.6, 1.0],
            )
        return spec

    def scene_model(self, robot: RobotDescription) -> mujoco.MjModel:
        """The simulated scene with the model error and floor changes applied."""
        from hrpstop.robots.loading import mujoco_model

        if self.floor_tilt or self.step_height:
            model = self.scene_spec(robot).compile()
        else:
            model = copy.deepcopy(mujoco_model(robot))
        # MuJoCo mixes the friction of two geoms of equal priority by taking the larger
        # one, so with the soles at 1.0 a lower floor friction would do nothing: give
        # the floor (and the platform) the higher priority so that its friction is the
        # contact's.
        priority = int(model.geom_priority.max()) + 1
        for name in (names.FLOOR_GEOM, PLATFORM_GEOM):
            geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
            if geom >= 0:
                model.geom_friction[geom, 0] = self.friction
                model.geom_priority[geom] = priority
        if self.mass_error or self.com_error:
            for b in range(1, model.nbody):
                model.body_mass[b] *= 1.0 + self.mass_error
                model.body_inertia[b] *= 1.0 + self.mass_error
                model.body_ipos[b, 0] += self.com_error
            mujoco.mj_setConst(model, mujoco.MjData(model))
        return model


def parse_disturbance(text: str) -> Disturbance:
    """Parse ``"key=value,key=value"`` into a :class:`Disturbance`.

    Raises:
        ConfigError: On a malformed item, an unknown key or a bad value; the
            message lists the valid keys.
    """
    valid = [f.name for f in dataclasses.fields(Disturbance)]
    values: dict[str, float | int] = {}
    text = text.strip()
    if not text:
        return Disturbance()
    for item in text.split(","):
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(
                f"malformed disturbance item {item!r}: expected key=value; keys: {valid}"
            )
        if key not in valid:
            raise ConfigError(f"unknown disturbance key {key!r}; valid keys: {valid}")
        try:
            values[key] = int(raw) if key == "seed" else float(raw)
        except ValueError:
            raise ConfigError(f"disturbance {key}={raw!r} is not a number") from None
    return Disturbance(**values)


class DisturbanceState:
    """Applies a :class:`Disturbance` during a run (pushes, sensor noise and delay).

    Args:
        disturbance: What to apply.
        base_body: MuJoCo id of the waist body.
        control_dt: Control period [s].
    """

    def __init__(self, disturbance: Disturbance, base_body: int, control_dt: float) -> None:
        self.d = disturbance
        self.base_body = base_body
        self.rng = np.random.default_rng(disturbance.seed)
        self.reference_time = 0.0
        self._delay_ticks = round(disturbance.ft_delay / control_dt)
        self._queue: deque[tuple[np.ndarray, np.ndarray, np.ndarray]] = deque()
        self.pushed = 0.0  # impulse applied so far [N s]

    def apply_forces(self, data: mujoco.MjData, time: float, dt: float) -> None:
        """Set the push force on the waist for the coming control period."""
        d = self.d
        data.xfrc_applied[self.base_body, :] = 0.0
        if d.push <= 0.0:
            return
        start = self.reference_time + d.push_time
        overlap = min(time + dt, start + d.push_duration) - max(time, start)
        if overlap <= 0:
            return
        # Constant force over the push, scaled by the part of this period it covers.
        force = d.push / d.push_duration * (overlap / dt)
        data.xfrc_applied[self.base_body, 0] = force * math.cos(d.push_dir)
        data.xfrc_applied[self.base_body, 1] = force * math.sin(d.push_dir)
        self.pushed += force * dt

    def filter(self, meas: Measurement) -> Measurement:
        """Add noise and delay to the force/torque-derived parts of a measurement."""
        d = self.d
        zmp, fz, foot = (
            meas.zmp_in_world.copy(),
            meas.normal_force.copy(),
            meas.foot_zmp_in_world.copy(),
        )
        if d.ft_noise > 0:
            fz = fz + self.rng.normal(0.0, d.ft_noise, 2)
            foot = foot + self.rng.normal(0.0, d.ft_noise * 1e-3, (2, 2))
            zmp = zmp + self.rng.normal(0.0, d.ft_noise * 1e-3, 2)
        if self._delay_ticks:
            self._queue.append((zmp, fz, foot))
            if len(self._queue) > self._delay_ticks:
                zmp, fz, foot = self._queue.popleft()
            else:
                zmp, fz, foot = self._queue[0]
        return dataclasses.replace(meas, zmp_in_world=zmp, normal_force=fz, foot_zmp_in_world=foot)
