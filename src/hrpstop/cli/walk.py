"""``hrpstop walk``: a straight walk in MuJoCo, standing to standing."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``walk`` command."""
    p = subparsers.add_parser("walk", help="straight walk in MuJoCo, standing to standing")
    p.add_argument("--steps", type=int, default=10, help="number of full steps (default 10)")
    p.add_argument("--robot", default=None, help="robot name (default: the default robot)")
    p.add_argument(
        "--step-width",
        type=float,
        default=None,
        help="lateral distance between the feet [m] (default: the robot's)",
    )
    p.add_argument("--no-stabilizer", action="store_true", help="open loop: no stabilizer")
    p.add_argument("--rrd", default=None, help="write a Rerun recording to this path")
    p.add_argument("--frames", default=None, help="write a filmstrip PNG of MuJoCo renders")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.control.walking import WalkingConfig
    from hrpstop.errors import ConfigError
    from hrpstop.runs.walk import run_walk

    if args.steps < 1 or args.steps > 100:
        raise ConfigError(f"--steps={args.steps}; valid: 1..100")
    config = WalkingConfig(stabilizer=not args.no_stabilizer)
    observers = []
    if args.rrd is not None:
        from hrpstop.viz.rerun_observer import RerunObserver

        observers.append(RerunObserver(args.rrd))
    summary, trace = run_walk(
        args.robot, args.steps, config=config, step_width=args.step_width, observers=observers
    )
    summary["rrd"] = args.rrd
    if args.frames:
        from hrpstop.robots import loading
        from hrpstop.robots.registry import get_robot
        from hrpstop.viz.filmstrip import render_filmstrip

        robot = get_robot(args.robot)
        arr = trace.arrays()
        render_filmstrip(
            loading.mujoco_model(robot),
            arr["qpos"],
            arr["time"],
            args.frames,
            title=f"{robot.name}: {args.steps}-step walk",
        )
        summary["frames"] = args.frames
    if args.json:
        emit_json(summary)
    else:
        for k, v in summary.items():
            print(f"{k:24s} {v}")
    return 1 if summary["fell"] else 0
