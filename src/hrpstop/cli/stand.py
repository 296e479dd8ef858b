"""``hrpstop stand``: stand at half-sitting in MuJoCo and compare F/T ZMP with contact CoP."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``stand`` command."""
    p = subparsers.add_parser("stand", help="stand at half-sitting under servo control")
    p.add_argument("--robot", default="kairo", help="robot name (default: kairo)")
    p.add_argument("--seconds", type=float, default=10.0, help="simulated time [s]")
    p.add_argument(
        "--servo-scale", type=float, default=1.0, help="multiply the servo gains (0: servos off)"
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.robots.registry import get_robot
    from hrpstop.sim.standing import run_standing

    result = run_standing(get_robot(args.robot), args.seconds, servo_scale=args.servo_scale)
    if args.json:
        emit_json(result.to_dict())
    else:
        for key, value in result.to_dict().items():
            print(f"{key:26s} {value}")
    return 0
