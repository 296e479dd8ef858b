"""Slices of a map validation in the manner of the paper's Figs. 9/10 (matplotlib Agg, atomic).

At one command time t_c: the map's admissible region over (T_s1, s1) (the exact
x interval where the y criterion admits T_s1) and each forced stop drawn on it:
safe, failed by the balance rule, or not executed (the swing could not make it).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hrpstop.atomic import atomic_path

__all__ = ["plot_slice", "plot_slices", "slice_times"]

SLICE_TIMES = (0.2, 0.4)  # [s] the paper's Fig. 9/10 command times


def slice_times(lines: list[dict[str, Any]], worst_tc: float | None) -> list[float]:
    """The tested t_c nearest 0.2 s and 0.4 s, and the worst one (distinct, sorted)."""
    tested = sorted({ln["tc"] for ln in lines})
    if not tested:
        return []
    picks = {min(tested, key=lambda t: abs(t - want)) for want in SLICE_TIMES}
    if worst_tc is not None:
        picks.add(worst_tc)
    return sorted(picks)


def plot_slice(lines: list[dict[str, Any]], cmap: Any, tc: float, path: Path) -> Path:
    """One slice at command time ``tc`` [s] into ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    adm = cmap.admissible_set(tc)
    lo = np.where(adm.y_ok, np.clip(adm.x_lo, cmap.s1[0], cmap.s1[-1]), np.nan)
    hi = np.where(adm.y_ok, np.clip(adm.x_hi, cmap.s1[0], cmap.s1[-1]), np.nan)
    fig, ax = plt.subplots(figsize=(7.0, 4.8))
    ax.fill_between(adm.ts1, lo, hi, color="tab:green", alpha=0.25, lw=0,
                    label=f"map admissible ($V_L$={cmap.config.vl_x:g} m)")  # fmt: skip
    ax.plot(adm.ts1, lo, "k-", lw=1.0)
    ax.plot(adm.ts1, hi, "k--", lw=1.0)
    for edge in (cmap.s1[0], cmap.s1[-1]):  # the region is cut there, not by a criterion
        ax.axhline(float(edge), color="0.5", lw=0.8, ls=":")
    ax.plot([], [], color="0.5", lw=0.8, ls=":", label="end of the map's s1 grid")
    here = [ln for ln in lines if abs(ln["tc"] - tc) < 1e-9]
    kinds = (
        ("safe", "o", "tab:blue", lambda ln: ln["executed"] and not ln["failed"]),
        ("failed", "x", "tab:red", lambda ln: ln["executed"] and ln["failed"]),
        ("not executed (swing too fast)", ".", "0.55", lambda ln: not ln["executed"]),
    )
    for label, marker, color, pick in kinds:
        sel = [ln for ln in here if pick(ln)]
        if sel:
            ax.scatter([ln["ts1"] for ln in sel], [ln["s1"] for ln in sel], marker=marker,
                       color=color, s=22, label=f"{label} ({len(sel)})", zorder=3)  # fmt: skip
    fs = sum(1 for ln in here if ln["executed"] and ln["failed"] and ln["map_admissible"])
    fu = sum(1 for ln in here if ln["executed"] and not ln["failed"] and not ln["map_admissible"])
    ax.set(
        xlabel="landing time $T_{s1}$ [s] (phase clock)",
        ylabel="modified step length $s_1$ [m]",
        title=f"Map vs MuJoCo at $t_c$={tc:.3f} s: false safe {fs}, false unsafe {fu}",
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_slices(
    lines: list[dict[str, Any]], cmap: Any, out: Path, worst_tc: float | None
) -> dict[str, str]:
    """The slices at t_c near 0.2 and 0.4 s and at the worst t_c; {name: path}."""
    files = {}
    for tc in slice_times(lines, worst_tc):
        name = f"slice_tc{tc:.3f}"
        files[name] = str(plot_slice(lines, cmap, tc, Path(out) / f"{name}.png"))
    return files
