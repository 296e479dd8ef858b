"""``hrpstop bench``: print the benchmark figures."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``bench`` command."""
    p = subparsers.add_parser("bench", help="measure the speed figures (ratios from one run)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--quick", action="store_true", help="fewer repetitions (for CI)")
    p.add_argument("--only", nargs="*", help="benchmark modules to run (default: all)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from hrpstop.bench import available, run_all
    from hrpstop.cli._common import emit_json
    from hrpstop.errors import ConfigError

    if args.only:
        unknown = sorted(set(args.only) - set(available()))
        if unknown:
            raise ConfigError(f"unknown benchmark(s) {unknown}; available: {sorted(available())}")
    results = run_all(quick=args.quick, only=args.only)
    if args.json:
        emit_json(results)
    else:
        for key, value in results.items():
            print(f"{key:32s} {value:.6g}")
    return 0
