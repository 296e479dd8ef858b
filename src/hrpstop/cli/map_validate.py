"""``hrpstop map validate``: does the criteria map predict physics? Forced stops in MuJoCo."""

from __future__ import annotations

import argparse


def _floats(text: str) -> tuple[float, ...]:
    """Comma-separated numbers (an argparse type: a bad value is a usage error, exit 2)."""
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: give comma-separated numbers, e.g. 0.03,0.05,0.07"
        ) from None
    if not values:
        raise argparse.ArgumentTypeError(f"{text!r}: give at least one number")
    return values


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``map validate`` to the ``map`` group."""
    v = sub.add_parser(
        "validate",
        help="forced stops in MuJoCo across every boundary of the map; map vs physics",
        description="For command times across single support and landing times across the "
        "y-admissible range, run forced stops at step lengths straddling both boundaries "
        "of the map's admissible s1 interval, judge each by the balance failure rule, and "
        "report the confusion matrix (map admissible vs physically safe), false_safe, "
        "false_unsafe, the physical boundaries and the largest V_L without false safe. "
        "Resumes in --out.",
    )
    v.add_argument("--out", required=True, help="output folder (resumed if it holds this run)")
    v.add_argument("--robot", default=None, metavar="NAME|PATH.toml", help="robot")
    v.add_argument(
        "--method-map", default=None, metavar="PATH",
        help="criteria map file to validate (default: the robot's map, built and cached)",
    )  # fmt: skip
    v.add_argument(
        "--vl", type=float, default=None, help="validate the robot's map built at this V_L [m]"
    )
    v.add_argument(
        "--quick",
        action="store_true",
        help="5 command times, 2 landing times each, offsets -40..+40 mm in 20 mm steps",
    )
    v.add_argument("--tc-step", type=float, default=0.02, help="command-time spacing [s]")
    v.add_argument("--ts1-per-tc", type=int, default=6, help="landing times per command time")
    v.add_argument(
        "--offsets", type=_floats, default=None, metavar="M,M,...",
        help="step lengths relative to each boundary [m] (default -0.04..0.04 by 0.01)",
    )  # fmt: skip
    v.add_argument(
        "--vls", type=_floats, default=None, metavar="M,M,...",
        help="V_L candidates [m] to re-judge the cells with (default 0.005..0.10 by 0.005 for the "
        "robot's own map, none for --method-map)",
    )  # fmt: skip
    from hrpstop.cli._common import add_angular_momentum_switch, add_controller_switches

    add_angular_momentum_switch(v, "every trial: ")
    add_controller_switches(v)
    v.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    v.add_argument("--scheduler", default=None, help="tcp://HOST:PORT of a Dask scheduler")
    v.add_argument("--max-groups", type=int, default=None, help="run at most N groups now")
    v.add_argument("--no-progress", action="store_true", help="no progress bar")
    v.add_argument("--json", action="store_true", help="print the summary as JSON")
    v.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json, walking_config_from
    from hrpstop.robustness.validation.config import ValidationConfig
    from hrpstop.robustness.validation.run import run_validation

    controller = walking_config_from(args)
    kw = dict(robot=args.robot, map_path=args.method_map, vl=args.vl, controller=controller)
    if args.quick:
        cfg = ValidationConfig.quick(**kw)
    else:
        extra = {} if args.offsets is None else {"offsets": args.offsets}
        cfg = ValidationConfig(tc_step=args.tc_step, n_ts1=args.ts1_per_tc, **kw, **extra)
    res = run_validation(
        cfg, args.out, workers=args.workers, scheduler=args.scheduler,
        progress=not args.no_progress, vls=args.vls, max_new_groups=args.max_groups,
    )  # fmt: skip
    s = res["summary"]
    if s is None:
        text = {"complete": False, "cells_done": len(res["lines"]), "files": res["files"]}
        if args.json:
            emit_json(text)
        else:
            print(f"{len(res['lines'])} cells done so far; rerun the same command to resume")
        return 0
    brief = {k: s[k] for k in ("robot", "vl_map", "cells", "executed", "not_executed",
                               "false_safe", "false_unsafe", "matrix", "safe_if_admissible",
                               "failed_if_inadmissible", "worst_tc", "failure_reasons",
                               "min_support_margin")}  # fmt: skip
    if "vl" in s:
        brief["vl"] = s["vl"]
    brief.update(per_tc=s["per_tc"], files=res["files"], complete=True)
    if args.json:
        emit_json(brief)
    else:
        m = s["matrix"]
        print(f"{s['robot']}: {s['cells']} cells ({s['not_executed']} not executed)")
        for row in ("admissible", "inadmissible"):
            print(f"  {row + ':':14s} safe {m[row]['safe']:4d}  failed {m[row]['failed']:4d}")
        print(f"  false_safe {s['false_safe']}  false_unsafe {s['false_unsafe']}")
        print(f"  report: {res['files']['report']}")
    return 0
