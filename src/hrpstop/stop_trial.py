"""One emergent-stop trial in MuJoCo (first version: ``online`` and ``finish-step``).

The robot walks the default plan; at the command tick the stop controller
decides and installs a new plan in the walking controller (swapped ZMP
reference, re-planned swing foot), and the run goes on until the robot rests.

* ``online``: the paper's Fig. 11 flow on criteria computed exactly from the
  controller's actual state at the command tick (:mod:`hrpstop.maps.online`).
* ``finish-step``: the naive baseline: complete the planned step, then close
  the feet and stop.

In double support both methods stop in place: no new step, the ZMP goes to
between the feet.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hrpstop.errors import ConfigError, PlanError
from hrpstop.gait import FootstepPlan, straight_walk
from hrpstop.robots.registry import get_robot, list_robots
from hrpstop.trial import run_plan, walk_params_for

__all__ = ["METHODS", "run_stop_trial"]

METHODS = ("online", "finish-step")


def _stop_plan(
    controller: Any, method: str, step_index: int, criteria: Any
) -> tuple[FootstepPlan, dict[str, Any]]:
    from hrpstop.maps.online import decide_stop

    plan = controller.plan
    phase = controller.phase()
    info: dict[str, Any] = {"phase": phase.kind, "s1": None, "ts1": None}
    if phase.kind == "double":
        # Stop in place: drop the following steps; the ZMP moves to the feet midpoint.
        stopped = plan.with_steps(step_index + 1, [])
        return stopped, info
    if method == "finish-step":
        step = plan.steps[step_index]
        s1, _ = plan.support_pose(step_index).relative(step.target)
        ts1 = step.landing_time - step.liftoff_time
    else:
        decision = decide_stop(criteria, controller.generator, plan, step_index)
        info["decision_rule"] = decision.rule
        info["admissible"] = decision.admissible
        if decision.s1 is None:
            step = plan.steps[step_index]
            s1, _ = plan.support_pose(step_index).relative(step.target)
            ts1 = step.landing_time - step.liftoff_time
            info["decision_rule"] = "none admissible: original step kept"
        else:
            s1, ts1 = decision.s1, decision.ts1
    info["s1"], info["ts1"] = float(s1), float(ts1)
    return plan.with_stop(step_index, s1, ts1), info


def run_stop_trial(
    tc: float,
    step: int = 4,
    method: str = "online",
    robot_name: str | None = None,
    n_steps: int = 8,
    rrd_path: str | None = None,
) -> dict[str, Any]:
    """Walk, command a stop at phase time ``tc`` [s] of step ``step``, and report.

    Args:
        tc: Phase-clock time of the command [s]: [0, SS) single support of that
            step, [SS, SS+DS) the double support after it.
        step: Index of the step whose phase clock ``tc`` is on.
        method: One of :data:`METHODS`.
        robot_name: Robot (default: the default robot).
        n_steps: Steps of the walk that is interrupted.
        rrd_path: Write a Rerun recording there.
    """
    if method not in METHODS:
        raise ConfigError(f"method={method!r}; valid: {METHODS}")
    robot = get_robot(list_robots()[0] if robot_name is None else robot_name)
    walk = walk_params_for(robot, n_steps)
    plan = straight_walk(walk)
    if not 0 <= step < len(plan.steps) - 1:
        raise PlanError(f"step={step}; valid: 0..{len(plan.steps) - 2} for a {n_steps}-step walk")
    if not 0 <= tc < walk.cycle:
        raise ConfigError(f"tc={tc} s; valid: [0, {walk.cycle}) s on the step's phase clock")
    t_cmd = plan.time_at(step, tc)
    state: dict[str, Any] = {"done": False, "info": None, "t_cmd": None, "com_at_cmd": None}
    criteria = None

    def on_tick(controller: Any, out: Any, meas: Any) -> None:
        nonlocal criteria
        if state["done"] or out.time + 1e-9 < t_cmd:
            return
        if method == "online" and criteria is None:
            from hrpstop.maps.config import MapConfig
            from hrpstop.maps.online import OnlineCriteria

            criteria = OnlineCriteria(MapConfig(controller=controller.gains.params, walk=walk))
        new_plan, info = _stop_plan(controller, method, step, criteria)
        controller.replace_plan(new_plan)
        state.update(
            done=True, info=info, t_cmd=out.time, com_at_cmd=meas.com_in_world.copy(), plan=new_plan
        )

    summary, trace = run_plan(robot, plan, on_tick=on_tick, duration=t_cmd + 5.0, rrd_path=rrd_path)
    arr = trace.arrays()
    k = int(np.searchsorted(arr["time"], state["t_cmd"] - 1e-9))
    after = slice(k, None)
    com = arr["com_measured"]
    speed = np.linalg.norm(np.diff(com[:, :2], axis=0), axis=1) / 0.005
    moving = np.nonzero(speed[k:] > 0.01)[0]
    rest_time = float((moving[-1] + 1) * 0.005) if moving.size else 0.0
    new_plan: FootstepPlan = state["plan"]
    steps_after = sum(1 for s in new_plan.steps if s.landing_time > state["t_cmd"])
    info = state["info"]
    return {
        "robot": robot.name,
        "method": method,
        "tc": tc,
        "step": step,
        "phase": info["phase"],
        "s1": info["s1"],
        "ts1": info["ts1"],
        "decision_rule": info.get("decision_rule"),
        "fell": summary["fell"],
        "fall_reason": summary["fall_reason"],
        "steps_after_command": steps_after,
        "com_travel_after_command": float(com[-1, 0] - state["com_at_cmd"][0]),
        "time_to_rest": rest_time,
        "max_zmp_error": float(np.abs(arr["zmp_cart"][after] - arr["zmp_ref"][after]).max()),
        "min_support_margin": float(np.nanmin(arr["support_margin"][after])),
        "rrd": rrd_path,
    }
