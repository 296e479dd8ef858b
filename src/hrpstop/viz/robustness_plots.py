"""Success against push magnitude, one line per method with its 95 % Wilson band."""

from __future__ import annotations

import os
import textwrap
from typing import Any

__all__ = ["plot_success"]


def plot_success(summary: dict[str, Any], path: str | os.PathLike[str], title: str = "") -> None:
    """Two panels (all commands; commands in single support), written atomically as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from hrpstop.atomic import atomic_path

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    panels = (("all command times", summary["by_push"]),
              ("commands in single support", summary["single_support_by_push"]))  # fmt: skip
    n_methods = max(1, len(panels[0][1]))
    for ax, (name, table) in zip(axes, panels, strict=True):
        for i, (method, rows) in enumerate(table.items()):
            keep = [r for r in rows if r["trials"]]
            if not keep:
                continue
            centre = np.array([0.5 * (r["push"][0] + r["push"][1]) for r in keep])
            width = keep[0]["push"][1] - keep[0]["push"][0]
            x = centre + (i - (n_methods - 1) / 2) * 0.04 * max(width, 1.0)  # dodge
            y = np.array([r["rate"] for r in keep])
            lo = np.array([r["low"] for r in keep])
            hi = np.array([r["high"] for r in keep])
            (line,) = ax.plot(x, y, marker="o", lw=1.6, label=method)
            ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.15, lw=0)
        ax.set_xlabel("push impulse at the waist [N s] (bin centres)")
        ax.set_title(name)
        ax.grid(alpha=0.3)
        ax.set_ylim(-0.02, 1.02)
    axes[0].set_ylabel("success (not failed by the rule)\n95 % Wilson band")
    axes[0].legend(loc="lower left")
    if title:
        fig.suptitle(textwrap.shorten(title, 150), fontsize=9)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
