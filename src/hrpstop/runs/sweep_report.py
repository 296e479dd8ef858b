"""A sweep's summary (falls, travel, map3d against the others) and its files (JSON, CSV, plots).

The summary compares ``map3d`` with the previous method (``map2d``, Fig. 4: the
paper's comparison), with ``constant-timing`` (the same landing time at map3d's
V_L) and with ``finish-step``; where ``online`` decides otherwise; and, with
``online-estimated``, the map's steady-walk decision against the criteria on the
estimated state at each command (:func:`decision_comparison`).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hrpstop.atomic import atomic_path, atomic_write_text

if TYPE_CHECKING:
    from hrpstop.runs.sweep import SweepConfig

__all__ = ["COLUMNS", "decision_comparison", "summarize", "write_outputs"]

#: The columns of a sweep row, taken from :meth:`hrpstop.runs.result.TrialResult.to_row`
#: (plus the sweep's own ``t_cycle``, ``shared_with`` and ``trial_wall_s``).
COLUMNS = (
    "method",
    "t_cycle",
    "step",
    "tc",
    "phase",
    "s1",
    "ts1",
    "rule",
    "landing_soon",
    "speed_ratio",
    "method_s1",
    "method_ts1",
    "fell",
    "fall_reason",
    "failed",
    "failure_reason",
    "com_travel_after_command",
    "time_to_rest",
    "max_zmp_error",
    "min_support_margin",
    "edge_time",
    "max_foot_tilt",
    "max_slip",
    "zmp_error_rms",
    "touchdown_error",
    "max_foot_task_residual",
    "swing_yield_time",
    "at_rest",
    "steps_after_command",
    "steps_moved",
    "shared_with",
    "push_applied",
    "trial_wall_s",
)


def _by_method(rows: list[dict]) -> dict[str, dict[float, dict]]:
    out: dict[str, dict[float, dict]] = {}
    for r in rows:
        out.setdefault(r["method"], {})[r["t_cycle"]] = r
    return out


def summarize(rows: list[dict], cfg: SweepConfig) -> dict[str, Any]:
    """Failures, falls and travel per method; map3d against the others; where online differs.

    Keys: ``methods`` (per method), ``map3d_vs`` (travel against ``map2d``,
    ``constant-timing``, ``finish-step``), ``online_differs_from_map3d`` and
    ``map3d_vs_online_estimated`` (:func:`decision_comparison`), each when its
    methods ran.
    """
    by = _by_method(rows)
    per: dict[str, Any] = {}
    for m, table in by.items():
        travel = np.array([r["com_travel_after_command"] for r in table.values()], dtype=float)
        per[m] = {
            "trials": len(table),
            "failures": sum(r["failed"] for r in table.values()),
            "failure_times": [t for t, r in table.items() if r["failed"]],
            "falls": sum(r["fell"] for r in table.values()),
            "fall_times": [t for t, r in table.items() if r["fell"]],
            "moved_times": [t for t, r in table.items() if r.get("steps_moved")],
            "max_edge_time": _nanmax(r["edge_time"] for r in table.values()),
            "max_foot_tilt": _nanmax(r["max_foot_tilt"] for r in table.values()),
            "max_slip": _nanmax(r["max_slip"] for r in table.values()),
            "not_at_rest": sum(not r["at_rest"] for r in table.values()),
            "landing_soon": sum(bool(r["landing_soon"]) for r in table.values()),
            "travel_mean": float(np.nanmean(travel)),
            "travel_min": float(np.nanmin(travel)),
            "travel_max": float(np.nanmax(travel)),
            "max_zmp_error_single": _nanmax(
                r["max_zmp_error"] for r in table.values() if r["phase"] == "single"
            ),
            "min_support_margin": _nanmin(r["min_support_margin"] for r in table.values()),
        }
    out: dict[str, Any] = {"methods": per}
    if "map3d" in by:
        ref = by["map3d"]
        cmp: dict[str, Any] = {}
        for other in ("map2d", "constant-timing", "finish-step"):
            if other not in by:
                continue
            shorter = equal = longer = 0
            allowed_not_shorter = []
            for t, r in ref.items():
                o = by[other].get(t)
                if o is None or r["phase"] != "single":
                    continue
                d = r["com_travel_after_command"] - o["com_travel_after_command"]
                shorter += d < -1e-3
                equal += abs(d) <= 1e-3
                longer += d > 1e-3
                if r["s1"] is not None and o["s1"] is not None and r["s1"] < o["s1"] - 1e-3:
                    if d > -1e-3:
                        allowed_not_shorter.append(t)
            cmp[other] = {
                "single_support_commands": shorter + equal + longer,
                "map3d_shorter": shorter,
                "equal_within_1mm": equal,
                "map3d_longer": longer,
                "shorter_step_but_not_shorter_travel": allowed_not_shorter,
            }
        out["map3d_vs"] = cmp
        if "online" in by:
            diff = []
            for t, r in ref.items():
                o = by["online"].get(t)
                if o is None:
                    continue
                if not (_same(r["s1"], o["s1"]) and _same(r["ts1"], o["ts1"])):
                    diff.append(
                        {"t_cycle": t, "step": r["step"], "tc": r["tc"],
                         "map3d": [r["s1"], r["ts1"], r["rule"]],
                         "online": [o["s1"], o["ts1"], o["rule"]],
                         "travel_map3d": r["com_travel_after_command"],
                         "travel_online": o["com_travel_after_command"]}
                    )  # fmt: skip
            out["online_differs_from_map3d"] = {"count": len(diff), "where": diff}
        if "online-estimated" in by:
            out["map3d_vs_online_estimated"] = decision_comparison(
                ref, by["online-estimated"], "map3d", "online-estimated"
            )
    return out


def decision_comparison(
    a_rows: dict[float, dict], b_rows: dict[float, dict], a: str, b: str
) -> dict[str, Any]:
    """Where two methods' stops differ in single support, and how each fared in the physics.

    A command counts as differing when the steps installed, (s1 [m], T_s1 [s]),
    differ (the method's choice after the landing-soon rule: what the physics
    ran). At those commands: the failures (``failed``: the balance rule) and the
    least measured-ZMP margin [m] of each method, and which method the physics
    favours at each (not failed over failed, then the larger margin; ``tie``
    within 0.1 mm).

    Args:
        a_rows: Rows of method ``a`` by ``t_cycle``.
        b_rows: Rows of method ``b`` by ``t_cycle``.
        a: Name of the first method.
        b: Name of the second.
    """
    where = []
    single = 0
    for t, r in sorted(a_rows.items()):
        o = b_rows.get(t)
        if o is None or r["phase"] != "single":
            continue
        single += 1
        if _same(r["s1"], o["s1"]) and _same(r["ts1"], o["ts1"]):
            continue
        where.append(
            {"t_cycle": t, "step": r["step"], "tc": r["tc"],
             a: {"s1": r["s1"], "ts1": r["ts1"], "rule": r["rule"], "failed": r["failed"],
                 "min_support_margin": r["min_support_margin"]},
             b: {"s1": o["s1"], "ts1": o["ts1"], "rule": o["rule"], "failed": o["failed"],
                 "min_support_margin": o["min_support_margin"]},
             "favours": _favoured(r, o, a, b)}
        )  # fmt: skip
    favours = {name: sum(w["favours"] == name for w in where) for name in (a, b, "tie")}
    return {
        "single_support_commands": single,
        "decisions_differ": len(where),
        "failures": {m: sum(bool(w[m]["failed"]) for w in where) for m in (a, b)},
        "min_support_margin": {
            m: _nanmin(w[m]["min_support_margin"] for w in where) for m in (a, b)
        },
        "mean_support_margin": {
            m: _nanmean(w[m]["min_support_margin"] for w in where) for m in (a, b)
        },
        "favours": favours,
        "where": where,
    }


def _favoured(r: dict, o: dict, a: str, b: str) -> str:
    """Which of two rows the physics favours: not failed over failed, then the larger margin."""
    if bool(r["failed"]) != bool(o["failed"]):
        return b if r["failed"] else a
    ma, mb = r["min_support_margin"], o["min_support_margin"]
    if ma is None or mb is None or not (math.isfinite(ma) and math.isfinite(mb)):
        return "tie"
    if abs(ma - mb) <= 1e-4:
        return "tie"
    return a if ma > mb else b


def _same(a: float | None, b: float | None) -> bool:
    """Equal decisions: both None, or within 1e-6 (m or s; the grids are 1 mm and 5 ms)."""
    return (a is None and b is None) or (a is not None and b is not None and abs(a - b) < 1e-6)


def _nanmax(values: Any) -> float | None:
    arr = np.array([v for v in values if v is not None], dtype=float)
    return float(np.nanmax(arr)) if arr.size and np.any(np.isfinite(arr)) else None


def _nanmean(values: Any) -> float | None:
    arr = np.array([v for v in values if v is not None], dtype=float)
    return float(np.nanmean(arr)) if arr.size and np.any(np.isfinite(arr)) else None


def _nanmin(values: Any) -> float | None:
    arr = np.array([v for v in values if v is not None], dtype=float)
    return float(np.nanmin(arr)) if arr.size and np.any(np.isfinite(arr)) else None


def _clean(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, np.generic):
        return v.item()
    return v


def write_outputs(result: dict[str, Any], out_dir: str | os.PathLike[str]) -> dict[str, str]:
    """Write ``sweep.jsonl``, ``sweep.csv``, ``summary.json`` and the PNG plots, atomically."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = [{k: _clean(r.get(k)) for k in COLUMNS} for r in result["rows"]]
    atomic_write_text(out / "sweep.jsonl", "".join(json.dumps(r) + "\n" for r in rows))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(COLUMNS))
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(out / "sweep.csv", buf.getvalue())
    from hrpstop.jsonable import to_jsonable

    atomic_write_text(
        out / "summary.json", json.dumps(to_jsonable(result["summary"]), indent=2) + "\n"
    )
    paths = {
        "jsonl": str(out / "sweep.jsonl"),
        "csv": str(out / "sweep.csv"),
        "summary": str(out / "summary.json"),
    }
    paths.update(_plots(result, out))
    return paths


def _plots(result: dict[str, Any], out: Path) -> dict[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by = _by_method(result["rows"])
    summary = result["summary"]
    dt = summary.get("dt", 0.005)
    files = {}
    for key, title, value in (
        ("travel_png", "CoM travel after the command [m]", "com_travel_after_command"),
        ("success_png", "stopped without falling (1) / fell (0)", "fell"),
    ):
        fig, ax = plt.subplots(figsize=(9, 4))
        for i, (m, table) in enumerate(by.items()):
            t = np.array(sorted(table))
            if value == "fell":
                y = np.array([0.0 if table[k]["fell"] else 1.0 for k in t]) + 0.02 * i
            else:
                y = np.array([table[k][value] for k in t], dtype=float)
            ax.plot(t, y, label=m, lw=1.4, marker="." if t.size < 60 else None)
        first = next(iter(by.values()))
        for r in first.values():  # shade the double supports
            if r["phase"] == "double":
                ax.axvspan(r["t_cycle"], r["t_cycle"] + dt, color="0.9", lw=0)
        ax.set_xlabel("command time from the start of the gait cycle [s] (grey: double support)")
        ax.set_ylabel(title)
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        path = out / ("sweep_travel.png" if value != "fell" else "sweep_success.png")
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=120, format="png")
        plt.close(fig)
        files[key] = str(path)
    return files
