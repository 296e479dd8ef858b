"""Robot models: descriptions, the registry, MJCF generation and the engine mapping.

Typical use::

    from hrpstop.robots import get_robot, mujoco_model, new_data, pinocchio_model

    robot = get_robot("kairo")  # or "talos", or "path/to/robot.toml"; see list_robots()
    model = mujoco_model(robot)  # scene: robot on a floor, 1 ms step (cached)
    data = new_data(robot)  # at the half-sitting keyframe
    pin_model = pinocchio_model(robot)
    mapping = joint_mapping(robot)  # qpos/qvel <-> q/v
"""

from hrpstop.robots.description import (
    GaitSuggestion,
    RobotDescription,
    ServoGains,
    SoleGeometry,
)
from hrpstop.robots.loading import joint_mapping, mujoco_model, new_data, pinocchio_model
from hrpstop.robots.mapping import JointMapping
from hrpstop.robots.registry import (
    DEFAULT_ROBOT,
    ENTRY_POINT_GROUP,
    get_robot,
    list_robots,
    register_robot,
    robot_from_file,
)
from hrpstop.robots.scene import build_scene, build_scene_spec

__all__ = [
    "DEFAULT_ROBOT",
    "ENTRY_POINT_GROUP",
    "GaitSuggestion",
    "JointMapping",
    "RobotDescription",
    "ServoGains",
    "SoleGeometry",
    "build_scene",
    "build_scene_spec",
    "get_robot",
    "joint_mapping",
    "list_robots",
    "mujoco_model",
    "new_data",
    "pinocchio_model",
    "register_robot",
    "robot_from_file",
]
