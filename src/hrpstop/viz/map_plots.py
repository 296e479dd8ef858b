"""Figures in the manner of the paper's Figs. 4, 6, 7, 8, 9 and 10 (matplotlib Agg, atomic)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from hrpstop.atomic import atomic_path
from hrpstop.maps.build import CriteriaMap

__all__ = ["plot_all"]


def _save(fig, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110, bbox_inches="tight")
    return path


def _clip(cmap: CriteriaMap, v: np.ndarray) -> np.ndarray:
    out = np.array(v, dtype=float)
    out[(out < cmap.s1[0]) | (out > cmap.s1[-1])] = np.nan
    return out


def _plot_fig4(plt: Any, cmap: CriteriaMap, out: Path) -> list[Path]:
    """Fig. 4: the previous method's 2-D map."""
    cfg = cmap.config
    s1lo, s1hi = float(cmap.s1[0]), float(cmap.s1[-1])
    paths = []
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    lo, hi = np.clip(cmap.lo_2d, s1lo, s1hi), np.clip(cmap.hi_2d, s1lo, s1hi)
    ax.fill_between(cmap.tc, lo, hi, color="tab:green", alpha=0.35, label="admissible")
    ax.plot(cmap.tc, lo, "k-", lw=1.5, label="backward limit")
    ax.plot(cmap.tc, hi, "k--", lw=1.5, label="forward limit")
    ax.set(
        xlabel="stop command time $t_c$ [s]",
        ylabel="modified step length $s_1$ [m]",
        title=f"Fig. 4 — 2-D criteria, $T_{{s1}}$={cfg.grid.ts1_2d} s, $V_L$={cfg.vl_2d} m",
        ylim=(s1lo, s1hi),
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    paths.append(_save(fig, out / "fig4_criteria_2d.png"))
    plt.close(fig)
    return paths


def _plot_fig6_surfaces(plt: Any, cmap: CriteriaMap, out: Path) -> list[Path]:
    """Fig. 6 (a, b): the backward and forward boundary surfaces of the 3-D x map."""
    cfg = cmap.config
    s1lo, s1hi = float(cmap.s1[0]), float(cmap.s1[-1])
    paths = []
    tt, oo = np.meshgrid(cmap.tc, cmap.ts1_offset, indexing="ij")
    ts1 = tt + oo
    for name, arr, title, safe in (
        ("fig6a_backward.png", cmap.x_lo, "(a) backward boundary (safe above)", "above"),
        ("fig6b_forward.png", cmap.x_hi, "(b) forward boundary (safe below)", "below"),
    ):
        fig = plt.figure(figsize=(7.5, 5.8))
        ax = fig.add_subplot(projection="3d")
        z = _clip(cmap, arr)
        step = max(1, cmap.tc.size // 60)
        ax.plot_surface(
            tt[::step, ::step], ts1[::step, ::step], z[::step, ::step], cmap="viridis",
            linewidth=0, antialiased=True, vmin=s1lo, vmax=s1hi,
        )  # fmt: skip
        ax.set(xlabel="$t_c$ [s]", ylabel="$T_{s1}$ [s]", zlabel="$s_1$ [m]", zlim=(s1lo, s1hi))
        ax.set_title(f"Fig. 6{title}, $V_L$={cfg.vl_x} m; {safe} is admissible")
        ax.view_init(elev=25, azim=-130)
        paths.append(_save(fig, out / name))
        plt.close(fig)
    return paths


def _plot_fig6_maps(plt: Any, cmap: CriteriaMap, out: Path) -> list[Path]:
    """Fig. 6 (c): the same boundaries as maps (readable)."""
    s1lo, s1hi = float(cmap.s1[0]), float(cmap.s1[-1])
    paths = []
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), sharey=True)
    for ax, arr, title in ((axes[0], cmap.x_lo, "backward"), (axes[1], cmap.x_hi, "forward")):
        z = _clip(cmap, arr)
        im = ax.pcolormesh(cmap.tc, cmap.ts1_offset, z.T, shading="auto", vmin=s1lo, vmax=s1hi)
        ax.set(xlabel="$t_c$ [s]", title=f"{title} boundary $s_1$ [m] (blank: none in grid)")
        fig.colorbar(im, ax=ax)
    axes[0].set_ylabel("$T_{s1} - t_c$ [s]")
    paths.append(_save(fig, out / "fig6c_boundaries_map.png"))
    plt.close(fig)
    return paths


def _plot_fig7(plt: Any, cmap: CriteriaMap, out: Path) -> list[Path]:
    """Fig. 7: the y criterion."""
    cfg = cmap.config
    paths = []
    tt, oo = np.meshgrid(cmap.tc, cmap.ts1_offset, indexing="ij")
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    mask = cmap.y_mask
    ok = np.where(mask, 1.0, np.nan)
    ax.pcolormesh(cmap.tc, cmap.ts1_offset, (ok * (tt + oo)).T * 0 + 1, shading="auto",
                  cmap="Greens", vmin=0, vmax=2, alpha=0.6)  # fmt: skip
    ms = cmap.min_step
    rel = lambda v: v - cmap.tc  # noqa: E731 - plotted against T_s1 - t_c
    left_ok = cmap.valid & (cmap.y_vmax_left <= cfg.vl_y)
    right_ok = cmap.valid & (cmap.y_vmax_right <= cfg.vl_y)
    ax.contour(cmap.tc, cmap.ts1_offset, left_ok.T.astype(float), [0.5], colors="tab:blue")
    ax.contour(cmap.tc, cmap.ts1_offset, right_ok.T.astype(float), [0.5], colors="tab:red")
    ax.plot(cmap.tc, rel(ms["ts1_max"]), "k-", lw=2, label="max($T_{s1}$)")
    ax.plot(cmap.tc, rel(ms["ts1_min"]), "k-", lw=1, label="min($T_{s1}$)")
    ax.plot([], [], color="tab:blue", label="limit: error to the left")
    ax.plot([], [], color="tab:red", label="limit: error to the right")
    ax.set(
        xlabel="$t_c$ [s]",
        ylabel="$T_{s1} - t_c$ [s]  (0 ... preview time)",
        title=f"Fig. 7 — y criterion, $V_L$={cfg.vl_y} m (green: admissible)",
    )
    ax.legend(loc="upper right", fontsize=8)
    paths.append(_save(fig, out / "fig7_criteria_y.png"))
    plt.close(fig)
    return paths


def _plot_fig8(plt: Any, cmap: CriteriaMap, out: Path) -> list[Path]:
    """Fig. 8: the minimum step length."""
    cfg = cmap.config
    s1lo, s1hi = float(cmap.s1[0]), float(cmap.s1[-1])
    paths = []
    ms = cmap.min_step
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.plot(cmap.tc, ms["s1_at_ts1_max"], "k-", lw=2, label="using max($T_{s1}$)")
    ax.plot(cmap.tc, ms["s1_at_ts1_min"], "k-", lw=0.8, label="using min($T_{s1}$)")
    ax.plot(cmap.tc, ms["s1_const"], "k--", lw=1, label=f"constant $T_{{s1}}$={cfg.grid.ts1_2d} s")
    if cmap.t_f is not None:
        ax.axvline(cmap.t_f, color="tab:red", lw=1)
        ax.annotate(f"$t_f$={cmap.t_f:.3f} s", (cmap.t_f, s1hi), color="tab:red",
                    xytext=(4, -14), textcoords="offset points")  # fmt: skip
    ax.set(
        xlabel="$t_c$ [s]",
        ylabel="minimum admissible $s_1$ [m]",
        title="Fig. 8 — minimum modified step length",
        ylim=(s1lo - 0.01, s1hi + 0.01),
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    paths.append(_save(fig, out / "fig8_min_step.png"))
    plt.close(fig)
    return paths


def _plot_slices(plt: Any, cmap: CriteriaMap, out: Path) -> list[Path]:
    """Figs. 9 and 10: slices of the map at t_c = 0.2 and 0.4 s."""
    cfg = cmap.config
    s1lo, s1hi = float(cmap.s1[0]), float(cmap.s1[-1])
    paths = []
    for tc, name in ((0.2, "fig9_slice_tc0.20.png"), (0.4, "fig10_slice_tc0.40.png")):
        if not cmap.tc[0] - 1e-9 <= tc <= cmap.tc[-1] + 1e-9:
            continue
        i = cmap.tc_index(tc)
        grid = cmap.ts1_grid(i)
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        lo = np.clip(cmap.x_lo[i], s1lo, s1hi)
        hi = np.clip(cmap.x_hi[i], s1lo, s1hi)
        ax.fill_between(grid, lo, hi, color="tab:green", alpha=0.3, label="x criterion")
        ax.plot(grid, lo, "k-", lw=1.5, label="backward limit")
        yok = cmap.y_mask[i]
        ax.fill_between(grid, s1lo, s1hi, where=yok, facecolor="none", hatch="//",
                        edgecolor="tab:blue", lw=0, label="y-admissible $T_{s1}$")  # fmt: skip
        ax.axvline(cfg.grid.ts1_2d, color="gray", ls="--", lw=1, label="original landing")
        adm = cmap.admissible_set(tc)
        from hrpstop.maps.decision import choose

        d = choose(adm, cmap.t_f)
        if d.admissible:
            ax.plot([d.ts1], [d.s1], "r*", ms=12, label=f"choice ({d.ts1:.3f} s, {d.s1:.3f} m)")
        ax.set(
            xlabel="$T_{s1}$ [s]",
            ylabel="$s_1$ [m]",
            title=f"Fig. {9 if tc < 0.3 else 10} — $t_c$={cmap.tc[i]:.2f} s",
            ylim=(s1lo, s1hi),
        )
        ax.legend(loc="upper right", fontsize=8)
        paths.append(_save(fig, out / name))
        plt.close(fig)
    return paths


def plot_all(cmap: CriteriaMap, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write every figure into ``out_dir``; return the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    for plot in (
        _plot_fig4,
        _plot_fig6_surfaces,
        _plot_fig6_maps,
        _plot_fig7,
        _plot_fig8,
        _plot_slices,
    ):
        paths += plot(plt, cmap, out)
    return paths
