"""``hrpstop stop``: one emergent-stop trial in MuJoCo (headless)."""

from __future__ import annotations

import argparse

from hrpstop.cli._common import add_trial_outputs
from hrpstop.pattern.ending import ENDING_KINDS
from hrpstop.provenance import provenance
from hrpstop.robots.loading import robot_digest


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``stop`` command."""
    p = subparsers.add_parser("stop", help="emergent-stop trial in MuJoCo (headless)")
    when = p.add_argument_group("when the stop comes (one of --tc, --at, --obstacle-*)")
    when.add_argument(
        "--tc",
        type=float,
        default=None,
        help="command time on step --step's phase clock [s]: [0, SS) single support, "
        "[SS, SS+DS) the double support after it (0.8 and 0.9 s for the default gait)",
    )
    when.add_argument("--step", type=int, default=4, help="step whose phase clock --tc is on")
    when.add_argument("--at", type=float, default=None, help="command time on the plan clock [s]")
    when.add_argument(
        "--obstacle-at",
        type=float,
        default=None,
        help="an obstacle appears at this plan time [s] (0: there from the start); the stop "
        "comes when the rangefinder sees it closer than --range-threshold",
    )
    when.add_argument(
        "--obstacle-distance", type=float, default=None, help="obstacle ahead of the waist [m]"
    )
    when.add_argument(
        "--range-threshold", type=float, default=0.8, help="range that triggers the stop [m]"
    )
    p.add_argument(
        "--method",
        default=None,
        help="stop method (hrpstop stop --list-methods): map3d (the paper's, the default), "
        "map2d (its previous method, Fig. 4), constant-timing, online, online-estimated, "
        "finish-step, forced (the default with --ts1), ...",
    )
    p.add_argument("--list-methods", action="store_true", help="print the method names and exit")
    p.add_argument(
        "--s1",
        type=float,
        default=None,
        help="requested foothold s1 [m] (the map methods take the admissible s1 nearest it); "
        "with --ts1 the step length itself",
    )
    p.add_argument(
        "--ts1",
        type=float,
        default=None,
        help="force the step: land at T_s1 [s] on the step's phase clock with step length "
        "--s1 (method 'forced'; the JSON gives the criteria map's verdict on that step)",
    )
    p.add_argument("--map", default=None, help="criteria map file (default: built and cached)")
    p.add_argument(
        "--ending",
        choices=ENDING_KINDS,
        default=None,
        help="stop ending after the modified step: 'close' (the trailing foot closes "
        "alongside, default) or 'direct' (the ZMP goes straight to the feet midpoint); the "
        "criteria map is built for it (a --map file must have been built for it)",
    )
    p.add_argument("--robot", default=None, help="robot name (default: the default robot)")
    p.add_argument("--steps", type=int, default=8, help="full-length steps of the walk")
    p.add_argument(
        "--disturbance",
        default=None,
        metavar="SPEC",
        help="disturbance, e.g. 'push=12,push_dir=1.57,push_time=0.1,mass_error=0.05,"
        "friction=0.6,ft_noise=5,seed=1' (push timed from the stop command; keys: push, "
        "push_dir, push_time, push_duration, mass_error, com_error, ft_noise, ft_delay, "
        "friction, floor_tilt, step_height, step_at, seed)",
    )
    add_trial_outputs(p)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:

    from hrpstop.cli._common import emit_json, trial_observers, walking_config_from, write_renders
    from hrpstop.control.hip_strategy import summary_of as hip_strategy_summary
    from hrpstop.control.step_adjustment import summary_of as step_adjustment_summary
    from hrpstop.errors import ConfigError
    from hrpstop.runs.spec import StopTrigger, TrialSpec
    from hrpstop.runs.trial import run_trial
    from hrpstop.stopping.methods import list_methods

    if args.list_methods:
        print("\n".join(list_methods()))
        return 0
    disturbance = None
    if args.disturbance is not None:
        from hrpstop.sim.disturbances import parse_disturbance

        disturbance = parse_disturbance(args.disturbance)  # before any simulation
    obstacle = None
    if args.obstacle_at is not None or args.obstacle_distance is not None:
        from hrpstop.stopping.obstacle import ObstacleSpec

        if args.obstacle_at is None or args.obstacle_distance is None:
            raise ConfigError("give both --obstacle-at S and --obstacle-distance M")
        obstacle = ObstacleSpec(
            appear_at=args.obstacle_at,
            distance=args.obstacle_distance,
            threshold=args.range_threshold,
        )
    elif args.tc is None and args.at is None:
        raise ConfigError("say when the stop comes: --tc T [--step n], --at S, or --obstacle-*")
    method = args.method or ("forced" if args.ts1 is not None else "map3d")
    if args.ts1 is not None and method != "forced":
        raise ConfigError(
            f"--ts1 forces the step (method 'forced'); --method {method} chooses its own"
        )
    if method == "forced" and (args.s1 is None or args.ts1 is None):
        raise ConfigError("the forced stop needs its step: --s1 M and --ts1 S")
    spec = TrialSpec(
        robot=args.robot,
        n_steps=args.steps,
        method=method,
        trigger=StopTrigger(tc=args.tc, step=args.step, at=args.at, obstacle=obstacle),
        s1_request=args.s1,
        ts1_request=args.ts1,
        disturbance=disturbance,
        map_path=args.map,
        ending=args.ending,
        controller=walking_config_from(args),
    )
    observers = trial_observers(args)
    done = run_trial(spec, observers)
    result = done.result.to_row()
    result["rrd"] = args.rrd
    result["states"] = args.states
    result["ramp_feedforward"] = spec.controller.ramp_feedforward
    result["deflection"] = spec.controller.deflection_mode
    result.update(step_adjustment_summary(done.trial.session.controller.step_adjustment))
    result.update(hip_strategy_summary(done.trial.session.controller.hip))
    result["provenance"] = provenance()
    result["robot_digest"] = robot_digest(done.trial.robot)
    marks = {}
    if result.get("command_time") is not None:
        marks[float(result["command_time"])] = "stop command"
    write_renders(
        args, done.trial.session.sim.model, done.run.trace, result,
        f"{done.trial.robot.name}, {method}: stop trial", marks,
    )  # fmt: skip
    if args.json:
        emit_json(result)
    else:
        for k, v in result.items():
            print(f"{k:26s} {v}")
    return 1 if result["fell"] else 0
