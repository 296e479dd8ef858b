"""Stop trials in MuJoCo with their per-tick traces, for the figures of Figs. 12-14.

:func:`stop_trial_with_trace` runs a trial with the one builder
(:func:`hrpstop.runs.trial.run_trial`) and keeps the figures' inputs: the
report, the :class:`~hrpstop.runs.stop_run.StopRun` (its per-tick trace), the
plan and the simulated model;
:func:`sole_paths` turns the recorded joint positions into the measured paths of
both soles.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["TracedTrial", "sole_paths", "stop_trial_with_trace"]


@dataclass
class TracedTrial:
    """One stop trial: its report, the run (outcome, metrics, trace), and the setup.

    Attributes:
        result: The :meth:`hrpstop.runs.result.TrialResult.to_row` report.
        run: The :class:`hrpstop.runs.stop_run.StopRun` (``run.trace`` per tick).
        plan: The footstep plan walked before the command.
        model: The MuJoCo model that was simulated.
        com_height: The controller's CoM height z_c [m].
    """

    result: dict[str, Any]
    run: Any
    plan: Any
    model: Any
    com_height: float


def stop_trial_with_trace(
    tc: float,
    step: int,
    method: str = "map3d",
    robot_name: str | None = None,
    n_steps: int = 8,
) -> TracedTrial:
    """Walk the robot's default plan, command a stop at ``tc`` [s] of step ``step``, keep it all.

    Args:
        tc: Command time on step ``step``'s phase clock [s].
        step: Index of the step whose phase clock ``tc`` is on.
        method: A stop method name (:func:`hrpstop.stopping.methods.list_methods`).
        robot_name: Robot (default: the default robot).
        n_steps: Full-length steps of the interrupted walk.
    """
    from hrpstop.runs.spec import StopTrigger, TrialSpec
    from hrpstop.runs.trial import run_trial

    spec = TrialSpec(
        robot=robot_name, n_steps=n_steps, method=method, trigger=StopTrigger(tc=tc, step=step)
    )
    done = run_trial(spec)
    session = done.trial.session
    return TracedTrial(
        done.result.to_row(), done.run, done.trial.plan, session.sim.model,
        session.controller.com_height,
    )  # fmt: skip


def sole_paths(model: Any, qpos: np.ndarray) -> np.ndarray:
    """Measured sole-site positions in the world [m], (n_ticks, 2, 3), left first.

    Args:
        model: The MuJoCo model the joint positions belong to.
        qpos: Joint positions per tick, (n_ticks, nq).
    """
    import mujoco

    from hrpstop.robots.names import FEET

    data = mujoco.MjData(model)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f.sole_site) for f in FEET]
    out = np.empty((len(qpos), 2, 3))
    for k, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        out[k] = data.site_xpos[ids]
    return out
