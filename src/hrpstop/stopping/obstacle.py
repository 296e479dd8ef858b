"""An obstacle ahead of the walking robot, and the rangefinder that sees it.

:func:`obstacle_scene` adds to the robot's scene (:func:`build_scene_spec`) a box
on a mocap body and a MuJoCo rangefinder on a site of the torso looking forward
and slightly down. The box either stands in the path from the start
(``appear_at=0``) or is moved there at ``appear_at`` seconds (a person stepping
in). :class:`ObstacleWatcher` moves it, fires the stop when the measured range
drops below the threshold, and tracks contact and clearance (the smallest
distance between any robot geom and the box).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from hrpstop.errors import ConfigError, RobotError, check_finite
from hrpstop.robots.description import RobotDescription
from hrpstop.robots.scene import build_scene_spec
from hrpstop.stopping.injector import RangeTrigger

__all__ = [
    "OBSTACLE_BODY",
    "OBSTACLE_GEOM",
    "RANGE_SENSOR",
    "RANGE_SITE",
    "ObstacleSpec",
    "ObstacleWatcher",
    "obstacle_scene",
    "obstacle_scene_spec",
]

OBSTACLE_BODY = "obstacle"
OBSTACLE_GEOM = "obstacle_box"
RANGE_SITE = "obstacle_range_site"
RANGE_SENSOR = "obstacle_range"
_HIDDEN = np.array([1000.0, 0.0, 50.0])  # [m] where the box waits before it appears
_LIFT = 0.002  # [m] gap under the box, so that it never touches the floor


@dataclass(frozen=True)
class ObstacleSpec:
    """An obstacle ahead and the sensor that sees it.

    Attributes:
        appear_at: Plan-clock time it appears [s]; 0: it stands there from the start.
        distance: From the waist (base) to the box's near face, along x, when it
            appears [m].
        threshold: Range reading below which the stop is commanded [m].
        size: Full box size (depth x, width y, height z) [m].
        sensor_pitch: Rangefinder tilt below horizontal [rad].
        sensor_offset: Site position in the torso body frame [m].
    """

    appear_at: float = 0.0  # [s]
    distance: float = 1.0  # [m]
    threshold: float = 0.8  # [m]
    size: tuple[float, float, float] = (0.1, 0.8, 1.6)  # [m]
    sensor_pitch: float = math.radians(10.0)  # [rad]
    sensor_offset: tuple[float, float, float] = (0.12, 0.0, 0.1)  # [m]

    def __post_init__(self) -> None:
        check_finite("obstacle appear_at", self.appear_at)
        check_finite("obstacle distance", self.distance)
        check_finite("obstacle range threshold", self.threshold)
        check_finite("obstacle size", self.size)
        check_finite("sensor pitch", self.sensor_pitch)
        if self.appear_at < 0:
            raise ConfigError(
                f"obstacle appear_at={self.appear_at} s; valid: >= 0 s on the plan clock "
                "(0: the obstacle stands there from the start)"
            )
        if not 0.2 <= self.distance <= 10.0:
            raise ConfigError(
                f"obstacle distance={self.distance} m; valid: [0.2, 10] m ahead of the waist "
                "(closer would overlap the robot)"
            )
        if not 0.0 < self.threshold <= 5.0:
            raise ConfigError(f"range threshold={self.threshold} m; valid: (0, 5] m")
        if len(self.size) != 3 or min(self.size) <= 0:
            raise ConfigError(f"obstacle size={self.size}; valid: three lengths > 0 [m]")
        if not 0.0 <= self.sensor_pitch < math.pi / 2:
            raise ConfigError(f"sensor_pitch={self.sensor_pitch} rad; valid: [0, pi/2) rad")


def _place(spec: ObstacleSpec, waist_x: float) -> np.ndarray:
    return np.array([waist_x + spec.distance + spec.size[0] / 2, 0.0, spec.size[2] / 2 + _LIFT])


def obstacle_scene(robot: RobotDescription, spec: ObstacleSpec) -> mujoco.MjModel:
    """The robot's scene with the obstacle box (mocap body) and the rangefinder."""
    scene = obstacle_scene_spec(robot, spec)
    try:
        return scene.compile()
    except ValueError as error:
        raise RobotError(f"cannot compile the obstacle scene: {error}") from error


def obstacle_scene_spec(robot: RobotDescription, spec: ObstacleSpec) -> mujoco.MjSpec:
    """The spec of :func:`obstacle_scene` (uncompiled)."""
    scene = build_scene_spec(robot.mjcf_path)
    start = _place(spec, 0.0) if spec.appear_at == 0 else _HIDDEN
    body = scene.worldbody.add_body(name=OBSTACLE_BODY, mocap=True, pos=start.tolist())
    body.add_geom(
        name=OBSTACLE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[s / 2 for s in spec.size],
        rgba=[0.9, 0.5, 0.1, 1.0],
        contype=1,
        conaffinity=1,
    )
    torso = scene.body(robot.torso_body)
    if torso is None:
        raise RobotError(f"robot {robot.name!r} has no torso body {robot.torso_body!r}")
    # The rangefinder looks along the site's +z: turn z to forward, then down by the pitch.
    quat_wxyz = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat_wxyz, np.array([0.0, 1.0, 0.0]), math.pi / 2 + spec.sensor_pitch)
    torso.add_site(name=RANGE_SITE, pos=list(spec.sensor_offset), quat=quat_wxyz.tolist())
    sensor = scene.add_sensor(
        name=RANGE_SENSOR,
        type=mujoco.mjtSensor.mjSENS_RANGEFINDER,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=RANGE_SITE,
    )
    # MuJoCo 4: intprm[0] is the bit set of ray data to output; the distance only.
    sensor.intprm = [1 << int(mujoco.mjtRayDataField.mjRAYDATA_DIST), 0, 0]
    return scene


class ObstacleWatcher:
    """Moves the obstacle in, fires the stop on the range reading, tracks clearance.

    Args:
        session: The running :class:`hrpstop.runs.stop_run.Session` (obstacle scene).
        spec: The obstacle.
        plan: The plan being walked (for the report).
    """

    def __init__(self, session: Any, spec: ObstacleSpec, plan: Any) -> None:
        m = session.sim.model
        self.spec = spec
        self.range = RangeTrigger(RANGE_SENSOR, spec.threshold)
        self._mocap = int(m.body_mocapid[m.body(OBSTACLE_BODY).id])
        self._geom = m.geom(OBSTACLE_GEOM).id
        robot_bodies = {b for b in range(1, m.nbody) if b != m.body(OBSTACLE_BODY).id}
        self._robot_geoms = [g for g in range(m.ngeom) if int(m.geom_bodyid[g]) in robot_bodies]
        self.appeared = spec.appear_at == 0
        self.face_x = float(_place(spec, 0.0)[0] - spec.size[0] / 2) if self.appeared else None
        self.touched = False
        self.touch_time: float | None = None
        self.clearance = math.inf
        self.clearance_at_end = math.inf
        self._fromto = np.zeros(6)

    def trigger(self, session: Any, out: Any, meas: Any) -> bool:
        """The stop trigger: the rangefinder reads below the threshold."""
        return self.appeared and self.range(session, out, meas)

    def _distance(self, session: Any) -> float:
        m, d = session.sim.model, session.sim.data
        best = math.inf
        for g in self._robot_geoms:
            dist = mujoco.mj_geomDistance(m, d, g, self._geom, 1.0, self._fromto)
            best = min(best, dist)
        return best

    def hook(self, session: Any, out: Any, meas: Any) -> str | None:
        """Per tick: bring the box in at its time; contacts and clearance."""
        d = session.sim.data
        text = None
        if not self.appeared and out.time + 1e-9 >= self.spec.appear_at:
            waist_x = float(meas.base_position_in_world[0])
            pos = _place(self.spec, waist_x)
            d.mocap_pos[self._mocap] = pos
            mujoco.mj_kinematics(session.sim.model, d)
            self.appeared = True
            self.face_x = float(pos[0] - self.spec.size[0] / 2)
            text = (
                f"obstacle appears {self.spec.distance:.2f} m ahead (face at x={self.face_x:.3f} m)"
            )
        if not self.appeared:
            return None
        for i in range(d.ncon):
            c = d.contact[i]
            if self._geom in (int(c.geom1), int(c.geom2)) and not self.touched:
                self.touched, self.touch_time = True, out.time
                text = "robot touched the obstacle"
        dist = self._distance(session)
        self.clearance = min(self.clearance, dist)
        self.clearance_at_end = dist
        return text

    def report(self, run: Any) -> dict[str, Any]:
        """Obstacle facts for the trial result."""
        metrics = run.metrics
        return {
            "appear_at": self.spec.appear_at,
            "distance": self.spec.distance,
            "threshold": self.spec.threshold,
            "face_x": self.face_x,
            "range_at_command": self.range.fired_range,
            "seen": self.range.fired_range is not None,
            "touched": self.touched,
            "touch_time": self.touch_time,
            "min_clearance": self.clearance if math.isfinite(self.clearance) else None,
            "final_clearance": (
                self.clearance_at_end if math.isfinite(self.clearance_at_end) else None
            ),
            "rested_before_touching": bool(
                metrics.commanded and metrics.at_rest and not self.touched
            ),
        }
