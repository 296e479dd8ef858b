"""``hrpstop robot``: list the robots and describe one."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``robot list`` and ``robot info`` commands."""
    p = subparsers.add_parser("robot", help="list the robots or describe one")
    sub = p.add_subparsers(dest="robot_command", metavar="SUBCOMMAND")
    sub.required = True
    p_list = sub.add_parser("list", help="names of the available robots, default first")
    p_list.add_argument("--json", action="store_true", help="print JSON")
    p_list.set_defaults(func=_list)
    p_info = sub.add_parser("info", help="mass, DoF, height, CoM height and sole of a robot")
    p_info.add_argument("name", help="robot name (see `hrpstop robot list`)")
    p_info.add_argument("--json", action="store_true", help="print JSON")
    p_info.set_defaults(func=_info)


def _list(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.robots.registry import list_robots

    robots = list_robots()
    if args.json:
        emit_json(robots)
    else:
        print("\n".join(robots))
    return 0


def _info(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.robots.registry import get_robot

    robot = get_robot(args.name)
    info = {
        "name": robot.name,
        "title": robot.title,
        "mass": robot.mass,  # [kg]
        "dof": robot.dof,
        "height": robot.height,  # [m]
        "com_height": robot.com_height,  # [m]
        "base_height": robot.base_height,  # [m]
        "ankle_height": robot.ankle_height,  # [m]
        "sole": robot.sole.to_dict(),  # [m]
        "gait": {
            "step_length": robot.gait.step_length,
            "single_support": robot.gait.single_support,
            "double_support": robot.gait.double_support,
            "step_width": robot.gait.step_width,
        },
        "mjcf_path": str(robot.mjcf_path),
    }
    if args.json:
        emit_json(info)
    else:
        for key, value in info.items():
            print(f"{key:14s} {value}")
    return 0
