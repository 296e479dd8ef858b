"""``hrpstop experiments``: run the paper-reproduction scripts and write the report."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``experiments`` command group (run, list)."""
    p = subparsers.add_parser(
        "experiments", help="reproduce the paper's figures and numbers; write a report"
    )
    sub = p.add_subparsers(dest="experiments_command", metavar="ACTION")
    sub.required = True

    r = sub.add_parser("run", help="run the experiments and write OUT/report.md")
    r.add_argument(
        "--out",
        default="out/experiments",
        help="output folder: figures/, data/, report.md (default out/experiments)",
    )
    r.add_argument("--quick", action="store_true", help="CI-sized runs (coarser, shorter)")
    r.add_argument("--only", nargs="+", default=None, metavar="NAME", help="run these only")
    r.add_argument("--experiments-dir", default=None, help="folder of the scripts")
    r.add_argument(
        "--sweep-from",
        default=None,
        metavar="DIR",
        help="read the method comparison from this `hrpstop sweep --out` folder instead of "
        "running the sweep (the full sweep takes about an hour on 2 cores)",
    )
    r.add_argument(
        "--validation-from",
        action="append",
        default=[],
        metavar="DIR",
        help="read the map validation from this `hrpstop map validate --out` folder "
        "(repeatable, one per robot) instead of validating kairo's map",
    )
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--json", action="store_true", help="print a JSON summary")
    r.set_defaults(func=_run)

    ls = sub.add_parser("list", help="the experiments and what each reproduces")
    ls.add_argument("--json", action="store_true", help="print JSON")
    ls.set_defaults(func=_list)


def _run(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.reproduction.runner import run_experiments

    results, report = run_experiments(
        args.out,
        args.quick,
        args.only,
        args.experiments_dir,
        progress=not args.no_progress,
        sweep_from=args.sweep_from,
        validation_from=args.validation_from,
    )
    summary = {
        "report": str(report),
        "experiments": [
            {
                "name": r.name,
                "reproduces": r.reproduces,
                "status": r.status,
                "matches": sum(bool(c.match) for c in r.comparisons),
                "compared": sum(c.match is not None for c in r.comparisons),
                "figures": r.figures,
                "seconds": r.seconds,
                "reason": r.reason or None,
            }
            for r in results
        ],
    }
    if args.json:
        emit_json(summary)
    else:
        for e in summary["experiments"]:
            line = f"{e['name']:22s} {e['status']:8s} {e['matches']}/{e['compared']}"
            print(f"{line} {e['seconds']:.1f} s")
        print(f"wrote {report}")
    return 1 if any(r.status == "failed" for r in results) else 0


def _list(args: argparse.Namespace) -> int:
    from hrpstop.cli._common import emit_json
    from hrpstop.reproduction.runner import EXPERIMENTS

    rows = [
        {
            "name": s.name,
            "script": f"experiments/{s.script}",
            "reproduces": s.reproduces,
            "summary": s.summary,
            "mujoco": s.mujoco,
        }
        for s in EXPERIMENTS
    ]
    if args.json:
        emit_json(rows)
    else:
        for row in rows:
            print(f"{row['name']:22s} {row['reproduces']:26s} {row['summary']}")
    return 0
