"""Stop trials in MuJoCo with their per-tick traces, for the figures of Figs. 12-14.

:func:`hrpstop.runs.trial.run_stop_trial` reports a trial's summary; the
figures also need its trace (measured ZMP, CoM, support polygons, joint
positions). :func:`stop_trial_with_trace` composes the same public pieces of
:mod:`hrpstop.stopping` (session, method, stop controller, time trigger, stop
run) and keeps the :class:`~hrpstop.runs.stop_run.StopRun`;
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
        result: The :meth:`hrpstop.runs.trial.TrialResult.to_dict` report.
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
    from hrpstop.pattern.gait import straight_walk
    from hrpstop.robots.registry import get_robot
    from hrpstop.runs.stop_run import MAX_AFTER_END, Session, stop_run
    from hrpstop.runs.trial import prepare_method, result_of
    from hrpstop.runs.walk import walk_params_for
    from hrpstop.stopping.controller import StopController
    from hrpstop.stopping.injector import TimeTrigger, command_time

    robot = get_robot(robot_name)
    walk = walk_params_for(robot, n_steps)
    plan = straight_walk(walk)
    session = Session(robot, plan)
    t_cmd = command_time(plan, session.dt, tc=tc, step=step)
    stopper = StopController(session.controller, prepare_method(method, session, walk))
    run = stop_run(session, stopper, TimeTrigger(t_cmd), timeout=t_cmd + session.dt + MAX_AFTER_END)
    result = result_of(robot.name, method, run).to_dict()
    return TracedTrial(result, run, plan, session.sim.model, session.controller.com_height)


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
