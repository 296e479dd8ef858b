"""Wrap a robot MJCF into a simulation scene: floor, light, 1 ms physics, gravity.

Robot files hold only the robot, so that Pinocchio and other tools load them
unchanged; the floor exists only in the scene.
"""

from __future__ import annotations

from pathlib import Path

import mujoco

from hrpstop.constants import GRAVITY
from hrpstop.errors import RobotError
from hrpstop.robots import names

__all__ = ["GRAVITY", "PHYSICS_DT", "build_scene", "build_scene_spec"]

PHYSICS_DT = 0.001  # [s] physics step of every hrpstop scene
FLOOR_FRICTION = 1.0  # sliding friction coefficient


def build_scene_spec(robot: Path | str | mujoco.MjSpec) -> mujoco.MjSpec:
    """A scene spec holding ``robot`` (a path to its MJCF, or a spec) on a flat floor.

    Args:
        robot: the robot MJCF file, or an :class:`mujoco.MjSpec` (modified in place).

    Returns:
        The spec with a floor plane at z = 0, a light, timestep
        :data:`PHYSICS_DT`, gravity -:data:`GRAVITY` along z and the
        ``implicitfast`` integrator.

    Raises:
        RobotError: if the robot file is missing or not valid MJCF.
    """
    if isinstance(robot, mujoco.MjSpec):
        spec = robot
    else:
        path = Path(robot)
        if not path.is_file():
            raise RobotError(f"robot MJCF file {path} does not exist")
        try:
            spec = mujoco.MjSpec.from_file(str(path))
        except ValueError as error:
            raise RobotError(f"cannot read robot MJCF {path}: {error}") from error
    spec.option.timestep = PHYSICS_DT
    spec.option.gravity = [0.0, 0.0, -GRAVITY]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.worldbody.add_geom(
        name=names.FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 0.05],  # infinite plane; 0.05 m grid spacing when drawn
        contype=1,
        conaffinity=0,
        friction=[FLOOR_FRICTION, 0.005, 0.0001],
        rgba=[0.85, 0.85, 0.8, 1.0],
    )
    spec.worldbody.add_light(
        name="sun",
        pos=[0.0, 0.0, 4.0],
        dir=[0.0, 0.0, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
    )
    return spec


def build_scene(robot: Path | str | mujoco.MjSpec) -> mujoco.MjModel:
    """Compile the scene of :func:`build_scene_spec` into a model."""
    spec = build_scene_spec(robot)
    try:
        return spec.compile()
    except ValueError as error:
        raise RobotError(f"cannot compile the scene: {error}") from error
