"""``hrpstop sweep``: stop trials over a gait cycle, or a Monte Carlo under disturbances.

Without ``--trials``: every command time of a gait cycle (360 at 5 ms), per method,
optionally under one fixed ``--disturbance``. With ``--trials N``: N trials drawn
from the ``--disturbance`` distribution (:mod:`hrpstop.robustness`), on a local
process pool or a Dask scheduler, resumable in ``--out``.
"""

from __future__ import annotations

import argparse
from typing import Any

from hrpstop.pattern.ending import ENDING_KINDS

SPEC_HELP = (
    "disturbance, KEY=VALUE,... where VALUE is a number or, with --trials, U(LO,HI) "
    "(uniform); e.g. 'push=U(0,30),push_dir=U(-3.14,3.14),push_time=U(0,0.3),"
    "mass_error=U(-0.1,0.1),friction=U(0.4,1.0),ft_noise=5'. Keys: push [N s], push_dir "
    "[rad, 0 forward, pi/2 left], push_time [s after the command], push_duration [s], "
    "mass_error [1], com_error [m], ft_noise [N], ft_delay [s], friction [1], floor_tilt "
    "[rad], step_height [m], step_at [m]"
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` command."""
    p = subparsers.add_parser(
        "sweep",
        help="stop trials over a full gait cycle per method, or a Monte Carlo under "
        "disturbances (--trials)",
    )
    p.add_argument(
        "--method",
        action="append",
        default=None,
        help="stop method, repeatable, or 'all' (gait-cycle sweep: map3d, map2d (the paper's "
        "previous method, Fig. 4, V_L 0.10 m on kairo), constant-timing (T_s1 kept at map3d's "
        "V_L), online, online-estimated (criteria on the estimated state), finish-step; Monte "
        "Carlo: every registered method); default all",
    )
    p.add_argument("--robot", default=None, help="robot name (default: the default robot)")
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--stride", type=int, default=1, help="every n-th command tick (default 1)")
    p.add_argument(
        "--step",
        type=int,
        default=None,
        help="the cycle is steps n and n+1 (default 4; Monte Carlo 3)",
    )
    p.add_argument("--map", default=None, help="criteria map file (default: built and cached)")
    p.add_argument(
        "--out", default=None, help="output folder (default out/sweep; Monte Carlo out/robustness)"
    )
    p.add_argument(
        "--ending",
        choices=ENDING_KINDS,
        default=None,
        help="stop ending after the modified step (default: the map's, else 'close')",
    )
    from hrpstop.cli._common import add_angular_momentum_switch, add_controller_switches

    add_angular_momentum_switch(p, "gait-cycle sweep: ")
    add_controller_switches(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    mc = p.add_argument_group("Monte Carlo under disturbances")
    mc.add_argument("--disturbance", default=None, metavar="SPEC", help=SPEC_HELP)
    mc.add_argument("--trials", type=int, default=None, help="Monte Carlo: number of trials")
    mc.add_argument("--seed", type=int, default=0, help="Monte Carlo master seed (default 0)")
    mc.add_argument(
        "--tc",
        type=float,
        default=None,
        help="Monte Carlo: fixed command time on step --step's phase clock [s] "
        "(default: drawn over the gait cycle)",
    )
    mc.add_argument(
        "--steps",
        type=int,
        default=None,
        help="full-length steps of the walk (default 8; Monte Carlo 6)",
    )
    mc.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run the Monte Carlo on this Dask scheduler (default: local pool)",
    )
    mc.add_argument("--bins", type=int, default=6, help="push-magnitude bins of the tables")
    mc.add_argument(
        "--max-new-trials",
        type=int,
        default=None,
        metavar="K",
        help="run at most K missing trials now (rerun to resume)",
    )
    p.set_defaults(func=_run)


def _methods(names: list[str] | None, every: tuple[str, ...]) -> tuple[str, ...]:
    methods: list[str] = []
    for n in names or ["all"]:
        for m in every if n == "all" else [n]:
            if m not in methods:
                methods.append(m)
    return tuple(methods)


def _run(args: argparse.Namespace) -> int:
    from hrpstop.errors import ConfigError

    if args.trials is not None:
        if args.angular_momentum_task is not None:
            raise ConfigError("--angular-momentum-task is for a sweep of the gait cycle")
        if args.ending is not None:
            raise ConfigError(
                "--ending is for a sweep of the gait cycle; the Monte Carlo runs the map's "
                "ending (build the map with `hrpstop map build --ending ...`, pass it with --map)"
            )
        return _run_montecarlo(args)
    for flag in ("scheduler", "tc", "max_new_trials"):
        if getattr(args, flag) is not None:
            raise ConfigError(f"--{flag.replace('_', '-')} needs --trials N (a Monte Carlo)")
    if args.seed != 0:
        raise ConfigError("--seed needs --trials N (a fixed disturbance takes seed=S in its spec)")
    return _run_cycle(args)


def _controller(args: argparse.Namespace) -> Any:
    from hrpstop.cli._common import walking_config_from

    return walking_config_from(args)  # ik_gains None: the robot's default IK gains


def _run_cycle(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.errors import ConfigError
    from hrpstop.runs.sweep import ALL_METHODS, SweepConfig, run_sweep
    from hrpstop.runs.sweep_report import write_outputs

    disturbance = None
    if args.disturbance is not None:
        from hrpstop.sim.disturbances import parse_disturbance

        if "(" in args.disturbance:
            raise ConfigError(
                f"--disturbance {args.disturbance!r} has a range: ranges are drawn per trial "
                "in a Monte Carlo, give --trials N"
            )
        disturbance = parse_disturbance(args.disturbance)
    cfg = SweepConfig(
        methods=_methods(args.method, ALL_METHODS),
        robot=args.robot,
        first_step=4 if args.step is None else args.step,
        n_steps=8 if args.steps is None else args.steps,
        stride=args.stride,
        workers=args.workers,
        map_path=args.map,
        disturbance=disturbance,
        ending=args.ending,
        controller=_controller(args),
    )
    result = run_sweep(cfg, progress=not args.no_progress)
    files = write_outputs(result, args.out or "out/sweep")
    summary = dict(result["summary"], files=files)
    if args.json:
        emit_json(summary)
    else:
        for m, s in summary["methods"].items():
            print(
                f"{m:12s} trials {s['trials']:4d}  failed {s['failures']:3d}  "
                f"falls {s['falls']:3d}  moved {len(s['moved_times']):3d}  "
                f"travel mean {s['travel_mean']:+.3f} m  min {s['travel_min']:+.3f} m"
            )
        print(f"wall {summary['wall_s']:.1f} s, {summary['trials_per_s']:.2f} trials/s; {files}")
    falls = sum(s["falls"] for s in summary["methods"].values())
    return (
        1 if falls and "map3d" in summary["methods"] and summary["methods"]["map3d"]["falls"] else 0
    )


def _run_montecarlo(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.errors import ConfigError
    from hrpstop.robustness.montecarlo import MonteCarloConfig, run_montecarlo
    from hrpstop.robustness.spec import parse_spec
    from hrpstop.stopping.methods import list_methods

    if args.stride != 1:
        raise ConfigError("--stride is for the gait-cycle sweep; a Monte Carlo draws its times")
    if args.bins < 1:
        raise ConfigError(f"--bins={args.bins} must be >= 1")
    spec = parse_spec(args.disturbance or "")
    cfg = MonteCarloConfig(
        spec=spec,
        trials=args.trials,
        seed=args.seed,
        methods=_methods(args.method, list_methods()),
        robot=args.robot,
        n_steps=6 if args.steps is None else args.steps,
        first_step=3 if args.step is None else args.step,
        tc=args.tc,
        map_path=args.map,
        controller=_controller(args),
    )
    result = run_montecarlo(
        cfg,
        args.out or "out/robustness",
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
        max_new_trials=args.max_new_trials,
        bins=args.bins,
    )
    if not result["complete"]:
        done = len(result["lines"])
        print(f"{done}/{cfg.trials} trials done; rerun the same command to resume")
        return 0
    summary = dict(result["summary"], files=result["files"])
    if args.json:
        emit_json(summary)
    else:
        from hrpstop.robustness.wilson import Rate

        for m, s in summary["methods"].items():
            print(f"{m:14s} success {Rate(s['successes'], s['trials']).text()}")
        run = summary["run"]
        print(f"wall {run['wall_s']:.1f} s ({run['backend']}); {result['files']['markdown']}")
    return 0
