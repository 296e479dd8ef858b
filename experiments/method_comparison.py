"""Method comparison: every stop method over every command time of a gait cycle (the sweep).

Runs the documented sweep, ``hrpstop sweep --method all --json --out DIR``
(360 command times over one cycle: single and double support, each a MuJoCo
trial from a snapshot of the walk at the command tick), and compares the
methods (``map3d``: this paper; ``map2d``: the previous method the paper compares
against, Fig. 4's 2-D map with the landing time kept and its own V_L, 0.10 m on
kairo; ``constant-timing``: the landing time kept at map3d's V_L, the paper's
"constant step timing" curve; ``online``: the criteria from the generator's
state; ``online-estimated``: from the estimated state; ``finish-step``: the
naive baseline) on falls, step length after the command, CoM travel and the
least measured-ZMP margin, against the command time; and where map3d's
steady-walk decision and the criteria on the estimated state differ, which of
the two the physics favours.

    python experiments/method_comparison.py --out out/experiments [--quick]

``--quick`` sweeps every 30th command tick (12 command times) instead of all 360;
``--from DIR`` reads a sweep already written by that command (its ``sweep.jsonl``).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

NAME = "method_comparison"
SCRIPT = "method_comparison.py"
SWEEP_COMMAND = "hrpstop sweep --method all --json --out DIR"
QUICK_STRIDE = 30  # [ticks] --quick: every 30th command tick of the 360


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from hrpstop.reproduction.results import experiment_parser

    p = experiment_parser(__doc__, f"--stride {QUICK_STRIDE} (CI)")
    p.add_argument(
        "--from",
        dest="source",
        default=None,
        metavar="DIR",
        help="use this sweep output folder instead of running the sweep",
    )
    return p.parse_args(argv)


def sweep_command(out: Path, quick: bool) -> list[str]:
    """The sweep's command line."""
    cmd = ["hrpstop", "sweep", "--method", "all", "--json", "--no-progress", "--out", str(out)]
    return cmd + (["--stride", str(QUICK_STRIDE)] if quick else [])


def run_sweep(out: Path, quick: bool) -> None:
    """Run the sweep CLI (in a child process: it starts its own worker pool)."""
    cmd = sweep_command(out, quick)
    argv = [sys.executable, "-m", "hrpstop", *cmd[1:]]
    proc = subprocess.run(argv, capture_output=True, text=True, check=False)
    if proc.returncode not in (0, 1):  # 1: a map3d trial fell, which the rows report
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr[-2000:]}")


def load_rows(folder: Path) -> list[dict]:
    """The rows of ``folder/sweep.jsonl``."""
    path = folder / "sweep.jsonl"
    if not path.is_file():
        from hrpstop.errors import ConfigError

        raise ConfigError(f"no sweep output at {path}; run `{SWEEP_COMMAND}` first")
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def sweep_provenance(folder: Path) -> str:
    """Whether the sweep in ``folder`` came from this code (its ``summary.json``)."""
    from hrpstop.provenance import source_note

    path = folder / "summary.json"
    recorded = json.loads(path.read_text()).get("provenance") if path.is_file() else None
    return source_note(recorded, "the sweep's trials")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from hrpstop.reproduction.results import (
        data_dir,
        script_command,
        write_result,
    )

    t0 = time.perf_counter()
    command = script_command(SCRIPT, args.out, args.quick)
    if args.source is None:
        folder = data_dir(args.out) / "sweep"
        run_sweep(folder, args.quick)
        sweep_cmd = " ".join(sweep_command(folder, args.quick))
        how = f"it runs {sweep_cmd}"
    else:
        folder = Path(args.source)
        sweep_cmd = SWEEP_COMMAND.replace("DIR", str(folder))
        how = f"it read the output of {sweep_cmd}, run before"
        command += f" --from {folder}"
    how += "; " + sweep_provenance(folder)
    result = compare(load_rows(folder), args, command, how, t0)
    print(f"wrote {write_result(result, args.out)} ({result.status})")
    return 0


def _by_method(rows: list[dict]) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for r in sorted(rows, key=lambda r: r["t_cycle"]):
        out.setdefault(r["method"], []).append(r)
    return out


def _num(v) -> float:
    return math.nan if v is None else float(v)


def plot(by: dict[str, list[dict]], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hrpstop.atomic import atomic_path

    fig, axes = plt.subplots(3, 1, figsize=(10, 8.5), sharex=True, layout="constrained")
    for n, (method, rows) in enumerate(by.items()):
        color = f"C{n}"
        t = [r["t_cycle"] for r in rows]
        axes[0].plot(
            t, [_num(r["s1"]) for r in rows], ".-", color=color, ms=3, lw=0.8, label=method
        )
        axes[1].plot(
            t,
            [_num(r["com_travel_after_command"]) for r in rows],
            color=color,
            lw=1.0,
            label=method,
        )
        axes[2].plot(
            t,
            [1000 * _num(r["min_support_margin"]) for r in rows],
            color=color,
            lw=0.8,
            label=method,
        )
        falls = [r for r in rows if r["fell"]]
        axes[1].plot(
            [r["t_cycle"] for r in falls],
            [_num(r["com_travel_after_command"]) for r in falls],
            "x",
            color=color,
            ms=8,
            mew=2,
        )
    axes[0].set_ylabel("step s1 after the command [m]\n(none: stop in place)")
    axes[1].set_ylabel("CoM travel after\nthe command [m] (x: fall)")
    axes[2].set_ylabel("least measured-ZMP\nmargin [mm]")
    axes[2].axhline(0, color="r", lw=0.6)
    axes[2].set_xlabel(
        "command time in the gait cycle [s] (two steps of 0.8 s single + 0.1 s double)"
    )
    for ax in axes:
        ax.grid(alpha=0.3)
        for edge in (0.8, 0.9, 1.7):
            ax.axvline(edge, color="0.6", lw=0.6, ls=":")
    axes[1].legend(fontsize=8, ncol=6, loc="lower center")
    fig.suptitle(title)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)


# The methods with a fixed landing time map3d is compared with: name, what it is, and
# whether map3d's step is expected never to be longer (Fig. 8 holds at the same V_L only;
# Fig. 4's looser V_L admits shorter steps than map3d's).
FIXED_TIMING = (
    ("map2d", "the previous method (map2d, Fig. 4, V_L = vl_2d)", None),
    ("constant-timing", "constant timing at map3d's V_L (constant-timing)", True),
)


def against_fixed_timing(by: dict, per: dict, other: str, label: str, expect) -> list:
    """map3d against a fixed-landing-time method: step not longer, travel shorter, falls."""
    from hrpstop.reproduction.results import Comparison

    old = {r["t_cycle"]: r for r in by[other]}
    pairs = [
        (r, old[r["t_cycle"]])
        for r in by["map3d"]
        if r["phase"] == "single"
        and r["t_cycle"] in old
        and r["s1"] is not None
        and old[r["t_cycle"]]["s1"] is not None
    ]
    not_longer = sum(a["s1"] <= b["s1"] + 1e-9 for a, b in pairs)
    travel_shorter = sum(
        a["com_travel_after_command"] < b["com_travel_after_command"] - 1e-3 for a, b in pairs
    )
    tag = other.replace("-", "_")
    return [
        Comparison(
            f"map3d_step_not_longer_than_{tag}",
            f"map3d's step is never longer than with {label}"
            + (" (Fig. 8: the timing change enlarges the modification)" if expect else ""),
            "",
            expect,
            not_longer == len(pairs),
            note=f"{not_longer}/{len(pairs)} single-support commands",
            source="MuJoCo",
        ),
        Comparison(
            f"map3d_travel_shorter_than_{tag}",
            f"single-support commands where map3d's CoM travel is shorter than with {label} "
            "by > 1 mm",
            "",
            None,
            f"{travel_shorter}/{len(pairs)}",
            source="MuJoCo",
        ),
        Comparison(
            f"{tag}_falls", f"falls with {label}", "", None, per[other]["falls"], source="MuJoCo"
        ),
    ]


def against_estimate(by: dict) -> tuple[list, dict]:
    """map3d's steady-walk decision vs the criteria on the estimated state, in the physics."""
    from hrpstop.reproduction.results import Comparison
    from hrpstop.runs.sweep_report import decision_comparison

    rows = {m: {r["t_cycle"]: r for r in by[m]} for m in ("map3d", "online-estimated")}
    block = decision_comparison(
        rows["map3d"], rows["online-estimated"], "map3d", "online-estimated"
    )
    fails, margin, fav = block["failures"], block["min_support_margin"], block["favours"]

    def mm(v):
        return "—" if v is None else f"{1e3 * v:.1f}"

    return [
        Comparison(
            "estimate_decisions_differ",
            "single-support commands where map3d's step (steady walk) and online-estimated's "
            "(criteria on the estimated state) differ",
            "",
            None,
            f"{block['decisions_differ']}/{block['single_support_commands']}",
            source="MuJoCo",
        ),
        Comparison(
            "estimate_failures_where_differ",
            "at those: failures map3d / online-estimated; least margin [mm] map3d / "
            "online-estimated; the physics favours map3d / online-estimated / neither",
            "",
            None,
            f"{fails['map3d']} / {fails['online-estimated']}; "
            f"{mm(margin['map3d'])} / {mm(margin['online-estimated'])}; "
            f"{fav['map3d']} / {fav['online-estimated']} / {fav['tie']}",
            note="favours: not failed over failed, then the larger least margin (0.1 mm ties)",
            source="MuJoCo",
        ),
    ], block


def compare(rows: list[dict], args: argparse.Namespace, command: str, how: str, t0: float):
    """Per-method falls, travel and margins; map3d against the fixed-timing methods; the figure."""
    import numpy as np

    from hrpstop.reproduction.results import (
        Comparison,
        ExperimentResult,
        figures_dir,
    )

    by = _by_method(rows)
    if "map3d" not in by:
        from hrpstop.errors import ConfigError

        raise ConfigError(f"the sweep has no map3d rows; methods: {sorted(by)}")
    per = {}
    for m, rs in by.items():
        travel = np.array([_num(r["com_travel_after_command"]) for r in rs])
        single = [r for r in rs if r["phase"] == "single"]
        per[m] = {
            "trials": len(rs),
            "falls": sum(bool(r["fell"]) for r in rs),
            "fall_times": [r["t_cycle"] for r in rs if r["fell"]],
            "travel_mean": float(np.nanmean(travel)),
            "travel_max": float(np.nanmax(travel)),
            "s1_mean_single": float(np.nanmean([_num(r["s1"]) for r in single]))
            if single
            else None,
            "landing_soon": sum(bool(r["landing_soon"]) for r in rs),
            # The balance rule (hrpstop.runs.judge): falls, tilt, edge time, slip, rest.
            "failures": sum(bool(r.get("failed")) for r in rs),
            "failure_times": [r["t_cycle"] for r in rs if r.get("failed")],
            "failure_reasons": sorted({r["failure_reason"] for r in rs if r.get("failed")}),
            "below_10mm": sum(_num(r["min_support_margin"]) < 0.010 for r in rs),
            "min_support_margin": float(np.nanmin([_num(r["min_support_margin"]) for r in rs])),
        }
    n_times = len(by["map3d"])
    comparisons = [
        Comparison(
            "map3d_falls",
            "falls with the proposed method (map3d)",
            "",
            0,
            per["map3d"]["falls"],
            0,
            f"{n_times} command times over the cycle",
            "MuJoCo",
        ),
    ]
    for other, label, expect in FIXED_TIMING:
        if other in by:
            comparisons += against_fixed_timing(by, per, other, label, expect)
    estimate = None
    if "online-estimated" in by:
        more, estimate = against_estimate(by)
        comparisons += more
    for m in ("online", "online-estimated", "finish-step"):
        if m in per:
            comparisons.append(
                Comparison(
                    f"{m}_falls", f"falls with {m}", "", None, per[m]["falls"], source="MuJoCo"
                )
            )
    for m, p in per.items():
        reasons = "; ".join(p["failure_reasons"])
        times = ", ".join(f"{t:.3f}" for t in p["failure_times"][:6])
        comparisons += [
            Comparison(
                f"{m}_failures",
                f"failures by the balance rule ({m}): fall, tilt > 2°, edge time > 0.05 s, "
                "slip > 10 mm, not at rest",
                "",
                None,
                p["failures"],
                None,
                f"at t_cycle {times} s: {reasons}" if p["failures"] else "",
                "MuJoCo",
            ),
            Comparison(
                f"{m}_min_margin",
                f"least measured-ZMP margin in the loaded soles' hull ({m}); command times "
                "below 10 mm",
                "mm",
                None,
                f"{1e3 * p['min_support_margin']:.1f}; {p['below_10mm']}/{p['trials']}",
                source="MuJoCo",
            ),
        ]
    for m, p in per.items():
        comparisons.append(
            Comparison(
                f"{m}_travel_mean",
                f"mean CoM travel after the command ({m})",
                "m",
                None,
                p["travel_mean"],
                source="MuJoCo",
            )
        )
    png = figures_dir(args.out) / f"{NAME}.png"
    plot(by, png, f"Stop methods over the gait cycle in MuJoCo ({n_times} command times)")

    return ExperimentResult(
        name=NAME,
        reproduces="methods (sweep)",
        title="map3d / map2d / constant-timing / online / online-estimated / finish-step over "
        f"the command times of a cycle ({how})",
        command=command,
        quick=args.quick,
        figures=[f"figures/{png.name}"],
        comparisons=comparisons,
        numbers={
            "methods": per,
            "command_times": n_times,
            "sweep": how,
            "map3d_vs_online_estimated": estimate,
        },
        seconds=time.perf_counter() - t0,
    )


if __name__ == "__main__":
    raise SystemExit(main())
