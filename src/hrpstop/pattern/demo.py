"""The pattern generator's stop demo: one swap of the previewed reference."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hrpstop.errors import PlanError
from hrpstop.pattern.gait import WalkParams, straight_walk
from hrpstop.pattern.generator import PatternGenerator
from hrpstop.pattern.preview import PreviewGains, PreviewParams

__all__ = ["run_stop_demo"]


def run_stop_demo(
    command_time: float = 2.9,
    s1: float = 0.1,
    ts1: float | None = None,
    walk: WalkParams | None = None,
    controller: PreviewParams | None = None,
    plot_path: Path | None = None,
) -> dict[str, Any]:
    """Walk, swap in a stop at ``command_time`` [s], and compare with the unmodified walk.

    Returns:
        A summary: the command's phase, the modified step, the ZMP errors before and
        after the command for both runs, and the final CoM.
    """
    walk = WalkParams(n_steps=4) if walk is None else walk
    gains = PreviewGains.from_params(controller)
    dt = gains.params.dt
    plan = straight_walk(walk)
    phase = plan.phase_at(command_time)
    if phase.kind != "single":
        raise PlanError(
            f"the demo's stop needs a command in single support; t={command_time} s is in "
            f"{phase.kind!r}. Single supports: "
            + ", ".join(f"[{s.liftoff_time:.2f}, {s.landing_time:.2f})" for s in plan.steps)
        )
    ts1 = walk.single_support if ts1 is None else ts1
    stopped = plan.with_stop(phase.step_index, s1, ts1)
    n_total = int(np.ceil((max(plan.end_time, stopped.end_time) + 2.0) / dt))
    k_cmd = round(command_time / dt)

    base = PatternGenerator(gains, plan.zmp_reference()).run(n_total)
    gen = PatternGenerator(gains, plan.zmp_reference())
    head = gen.run(k_cmd)
    gen.replace_reference(stopped.zmp_reference())
    tail = gen.run(n_total - k_cmd)
    mod = {key: np.concatenate([head[key], tail[key]]) for key in head}
    err_base = base["zmp"] - base["zmp_ref"]
    err_mod = mod["zmp"] - mod["zmp_ref"]
    after = slice(k_cmd, None)
    summary = {
        "command_time": command_time,
        "step_index": phase.step_index,
        "tc": phase.tc,
        "s1": s1,
        "ts1": ts1,
        "identical_before_command": bool(np.array_equal(base["com"][:k_cmd], mod["com"][:k_cmd])),
        "max_zmp_error_x_after_command": float(np.abs(err_mod[after, 0]).max()),
        "max_zmp_error_x_after_command_unmodified": float(np.abs(err_base[after, 0]).max()),
        "max_zmp_error_y_after_command": float(np.abs(err_mod[after, 1]).max()),
        "final_com": mod["com"][-1],
        "final_com_unmodified": base["com"][-1],
    }
    if plot_path is not None:
        _plot(base, mod, command_time, plot_path)
        summary["plot"] = str(plot_path)
    return summary


def _plot(base: dict, mod: dict, command_time: float, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hrpstop.atomic import atomic_path

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    t = mod["time"]
    ax1.plot(t, base["zmp_ref"][:, 0], "k:", label="original ZMP reference")
    ax1.plot(t, mod["zmp_ref"][:, 0], "C0--", label="modified ZMP reference")
    ax1.plot(t, mod["zmp"][:, 0], "C1", label="ZMP (cart-table)")
    ax1.plot(t, mod["com"][:, 0], "C2", label="CoM")
    ax1.axvline(command_time, color="r", lw=0.8, label="stop command")
    ax1.set_ylabel("x [m]")
    ax1.legend(loc="upper left", fontsize=8)
    ax2.plot(t, base["zmp"][:, 0] - base["zmp_ref"][:, 0], "k:", label="original walk")
    ax2.plot(t, mod["zmp"][:, 0] - mod["zmp_ref"][:, 0], "C1", label="after stop command")
    ax2.axvline(command_time, color="r", lw=0.8)
    ax2.set_ylabel("ZMP error x [m]")
    ax2.set_xlabel("time [s]")
    ax2.legend(loc="upper left", fontsize=8)
    fig.suptitle("Stop by swapping the previewed ZMP reference (paper Fig. 3 case)")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
