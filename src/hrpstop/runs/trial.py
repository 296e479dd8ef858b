"""The one trial builder: a :class:`~hrpstop.runs.spec.TrialSpec` into a session, then a run.

:func:`build_trial` makes the session (the scene with an obstacle when the
trigger has one; the disturbance's scene otherwise) and prepares the stop
method; :func:`run_trial` walks, commands the stop, and goes on until the robot
rests, on the one closed loop (:mod:`hrpstop.runs.loop`), and returns the
:class:`~hrpstop.runs.result.TrialResult` with the run. The CLI, the sweep, the
Monte Carlo, the reproduction scripts and the benchmarks all build here.
Recording and drawing are observers passed in by the caller (e.g.
:class:`hrpstop.viz.rerun_observer.RerunObserver`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from hrpstop.errors import ConfigError, RobotError
from hrpstop.pattern.gait import FootstepPlan
from hrpstop.robots.description import RobotDescription
from hrpstop.runs.loop import HookObserver, Observer
from hrpstop.runs.result import TrialResult
from hrpstop.runs.session import SETTLE_TIME, Session
from hrpstop.runs.spec import TrialSpec
from hrpstop.runs.stop_run import MAX_AFTER_END, StopRun, run_stop
from hrpstop.stopping.controller import StopController
from hrpstop.stopping.injector import TimeTrigger
from hrpstop.stopping.methods import StopMethod

__all__ = ["Trial", "TrialRun", "build_trial", "run_trial"]


@dataclass
class Trial:
    """A built trial: its spec, robot, plan, running session and prepared stop method."""

    spec: TrialSpec
    robot: RobotDescription
    plan: FootstepPlan
    session: Session
    method: StopMethod | None

    def stopper(self, method: StopMethod | None = None) -> StopController:
        """A stop controller on the session's walking controller (default: the trial's method)."""
        method = self.method if method is None else method
        if method is None:
            raise ConfigError("this trial has no stop method")
        return StopController(self.session.controller, method)

    def result(self, run: StopRun, method: StopMethod | None = None, **extra: Any) -> TrialResult:
        """The record of ``run`` (stopped with ``method``, default the trial's)."""
        method = self.method if method is None else method
        return TrialResult.of(
            self.robot.name,
            "" if method is None else method.name,
            run.outcome,
            run.metrics,
            ending=None if method is None else method.ending.kind,
            balance=run.balance,
            disturbance=self.session.disturbance,
            **extra,
        )


@dataclass
class TrialRun:
    """A finished trial: the record, the run (outcome, metrics, trace, events) and the trial."""

    result: TrialResult
    run: StopRun
    trial: Trial


def build_trial(spec: TrialSpec, *, settle: float = SETTLE_TIME) -> Trial:
    """The session of ``spec`` standing at the start of its plan, and its stop method."""
    robot = spec.robot_description
    plan = spec.plan
    model = scene = None
    if spec.trigger is not None and spec.trigger.obstacle is not None:
        from hrpstop.stopping.obstacle import obstacle_scene_spec

        scene = obstacle_scene_spec(robot, spec.trigger.obstacle)
        try:
            model = scene.compile()
        except ValueError as error:
            raise RobotError(f"cannot compile the obstacle scene: {error}") from error
    method = None if spec.method is None else spec.stop_method()
    session = Session(
        robot,
        plan,
        spec.controller,
        model=model,
        settle=settle,
        disturbance=spec.disturbance,
        push_reference_time=spec.push_reference_time,
        spec=scene,
    )
    return Trial(spec, robot, plan, session, method)


def run_trial(spec: TrialSpec, observers: Sequence[Observer] = ()) -> TrialRun:
    """Build ``spec``, walk, command the stop, and run until the robot rests, falls or times out.

    Args:
        spec: The trial (it must have a stop method).
        observers: Watch the run (a Rerun recorder, hooks); called after the trace.

    Raises:
        ConfigError: No stop method, bad times or obstacle.
        PlanError: Step index out of range.
    """
    if spec.method is None:
        raise ConfigError("run_trial needs a stop method; walks without one are run_plan/run_walk")
    trial = build_trial(spec)
    session, plan = trial.session, trial.plan
    trigger_spec = spec.trigger
    watcher = None
    extra: list[Observer] = list(observers)
    if trigger_spec is not None and trigger_spec.obstacle is not None:
        from hrpstop.stopping.obstacle import ObstacleWatcher

        watcher = ObstacleWatcher(session, trigger_spec.obstacle, plan)
        trigger: Any = watcher.trigger
        extra.append(HookObserver(watcher.hook))
        timeout = plan.steps[-1].landing_time
    elif trigger_spec is not None:
        t_cmd = trigger_spec.command_time(plan, session.dt)
        assert t_cmd is not None
        trigger, timeout = TimeTrigger(t_cmd), t_cmd + session.dt
    else:
        trigger, timeout = None, session.time
    run = run_stop(
        session,
        trial.stopper(),
        trigger,
        timeout=timeout + MAX_AFTER_END,
        observers=extra,
        s1_request=spec.s1_request,
    )
    facts = None if watcher is None else watcher.report(run)
    return TrialRun(trial.result(run, obstacle=facts), run, trial)
