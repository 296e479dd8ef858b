"""Where the single-support ZMP error comes from: the commanded motion's own multibody ZMP.

:class:`CommandedZmpObserver` keeps the whole-body IK's configuration each tick;
:func:`zmp_split` then computes, with Pinocchio, the multibody ZMP of that
*commanded* motion (finite differences of the IK's configurations, centroidal
momentum from ``ccrba``) and splits the measured ZMP error of the plan's single
supports into what the commanded motion already carries and what the physics
adds. The multibody ZMP on the floor (z = 0) is

    p_x = c_x - (c_z f_x + dL_y/dt) / f_z,   p_y = c_y - (c_z f_y - dL_x/dt) / f_z,

with f = dP/dt + M g e_z. Run ``python -m hrpstop.runs.commanded_zmp [robot]
[n_steps] [--no-momentum-feedforward]`` to print the split of a straight walk.
"""

from __future__ import annotations

import json
import sys
from typing import Any

import numpy as np
import pinocchio as pin

from hrpstop.constants import GRAVITY
from hrpstop.runs.judge import in_single_support
from hrpstop.runs.loop import Loop, Observer

__all__ = ["CommandedZmpObserver", "zmp_split"]


class CommandedZmpObserver(Observer):
    """Keeps, per tick, the IK's configuration, the reference and measured ZMP and the phase."""

    def __init__(self) -> None:
        self.q: list[np.ndarray] = []
        self.zmp_ref: list[np.ndarray] = []
        self.zmp_measured: list[np.ndarray] = []
        self.single: list[bool] = []

    def on_tick(self, loop: Loop, out: Any, meas: Any) -> None:
        """Record the tick."""
        self.q.append(out.ik.q.copy())
        self.zmp_ref.append(np.asarray(out.pattern.zmp_ref_in_world, dtype=float).copy())
        self.zmp_measured.append(np.asarray(meas.zmp_in_world, dtype=float)[:2].copy())
        self.single.append(in_single_support(loop.session.controller.plan, out.time))


def _rms(err: np.ndarray) -> float:
    return float(np.sqrt(np.nanmean(np.sum(err**2, axis=1))))


def zmp_split(model: pin.Model, obs: CommandedZmpObserver, dt: float) -> dict[str, float]:
    """RMS errors [m] against the reference ZMP over the single supports.

    Keys: ``measured`` (F/T ZMP), ``commanded`` (multibody ZMP of the IK's motion),
    ``commanded_without_l_dot`` (the same with dL/dt = 0: the point-mass part), and
    ``measured_vs_commanded``. Accelerations are central differences, smoothed over
    five ticks.
    """
    data = model.createData()
    q = np.asarray(obs.q)
    mass = float(sum(i.mass for i in model.inertias))
    n = len(q)
    v = np.array([pin.difference(model, q[i - 1], q[i]) / dt for i in range(1, n)])
    h = np.empty((n - 1, 6))
    com = np.empty((n - 1, 3))
    for i in range(n - 1):
        pin.ccrba(model, data, q[i + 1], v[i])
        h[i] = data.hg.vector
        com[i] = data.com[0]
    kernel = np.ones(5) / 5.0
    h_dot = np.gradient(h, dt, axis=0)
    h_dot = np.stack([np.convolve(h_dot[:, k], kernel, mode="same") for k in range(6)], axis=1)
    f = h_dot[:, :3] + np.array([0.0, 0.0, mass * GRAVITY])
    l_dot = h_dot[:, 3:]
    point = com[:, :2] - com[:, 2:3] * f[:, :2] / f[:, 2:3]
    full = point + np.c_[-l_dot[:, 1], l_dot[:, 0]] / f[:, 2:3]
    ref = np.asarray(obs.zmp_ref)[1:]
    meas = np.asarray(obs.zmp_measured)[1:]
    single = np.asarray(obs.single)[1:]
    single[:3] = single[-3:] = False  # the smoothing's edges
    return {
        "measured": _rms((meas - ref)[single]),
        "commanded": _rms((full - ref)[single]),
        "commanded_without_l_dot": _rms((point - ref)[single]),
        "measured_vs_commanded": _rms((meas - full)[single]),
    }


def main(argv: list[str] | None = None) -> None:
    """Print the split of a straight walk as JSON."""
    import dataclasses

    from hrpstop.control.walking_config import WalkingConfig
    from hrpstop.robots import loading
    from hrpstop.runs.spec import TrialSpec
    from hrpstop.runs.walk import run_walk

    args = sys.argv[1:] if argv is None else list(argv)
    ff = "--no-momentum-feedforward" not in args
    args = [a for a in args if not a.startswith("--")]
    robot = args[0] if args else None
    n_steps = int(args[1]) if len(args) > 1 else 10
    config = dataclasses.replace(WalkingConfig(), momentum_feedforward=ff)
    obs = CommandedZmpObserver()
    summary, _ = run_walk(robot, n_steps, config=config, observers=[obs])
    desc = TrialSpec(robot, n_steps, None, method=None).robot_description
    split = zmp_split(loading.pinocchio_model(desc), obs, config.control_dt)
    keys = ("min_support_margin", "edge_time", "zmp_error_rms", "touchdown_error")
    out = {"robot": summary["robot"], "steps": n_steps, "momentum_feedforward": ff}
    out.update({k: summary[k] for k in keys})
    out["single_support_zmp_rms"] = split
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
