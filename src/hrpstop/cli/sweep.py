"""``hrpstop sweep``: stop trials at every 5 ms of a gait cycle, per method, in parallel."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` command."""
    p = subparsers.add_parser(
        "sweep", help="stop trials over a full gait cycle (360 command times), per method"
    )
    p.add_argument(
        "--method",
        action="append",
        default=None,
        help="stop method, repeatable, or 'all' (map3d, map2d, online, finish-step); default all",
    )
    p.add_argument("--robot", default=None, help="robot name (default: the default robot)")
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--stride", type=int, default=1, help="every n-th command tick (default 1)")
    p.add_argument("--step", type=int, default=4, help="the cycle is steps n and n+1")
    p.add_argument("--map", default=None, help="criteria map file (default: built and cached)")
    p.add_argument("--out", default="out/sweep", help="output folder (table, summary, plots)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.stopping.sweep import ALL_METHODS, SweepConfig, run_sweep, write_outputs

    names = args.method or ["all"]
    methods: list[str] = []
    for n in names:
        for m in ALL_METHODS if n == "all" else [n]:
            if m not in methods:
                methods.append(m)
    cfg = SweepConfig(
        methods=tuple(methods),
        robot=args.robot,
        first_step=args.step,
        stride=args.stride,
        workers=args.workers,
        map_path=args.map,
    )
    result = run_sweep(cfg, progress=not args.no_progress)
    files = write_outputs(result, args.out)
    summary = dict(result["summary"], files=files)
    if args.json:
        emit_json(summary)
    else:
        for m, s in summary["methods"].items():
            print(
                f"{m:12s} trials {s['trials']:4d}  falls {s['falls']:3d}  "
                f"travel mean {s['travel_mean']:+.3f} m  min {s['travel_min']:+.3f} m"
            )
        print(f"wall {summary['wall_s']:.1f} s, {summary['trials_per_s']:.2f} trials/s; {files}")
    falls = sum(s["falls"] for s in summary["methods"].values())
    return (
        1 if falls and "map3d" in summary["methods"] and summary["methods"]["map3d"]["falls"] else 0
    )
