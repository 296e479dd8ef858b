"""``hrpstop demo``: the pattern generator's stop demo (no physics).

Walks 4 steps of 0.2 m; a stop command at t = 2.9 s shortens the 3rd step to
0.1 m (the paper's Fig. 3 case). Prints a JSON summary and writes a plot.
"""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo`` command."""
    p = subparsers.add_parser("demo", help="pattern-generator stop demo (paper Fig. 3), no physics")
    p.add_argument("--at", type=float, default=2.9, help="stop command time [s] (default 2.9)")
    p.add_argument("--s1", type=float, default=0.1, help="modified step length [m] (default 0.1)")
    p.add_argument(
        "--ts1",
        type=float,
        default=None,
        help="modified landing time on the phase clock [s] (default: unchanged)",
    )
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from hrpstop.cli._common import emit_json
    from hrpstop.pattern.demo import run_stop_demo

    result = run_stop_demo(
        command_time=args.at, s1=args.s1, ts1=args.ts1, plot_path=Path(args.out) / "stop_demo.png"
    )
    emit_json(result)
    return 0
