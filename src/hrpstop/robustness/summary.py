"""Monte Carlo summary: success rates with Wilson intervals, paired comparisons, the report.

A method *succeeds* on a trial when the robot does not fall from the command to
the end of the stop run (``stopped`` additionally asks that it ended at rest).
Trials whose walk fell before the command are no method's doing: they are
counted (``walk_fell``) and left out of every rate.

Tables: per method; per method and push-magnitude bin; per gait phase at the
command; per push-direction sector; and, for each method against ``map3d``,
the paired outcomes (both survive, only one survives, both fall) overall and
per bin, since every method sees the same draws.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from hrpstop.atomic import atomic_write_text
from hrpstop.robustness.spec import Constant, Uniform
from hrpstop.robustness.wilson import Rate

__all__ = ["SECTORS", "flat_rows", "mcnemar_exact", "push_edges", "summarize", "write_summary"]

#: Push-direction sectors [rad] (0 = forward along the walk, π/2 = to the left), as
#: half-open ranges of the direction wrapped into [-π/4, 7π/4).
SECTORS = (
    ("forward", -math.pi / 4, math.pi / 4),
    ("left", math.pi / 4, 3 * math.pi / 4),
    ("backward", 3 * math.pi / 4, 5 * math.pi / 4),
    ("right", 5 * math.pi / 4, 7 * math.pi / 4),  # i.e. [-3π/4, -π/4)
)
REFERENCE = "map3d"
TC_BINS = 4  # [1] bins of the command time over single support


def _failed(result: dict[str, Any]) -> bool:
    """A method's trial failed by the balance rule (lines written before it: it fell)."""
    return bool(result.get("failed", result["fell"]))


def push_edges(cfg: Any, bins: int) -> list[float]:
    """Bin edges [N s] over the spec's push range (one bin for a constant push)."""
    dist = cfg.spec.get("push")
    if dist is None:
        return [0.0, 0.0]
    if isinstance(dist, Constant) or (isinstance(dist, Uniform) and dist.low == dist.high):
        return [dist.low, dist.high]
    return [float(x) for x in np.linspace(dist.low, dist.high, bins + 1)]


def _bin(value: float, edges: list[float]) -> int:
    if len(edges) == 2 or edges[-1] == edges[0]:
        return 0
    k = int((value - edges[0]) / (edges[-1] - edges[0]) * (len(edges) - 1))
    return min(max(k, 0), len(edges) - 2)


def _sector(direction: float) -> str:
    a = (direction + math.pi / 4) % (2 * math.pi) - math.pi / 4  # in [-π/4, 7π/4)
    for name, lo, hi in SECTORS:
        if lo <= a < hi:
            return name
    return "right"  # rounding at 7π/4


def _rate(outcomes: list[bool]) -> dict[str, Any]:
    return Rate(sum(outcomes), len(outcomes)).to_dict()


def summarize(lines: list[dict], cfg: Any, bins: int = 6) -> dict[str, Any]:
    """The tables of the module docstring, JSON-ready."""
    methods = list(cfg.methods)
    edges = push_edges(cfg, bins)
    valid = [ln for ln in lines if ln["walk_fell"] is None]
    out: dict[str, Any] = {
        "trials": len(lines),
        "walk_fell": len(lines) - len(valid),
        "walk_fell_trials": [ln["trial"] for ln in lines if ln["walk_fell"] is not None],
        "success": "not failed by the balance rule (hrpstop.runs.judge: fall, tilt, edge "
        "time, slip, rest) from the command to the end of the stop run",
        "push_edges": edges,
    }
    ok = {m: [not _failed(ln["results"][m]) for ln in valid] for m in methods}
    out["methods"] = {}
    for m in methods:
        res = [ln["results"][m] for ln in valid]
        out["methods"][m] = dict(
            _rate(ok[m]),
            stopped=_rate([not _failed(r) and r["at_rest"] for r in res]),
            simulated=sum(r["shared_with"] is None for r in res),
        )

    def table(group: Any, labels: list[Any]) -> dict[str, list[dict]]:
        res: dict[str, list[dict]] = {}
        for m in methods:
            res[m] = []
            for label in labels:
                sel = [not _failed(ln["results"][m]) for ln in valid if group(ln) == label]
                res[m].append(dict(_rate(sel), group=label))
        return res

    bin_labels = list(range(len(edges) - 1))
    out["by_push"] = table(lambda ln: _bin(ln["disturbance"]["push"], edges), bin_labels)
    for m in methods:
        for row in out["by_push"][m]:
            b = row.pop("group")
            row["push"] = [edges[b], edges[b + 1]]
    phases = sorted({ln["results"][methods[0]]["phase"] for ln in valid})
    out["by_phase"] = table(lambda ln: ln["results"][methods[0]]["phase"], phases)
    sectors = [s[0] for s in SECTORS]
    out["by_direction"] = table(lambda ln: _sector(ln["disturbance"]["push_dir"]), sectors)
    single = [ln for ln in valid if ln["results"][methods[0]]["phase"] == "single"]
    out["single_support_by_push"] = {
        m: [
            dict(_rate([not _failed(ln["results"][m]) for ln in single
                        if _bin(ln["disturbance"]["push"], edges) == b]),
                 push=[edges[b], edges[b + 1]])
            for b in bin_labels
        ]
        for m in methods
    }  # fmt: skip
    ss = _single_support(cfg)
    tc_edges = [round(ss * i / TC_BINS, 9) for i in range(TC_BINS + 1)]

    def tc_bin(ln: dict) -> int | None:
        r = ln["results"][methods[0]]
        if r["phase"] != "single" or r["tc"] is None:
            return None
        return min(int(r["tc"] / ss * TC_BINS), TC_BINS - 1)

    out["single_support_by_tc"] = table(tc_bin, list(range(TC_BINS)))
    for m in methods:
        for row in out["single_support_by_tc"][m]:
            b = row.pop("group")
            row["tc"] = [tc_edges[b], tc_edges[b + 1]]
    if REFERENCE in methods:
        out["paired_vs_map3d"] = {
            m: _paired(valid, m, edges, tc_bin, tc_edges) for m in methods if m != REFERENCE
        }
    travel = {}
    for m in methods:
        t = [ln["results"][m]["com_travel_after_command"] for ln in single
             if not _failed(ln["results"][m])]  # fmt: skip
        t = [x for x in t if x is not None]
        travel[m] = {"single_support_survivors": len(t),
                     "travel_mean": float(np.mean(t)) if t else None}  # fmt: skip
    out["travel_after_command"] = travel
    return out


def mcnemar_exact(b: int, c: int) -> float:
    """Two-sided exact McNemar p-value of b against c discordant pairs (binomial, p = 1/2)."""
    n = b + c
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(min(b, c) + 1)) / 2.0**n
    return min(1.0, 2.0 * tail)


def _single_support(cfg: Any) -> float:
    from hrpstop.robustness.config import trial_spec

    return float(trial_spec(cfg).walk.single_support)


def _paired(
    valid: list[dict], other: str, edges: list[float], tc_bin: Any, tc_edges: list[float]
) -> dict[str, Any]:
    def counts(sel: list[dict]) -> dict[str, int]:
        c = {"both_survive": 0, "only_map3d_survives": 0, f"only_{other}_survives": 0,
             "both_fall": 0}  # fmt: skip
        for ln in sel:
            a = not _failed(ln["results"][REFERENCE])
            b = not _failed(ln["results"][other])
            if a and b:
                c["both_survive"] += 1
            elif a:
                c["only_map3d_survives"] += 1
            elif b:
                c[f"only_{other}_survives"] += 1
            else:
                c["both_fall"] += 1
        return c

    res: dict[str, Any] = {"all": counts(valid)}
    res["mcnemar_p"] = mcnemar_exact(
        res["all"]["only_map3d_survives"], res["all"][f"only_{other}_survives"]
    )
    res["by_push"] = [
        dict(counts([ln for ln in valid if _bin(ln["disturbance"]["push"], edges) == b]),
             push=[edges[b], edges[b + 1]])
        for b in range(len(edges) - 1)
    ]  # fmt: skip
    res["by_direction"] = {
        s[0]: counts([ln for ln in valid if _sector(ln["disturbance"]["push_dir"]) == s[0]])
        for s in SECTORS
    }
    res["single_support_by_tc"] = [
        dict(counts([ln for ln in valid if tc_bin(ln) == b]), tc=[tc_edges[b], tc_edges[b + 1]])
        for b in range(len(tc_edges) - 1)
    ]
    res["by_phase"] = {
        p: counts([ln for ln in valid if ln["results"][REFERENCE]["phase"] == p])
        for p in sorted({ln["results"][REFERENCE]["phase"] for ln in valid})
    }
    return res


def flat_rows(lines: list[dict], methods: list[str]) -> list[dict]:
    """One row per (trial, method): the draw (``d_*``), then the method's result."""
    rows = []
    for ln in lines:
        base = {
            "trial": ln["trial"],
            "tick": ln["tick"],
            "t_cycle": ln["t_cycle"],
            "command_time": ln["command_time"],
            **{f"d_{k}": v for k, v in ln["disturbance"].items()},
            "walk_fell": ln["walk_fell"],
        }
        for m in methods:
            rows.append({**base, "method": m, **ln["results"].get(m, {})})
    return rows


def _run_text(run: dict[str, Any]) -> str:
    runs = run.get("invocations")
    if not runs:
        return (f"- run: {run.get('backend')} with {run.get('workers')} workers, "
                f"{run.get('wall_s', 0.0):.0f} s wall")  # fmt: skip
    parts = [f"{r.get('backend')} x{r.get('workers')}: {r.get('trials')} trials in "
             f"{r.get('wall_s', 0.0):.0f} s" for r in runs if r.get("trials")]  # fmt: skip
    cores = max(r.get("cpu_count") or 0 for r in runs)
    return (f"- wall time: {run['total_wall_s']:.0f} s for {run['total_trials_run']} trials "
            f"on {cores} cores ({'; '.join(parts)})")  # fmt: skip


def _cell(r: dict) -> str:
    return Rate(r["successes"], r["trials"]).text()


def markdown(summary: dict[str, Any], params: dict[str, Any], run: dict[str, Any]) -> str:
    """The human-readable report (``robustness.md``)."""
    methods = list(summary["methods"])
    lines = [
        "# Stop robustness under disturbances (Monte Carlo)",
        "",
        f"- disturbance: `{params['spec']}`",
        f"- trials: {summary['trials']} (seed {params['seed']}), robot {params['robot']}, "
        f"walk of {params['n_steps']} steps, command time "
        + ("drawn uniformly over the gait cycle of steps "
           f"{params['first_step']}-{params['first_step'] + 1}"
           if params["tc"] is None else f"t_c = {params['tc']} s on step {params['first_step']}")
        + "; every method sees the same draws",
        f"- success: {summary['success']}; cells are `successes/trials rate [95 % Wilson "
        "interval]`",
        f"- walks that fell before the command (left out): {summary['walk_fell']}",
        _run_text(run),
        "",
        "## Per method",
        "",
        "| method | success | stopped at rest | simulated runs |",
        "|---|---|---|---|",
    ]  # fmt: skip
    for m, s in summary["methods"].items():
        lines.append(f"| {m} | {_cell(s)} | {_cell(s['stopped'])} | {s['simulated']} |")

    def grid(title: str, table: dict[str, list[dict]], label: Any) -> None:
        lines.extend(["", f"## {title}", "", "| " + " | ".join(["", *methods]) + " |",
                      "|" + "---|" * (len(methods) + 1)])  # fmt: skip
        for i, row in enumerate(table[methods[0]]):
            cells = [_cell(table[m][i]) for m in methods]
            lines.append("| " + " | ".join([label(row), *cells]) + " |")

    def push_label(row: dict) -> str:
        return f"push {row['push'][0]:.0f}-{row['push'][1]:.0f} N s"

    grid("By push magnitude (all command times)", summary["by_push"], push_label)
    grid("By push magnitude, commands in single support", summary["single_support_by_push"],
         push_label)  # fmt: skip
    grid(
        "By command time in single support (t_c on the step's phase clock)",
        summary["single_support_by_tc"],
        lambda r: f"t_c {r['tc'][0]:.2f}-{r['tc'][1]:.2f} s",
    )
    grid("By gait phase at the command", summary["by_phase"], lambda r: str(r["group"]))
    grid("By push direction", summary["by_direction"], lambda r: str(r["group"]))
    paired = summary.get("paired_vs_map3d", {})
    if paired:
        lines.extend(["", "## Paired against map3d (same draws)", "",
                      "| method | both survive | only map3d | only the method | both fall "
                      "| exact McNemar p |", "|---|---|---|---|---|---|"])  # fmt: skip
        for m, p in paired.items():
            c = p["all"]
            lines.append(f"| {m} | {c['both_survive']} | {c['only_map3d_survives']} | "
                         f"{c[f'only_{m}_survives']} | {c['both_fall']} | "
                         f"{p['mcnemar_p']:.3f} |")  # fmt: skip
        for m, p in paired.items():
            lines.extend(["", f"{m} against map3d by push (only map3d / only {m}):", ""])
            parts = [f"{r['push'][0]:.0f}-{r['push'][1]:.0f}: "
                     f"{r['only_map3d_survives']}/{r[f'only_{m}_survives']}"
                     for r in p["by_push"]]  # fmt: skip
            lines.append("; ".join(parts))
            lines.extend(
                ["", f"{m} against map3d by t_c in single support (only map3d / only {m}):", ""]
            )
            parts = [
                f"{r['tc'][0]:.2f}-{r['tc'][1]:.2f} s: "
                f"{r['only_map3d_survives']}/{r[f'only_{m}_survives']}"
                for r in p["single_support_by_tc"]
            ]
            lines.append("; ".join(parts))
            parts = [
                f"{d}: {c['only_map3d_survives']}/{c[f'only_{m}_survives']}"
                for d, c in p["by_direction"].items()
            ]
            lines.extend(["", "... by push direction: " + "; ".join(parts)])
    lines.extend(["", "![success against push](success_vs_push.png)", ""])
    return "\n".join(lines)


def write_summary(
    lines: list[dict], cfg: Any, out: Path, bins: int = 6, run: dict[str, Any] | None = None
) -> tuple[dict[str, Any], dict[str, str]]:
    """Write ``robustness.json``/``.md``, ``trials.csv`` and the plot (each atomically)."""
    from hrpstop.jsonable import to_jsonable
    from hrpstop.viz.robustness_plots import plot_success

    run = dict(run or {})
    runs_file = out / "runs.jsonl"
    if runs_file.is_file():
        runs = [json.loads(t) for t in runs_file.read_text().splitlines() if t.strip()]
        run["invocations"] = runs
        run["total_wall_s"] = sum(r.get("wall_s", 0.0) for r in runs)
        run["total_trials_run"] = sum(r.get("trials", 0) for r in runs)
    summary = summarize(lines, cfg, bins)
    params = cfg.params()
    doc = {"params": params, "key": cfg.key(), "run": run, **summary}
    files = {
        "json": str(out / "robustness.json"),
        "markdown": str(out / "robustness.md"),
        "csv": str(out / "trials.csv"),
        "png": str(out / "success_vs_push.png"),
        "trials": str(out / "trials.jsonl"),
    }
    atomic_write_text(files["json"], json.dumps(to_jsonable(doc), indent=2) + "\n")
    atomic_write_text(files["markdown"], markdown(summary, params, run))
    rows = flat_rows(lines, list(cfg.methods))
    fields: list[str] = []
    for r in rows:
        fields += [k for k in r if k not in fields]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=fields)
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(files["csv"], buf.getvalue())
    plot_success(summary, files["png"], title=params["spec"])
    return doc, files
