"""``hrpstop walk``: a straight walk in MuJoCo, standing to standing."""

from __future__ import annotations

import argparse

from hrpstop.cli._common import add_trial_outputs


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
    p.add_argument(
        "--disturbance",
        default=None,
        metavar="SPEC",
        help="disturbance, e.g. 'push=20,push_dir=1.57,push_time=3.84' (a push timed from "
        "the plan's start; the keys of `hrpstop stop --disturbance`)",
    )
    add_trial_outputs(p)
    p.add_argument(
        "--plot",
        default=None,
        metavar="PNG",
        help="write the measured and reference ZMP against the support polygon to this PNG",
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json, trial_observers, walking_config_from, write_renders
    from hrpstop.errors import ConfigError
    from hrpstop.runs.walk import run_walk

    if args.steps < 1 or args.steps > 100:
        raise ConfigError(f"--steps={args.steps}; valid: 1..100")
    if args.plot is not None and not str(args.plot).endswith(".png"):
        raise ConfigError(f"--plot={args.plot!r} must end in .png")

    disturbance = None
    if args.disturbance is not None:
        from hrpstop.sim.disturbances import parse_disturbance

        disturbance = parse_disturbance(args.disturbance)  # before any simulation
    config = walking_config_from(args, stabilizer=not args.no_stabilizer)
    observers = trial_observers(args)
    summary, trace = run_walk(
        args.robot,
        args.steps,
        config=config,
        step_width=args.step_width,
        observers=observers,
        disturbance=disturbance,
    )
    summary["rrd"] = args.rrd
    summary["states"] = args.states
    if args.frames or args.video:
        from hrpstop.robots import loading
        from hrpstop.robots.registry import get_robot

        robot = get_robot(args.robot)
        write_renders(
            args, loading.mujoco_model(robot), trace, summary,
            f"{robot.name}: {args.steps}-step walk",
        )  # fmt: skip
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
