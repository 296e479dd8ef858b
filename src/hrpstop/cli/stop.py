"""``hrpstop stop``: one emergent-stop trial in MuJoCo."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``stop`` command."""
    p = subparsers.add_parser("stop", help="emergent-stop trial in MuJoCo (headless)")
    p.add_argument(
        "--tc",
        type=float,
        required=True,
        help="command time on the step's phase clock [s]: [0, 0.8) single support, "
        "[0.8, 0.9) the double support after it",
    )
    p.add_argument("--step", type=int, default=4, help="step index whose phase clock --tc is on")
    p.add_argument("--method", default="online", help="online (default) or finish-step")
    p.add_argument("--robot", default=None, help="robot name (default: the default robot)")
    p.add_argument("--rrd", default=None, help="write a Rerun recording to this path")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.stop_trial import run_stop_trial

    result = run_stop_trial(args.tc, args.step, args.method, args.robot, rrd_path=args.rrd)
    if args.json:
        emit_json(result)
    else:
        for k, v in result.items():
            print(f"{k:26s} {v}")
    return 1 if result["fell"] else 0
