"""``hrpstop robot``: list the robots, describe one, or check a robot file."""

from __future__ import annotations

import argparse
from typing import Any


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``robot list``, ``robot info`` and ``robot check`` commands."""
    p = subparsers.add_parser("robot", help="list the robots, describe one, or check a robot file")
    sub = p.add_subparsers(dest="robot_command", metavar="SUBCOMMAND")
    sub.required = True
    p_list = sub.add_parser("list", help="names of the available robots, default first")
    p_list.add_argument("--json", action="store_true", help="print JSON")
    p_list.set_defaults(func=_list)
    p_info = sub.add_parser("info", help="mass, DoF, height, CoM height and sole of a robot")
    p_info.add_argument("name", help="robot name (see `hrpstop robot list`) or robot .toml file")
    p_info.add_argument("--json", action="store_true", help="print JSON")
    p_info.set_defaults(func=_info)
    p_check = sub.add_parser(
        "check",
        help="convert a robot, compare MuJoCo and Pinocchio frames, mass and CoM, stand it",
    )
    p_check.add_argument("name", help="robot .toml file (or a robot name)")
    p_check.add_argument(
        "--seconds", type=float, default=3.0, help="standing time to simulate [s] (default 3)"
    )
    p_check.add_argument("--json", action="store_true", help="print JSON")
    p_check.set_defaults(func=_check)


def _list(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.robots.registry import list_robots

    robots = list_robots()
    if args.json:
        emit_json(robots)
    else:
        print("\n".join(robots))
    return 0


def robot_info(robot: Any) -> dict[str, Any]:
    """The facts ``robot info`` prints about a description (and the defaults scaled to it)."""
    from hrpstop.control.stabilizer import stabilizer_gains_for

    return {
        "name": robot.name,
        "title": robot.title,
        "mass": robot.mass,  # [kg]
        "dof": robot.dof,
        "height": robot.height,  # [m]
        "com_height": robot.com_height,  # [m]
        "base_height": robot.base_height,  # [m]
        "ankle_height": robot.ankle_height,  # [m]
        "sole": robot.sole.to_dict(),  # [m]
        "sole_scale": robot.sole_scale,  # [1] half-width over kairo's, at most 1
        "default_vl": robot.default_vl,  # [m]
        "state_feedback": stabilizer_gains_for(robot).state_feedback,  # [1] per tick
        "gait": {
            "step_length": robot.gait.step_length,
            "single_support": robot.gait.single_support,
            "double_support": robot.gait.double_support,
            "step_width": robot.gait.step_width,
        },
        "leg_joints": list(robot.leg_joint_names),
        "upper_body_joints": list(robot.upper_body_joint_names),
        "mjcf_path": str(robot.mjcf_path),
        "source": robot.source,
    }


def _print(info: dict[str, Any]) -> None:
    for key, value in info.items():
        print(f"{key:18s} {value}")


def _info(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.robots.registry import get_robot

    info = robot_info(get_robot(args.name))
    if args.json:
        emit_json(info)
    else:
        _print(info)
    return 0


def _check(args: argparse.Namespace) -> int:
    import time

    from hrpstop.cli._common import emit_json
    from hrpstop.errors import check_positive
    from hrpstop.robots.consistency import compare_engines
    from hrpstop.robots.registry import get_robot
    from hrpstop.sim.standing import run_standing

    check_positive("--seconds", args.seconds)
    start = time.perf_counter()
    robot = get_robot(args.name)  # converts, and for robot files already compares the engines
    engines = compare_engines(robot)
    stand = run_standing(robot, args.seconds)
    stand_dict = stand.to_dict() if hasattr(stand, "to_dict") else dict(vars(stand))
    fell = bool(stand_dict.get("fell", False))
    report = {
        "ok": not fell,
        "robot": robot_info(robot),
        "engines": engines.to_dict(),
        "stand": {k: v for k, v in stand_dict.items() if _plain(v)},
        "wall_time": time.perf_counter() - start,  # [s]
    }
    if args.json:
        emit_json(report)
    else:
        _print(report["robot"])
        print(
            f"engines: {engines.frames} frames x {engines.configurations} configurations agree "
            f"within {engines.max_frame_error:.2e} m; mass {engines.mass_mujoco:.3f} kg; "
            f"CoM within {engines.max_com_error:.2e} m"
        )
        print(f"stand {args.seconds} s: {'FELL' if fell else 'stood'}")
    return 0 if report["ok"] else 1


def _plain(value: Any) -> bool:
    return isinstance(value, int | float | str | bool | type(None)) or (
        isinstance(value, list | tuple) and len(value) < 16
    )
