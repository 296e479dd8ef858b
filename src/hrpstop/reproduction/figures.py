"""Figures of MuJoCo stop trials (Figs. 12-14): swing-foot path, CoM, measured ZMP vs polygon."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hrpstop.atomic import atomic_path
from hrpstop.reproduction.trials import TracedTrial, sole_paths

__all__ = ["plot_stop_trials"]

BEFORE = 1.0  # [s] shown before the command


def _polygon_extent(polygons: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    nan = [np.nan, np.nan]
    lo = np.array([p.min(axis=0) if len(p) >= 3 else nan for p in polygons])
    hi = np.array([p.max(axis=0) if len(p) >= 3 else nan for p in polygons])
    return lo, hi  # (n, 2) each


def plot_stop_trials(
    trials: Sequence[TracedTrial],
    labels: Sequence[str],
    path: str | os.PathLike[str],
    title: str,
) -> Path:
    """Overlay stop trials: swing-sole side view, x and y of CoM/ZMP vs polygon, ZMP margin.

    Time is shown relative to each trial's stop command.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(10, 10), layout="constrained")
    grid = fig.add_gridspec(4, 1, height_ratios=[1.3, 1, 1, 0.6])
    ax_side = fig.add_subplot(grid[0])
    axes = [fig.add_subplot(grid[i]) for i in (1, 2, 3)]
    for ax in axes[1:]:
        ax.sharex(axes[0])
    for n, (trial, label) in enumerate(zip(trials, labels, strict=True)):
        color = f"C{n}"
        arr = trial.run.trace.arrays()
        outcome = trial.run.outcome
        t_cmd = outcome.time
        keep = arr["time"] >= t_cmd - BEFORE
        t = arr["time"][keep] - t_cmd
        step = outcome.plan.steps[outcome.step_index] if outcome.step_index is not None else None
        side = 0 if step is None or step.foot == "left" else 1
        soles = sole_paths(trial.model, arr["qpos"][keep])  # (n, 2, 3)
        swing = soles[:, side]
        ax_side.plot(
            swing[:, 0], swing[:, 2] * 1000, color=color, lw=1.5, label=f"{label}: swing sole"
        )
        k0 = int(np.searchsorted(t, 0.0))
        ax_side.plot(swing[k0, 0], swing[k0, 2] * 1000, "o", color=color, ms=6)
        if step is not None:
            original = trial.plan.steps[outcome.step_index].target.x
            ax_side.axvline(original, color=color, ls=":", lw=1)
        if outcome.landing is not None:
            ax_side.plot(outcome.landing.x, 0, "v", color=color, ms=9)
        polygons = [p for p, k in zip(trial.run.trace.polygons, keep, strict=True) if k]
        lo, hi = _polygon_extent(polygons)
        for i, ax in enumerate(axes[:2]):
            ax.fill_between(t, lo[:, i], hi[:, i], color=color, alpha=0.12, step="mid", lw=0)
            ax.plot(t, arr["com_measured"][keep, i], color=color, lw=1.6)
            ax.plot(t, arr["zmp_measured"][keep, i], color=color, lw=0.7, alpha=0.9)
            ax.plot(t, arr["zmp_ref"][keep, i], color=color, lw=0.8, ls="--")
        axes[2].plot(t, arr["support_margin"][keep] * 1000, color=color, lw=0.8, label=label)
    ax_side.set(
        xlabel="x [m]",
        ylabel="sole height z [mm]",
        title="swing sole, side view (● at the command, ▼ new landing, dotted: the original "
        "landing)",
    )
    ax_side.legend(fontsize=8, loc="upper left")
    ax_side.grid(alpha=0.3)
    for ax, name in zip(axes[:2], "xy", strict=True):
        ax.axvline(0, color="r", lw=0.8)
        ax.set_ylabel(f"{name} [m]")
        ax.grid(alpha=0.3)
    axes[0].set_title(
        "CoM (thick), measured ZMP (thin), reference ZMP (dashed), support polygon extent (shaded)",
        fontsize=9,
    )
    axes[2].axhline(0, color="r", lw=0.6)
    axes[2].axvline(0, color="r", lw=0.8)
    axes[2].set(ylabel="ZMP margin [mm]", xlabel="time from the stop command [s]")
    axes[2].legend(fontsize=8, loc="lower right")
    axes[2].grid(alpha=0.3)
    fig.suptitle(title)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)
    return Path(path)
