"""The validation's Markdown summary (``validation.md``), from its summary dict."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hrpstop.robustness.wilson import Rate

__all__ = ["markdown"]


def _rate(d: dict[str, Any]) -> str:
    return Rate(d["successes"], d["trials"]).text()


def _mm(v: float | None) -> str:
    return "-" if v is None else f"{1000 * v:+.0f}"


def _vl(v: dict[str, Any]) -> str:
    low = min(r["vl"] for r in v["rows"])
    if v["largest_vl"] is None:
        return f"**none** (already at {low:g} m a failed cell is admissible)"
    if not v["bounded"]:
        return f"**≥ {v['largest_vl']:g} m** (no candidate admits a failed cell)"
    n = next(r["admissible"] for r in v["rows"] if r["vl"] == v["largest_vl"])
    return f"**{v['largest_vl']:g} m** (its map admits {n} of the tested cells)"


def _side(d: dict[str, int]) -> str:
    return (
        f"{d['false_safe']} of {d['inside']} tested cells inside it failed (false safe), "
        f"{d['false_unsafe']} of {d['outside']} outside it were safe (false unsafe)"
    )


def markdown(
    summary: dict[str, Any],
    params: dict[str, Any],
    figures: dict[str, str],
    boundaries: bool = True,
) -> str:
    """The summary as Markdown: confusion matrix, rates, per-t_c counts, boundaries, V_L.

    Args:
        summary: :func:`hrpstop.robustness.validation.summary.summarize`'s dict.
        params: The validation's parameters.
        figures: Slice PNGs to show, by name.
        boundaries: Include the table of every (t_c, T_s1, side) boundary (long).
    """
    m = summary["matrix"]
    out = [
        f"# Does the criteria map predict physics? ({summary['robot']}, "
        f"V_L = {summary['vl_map']:g} m)",
        "",
        f"{summary['cells']} forced stops at {len(params['tc'])} command times, up to "
        f"{params['n_ts1']} landing times each, step lengths at "
        f"{', '.join(f'{1000 * o:+.0f}' for o in params['offsets'])} mm around each boundary "
        "of the map's admissible s1 interval; each judged by the balance failure rule. "
        f"{summary['not_executed']} could not be executed (the swing could not make the "
        "landing within its joint speed limits; the original step was kept) and are left out.",
        "",
        "| map \\ MuJoCo | safe | failed |",
        "|---|---:|---:|",
        f"| admissible | {m['admissible']['safe']} | "
        f"**{m['admissible']['failed']}** (false safe) |",
        f"| inadmissible | {m['inadmissible']['safe']} (false unsafe) | "
        f"{m['inadmissible']['failed']} |",
        "",
        f"- P(safe | admissible) = {_rate(summary['safe_if_admissible'])} (95 % Wilson)",
        f"- P(failed | inadmissible) = {_rate(summary['failed_if_inadmissible'])}",
        f"- backward (lo) boundary: {_side(summary['by_side']['lo'])}",
        f"- forward (hi) boundary: {_side(summary['by_side']['hi'])}",
        f"- failure reasons: {summary['failure_reasons'] or 'none'}",
        f"- worst command time (most disagreements): t_c = {summary['worst_tc']} s",
        "",
        "## Per command time",
        "",
        "| t_c [s] | cells | false safe | false unsafe |",
        "|---:|---:|---:|---:|",
    ]
    for r in summary["per_tc"]:
        out.append(f"| {r['tc']:.3f} | {r['cells']} | {r['false_safe']} | {r['false_unsafe']} |")
    prof = summary.get("profile")
    if prof:
        out += ["", "## Where the physics fails (executed cells, whatever the map said)", ""]
        for title, rows, unit in (("step length s1", prof["by_s1"], "m"),
                                  ("landing lead T_s1 − t_c", prof["by_lead"], "s")):  # fmt: skip
            out += [f"| {title} [{unit}] | cells | failed |", "|---|---:|---:|"]
            out += [f"| {r['from']:+.2f} … {r['to']:+.2f} | {r['cells']} | {r['failed']} |"
                    for r in rows]  # fmt: skip
            out.append("")
    if boundaries:
        out += [
            "",
            "## Boundaries: the map's and the physical one [mm]",
            "",
            "The physical boundary is the last safe tested s1 walking outwards from inside the "
            "map's interval (`≥`/`≤`: no tested cell failed, it lies beyond; `none`: the innermost "
            "tested cell failed).",
            "",
            "| t_c [s] | T_s1 [s] | side | map s1 | physical s1 | false safe | false unsafe |",
            "|---:|---:|---|---:|---:|---:|---:|",
        ]
        for r in summary["boundaries"]:
            phys = "none" if r["physical_s1"] is None else _mm(r["physical_s1"])
            if r["censored"]:
                phys = ("≤ " if r["side"] == "lo" else "≥ ") + phys
            out.append(
                f"| {r['tc']:.3f} | {r['ts1']:.3f} | {r['side']} | {_mm(r['map_s1'])} | {phys} | "
                f"{r['false_safe']} | {r['false_unsafe']} |"
            )
    if "vl" in summary:
        v = summary["vl"]
        out += ["", "## V_L for this robot", "",
                "The same cells, judged by the robot's map built at each V_L:", "",
                "| V_L [m] | admissible cells | false safe | false unsafe |",
                "|---:|---:|---:|---:|"]  # fmt: skip
        for r in v["rows"]:
            out.append(f"| {r['vl']:g} | {r['admissible']} | {r['false_safe']} | "
                       f"{r['false_unsafe']} |")  # fmt: skip
        out += ["", f"Largest V_L with no false safe among the tested cells: {_vl(v)}; "
                f"with the cells at the backward boundary only: {_vl(v['lo'])}; at the "
                f"forward boundary only: {_vl(v['hi'])}."]  # fmt: skip
    if figures:
        out += ["", "## Slices", ""]
        out += [f"![{name}]({Path(p).name})" for name, p in figures.items()]
    return "\n".join(out) + "\n"
