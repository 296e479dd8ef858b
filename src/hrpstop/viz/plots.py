"""Matplotlib figures of MuJoCo trials (Agg backend, atomic writes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hrpstop.atomic import atomic_path
from hrpstop.runs.walk import Trace

__all__ = ["plot_zmp_vs_polygon"]


def plot_zmp_vs_polygon(trace: Trace, path: str | Path, title: str = "") -> Path:
    """ZMP x and y against time: measured, reference, cart-table, and the polygon's extent."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    arr = trace.arrays()
    t = arr["time"]
    lo = np.array([p.min(axis=0) if len(p) >= 3 else [np.nan, np.nan] for p in trace.polygons])
    hi = np.array([p.max(axis=0) if len(p) >= 3 else [np.nan, np.nan] for p in trace.polygons])
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    for i, name in enumerate("xy"):
        ax = axes[i]
        ax.fill_between(
            t, lo[:, i], hi[:, i], color="0.85", step="mid", label="support polygon extent"
        )
        ax.plot(t, arr["zmp_ref"][:, i], "C0--", lw=1, label="reference ZMP")
        ax.plot(t, arr["zmp_cart"][:, i], "C1", lw=0.8, label="cart-table ZMP")
        ax.plot(t, arr["zmp_measured"][:, i], "C3", lw=0.8, label="measured ZMP (ankle F/T)")
        ax.plot(t, arr["com_measured"][:, i], "C2", lw=0.8, label="CoM (MuJoCo)")
        ax.set_ylabel(f"{name} [m]")
    axes[0].legend(loc="upper left", fontsize=7, ncol=3)
    axes[2].plot(t, arr["support_margin"] * 1000, "k", lw=0.8)
    axes[2].axhline(0, color="r", lw=0.6)
    axes[2].set_ylabel("ZMP margin [mm]")
    axes[2].set_xlabel("time [s]")
    fig.suptitle(title or "Measured ZMP against the support polygon")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
    return Path(path)
