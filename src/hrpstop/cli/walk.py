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
    p.add_argument(
        "--angular-momentum-task",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="control (or, with --no-..., leave free) the centroidal angular momentum L in "
        "the whole-body IK (default: the robot's, L free unless its file says otherwise)",
    )
    p.add_argument("--video", default=None, help="write an MP4 of MuJoCo renders to this path")
    p.add_argument(
        "--plot",
        default=None,
        metavar="PNG",
        help="write the measured and reference ZMP against the support polygon to this PNG",
    )
    p.add_argument(
        "--states",
        default=None,
        metavar="PATH.npz",
        help="write the per-tick MuJoCo state trajectory and the scene MJCF to this .npz "
        "(replay it with `hrpstop replay --states PATH.npz --frames F.png`)",
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.control.walking_config import WalkingConfig
    from hrpstop.errors import ConfigError
    from hrpstop.runs.walk import run_walk

    if args.steps < 1 or args.steps > 100:
        raise ConfigError(f"--steps={args.steps}; valid: 1..100")
    if args.plot is not None and not str(args.plot).endswith(".png"):
        raise ConfigError(f"--plot={args.plot!r} must end in .png")
    from hrpstop.control.ik_interface import IkGains

    ik = None  # the robot's IK gains (its file's [walking.ik]), or the IK's defaults
    if args.angular_momentum_task is not None:
        ik = IkGains(free_angular_momentum=not args.angular_momentum_task)
    config = WalkingConfig(stabilizer=not args.no_stabilizer, ik_gains=ik)
    observers = []
    if args.rrd is not None:
        from hrpstop.viz.rerun_observer import RerunObserver

        observers.append(RerunObserver(args.rrd))
    if args.states is not None:
        from hrpstop.runs.states import StateRecorder

        observers.insert(0, StateRecorder(args.states))  # checks the suffix before the run
    summary, trace = run_walk(
        args.robot, args.steps, config=config, step_width=args.step_width, observers=observers
    )
    summary["rrd"] = args.rrd
    summary["states"] = args.states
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
    if args.video:
        from hrpstop.robots import loading
        from hrpstop.robots.registry import get_robot
        from hrpstop.viz.video import render_video

        arr = trace.arrays()
        model = loading.mujoco_model(get_robot(args.robot))
        render_video(model, arr["qpos"], arr["time"], args.video, size=(480, 360))
        summary["video"] = args.video
    if args.plot:
        from hrpstop.robots.registry import get_robot
        from hrpstop.viz.plots import plot_zmp_vs_polygon

        plot_zmp_vs_polygon(
            trace, args.plot, title=f"{get_robot(args.robot).name}: {args.steps}-step walk"
        )
        summary["plot"] = args.plot
    if args.json:
        emit_json(summary)
    else:
        for k, v in summary.items():
            print(f"{k:24s} {v}")
    return 1 if summary["fell"] else 0
