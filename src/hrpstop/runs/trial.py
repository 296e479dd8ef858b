"""One emergent-stop trial in MuJoCo: walk, command a stop, measure until the robot rests.

:func:`run_stop_trial` walks the robot's default straight plan from standing,
commands a stop by time (``tc`` on step ``step``'s phase clock, or ``at`` on the
plan clock) or by an obstacle seen by a rangefinder, and reports the
:class:`TrialResult` (the fields of ``hrpstop stop --json``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hrpstop.control.walking import WalkingConfig
from hrpstop.pattern.gait import FootstepPlan, straight_walk
from hrpstop.robots.registry import get_robot
from hrpstop.runs.stop_run import MAX_AFTER_END, Session, StopMetrics, StopRun, stop_run
from hrpstop.runs.walk import walk_params_for
from hrpstop.sim.disturbances import Disturbance
from hrpstop.stopping.controller import StopController, StopOutcome
from hrpstop.stopping.injector import TimeTrigger, command_time
from hrpstop.stopping.methods import MethodContext, StopMethod, get_method, list_methods

__all__ = ["DEFAULT_METHOD", "TrialResult", "prepare_method", "result_of", "run_stop_trial"]

DEFAULT_METHOD = "map3d"
DEFAULT_STEP = 4  # [1] step whose phase clock ``tc`` is on
DEFAULT_STEPS = 8  # [1] full-length steps of the interrupted walk


@dataclass(frozen=True)
class TrialResult:
    """The report of one stop trial (seconds, metres).

    Attributes:
        robot: Robot name.
        method: Stop method.
        tc: Phase-clock time of the command [s] (None outside steps).
        step: Step whose phase clock ran at the command.
        command_time: Command tick on the plan clock [s] (None: never commanded).
        phase: Gait phase at the command (``single``, ``double``, ``transfer``, ``rest``).
        s1: Step length after the command [m] (None when no step was modified).
        ts1: Its landing time on the phase clock [s] (None when no step was modified).
        rule: The decision rule (see :class:`hrpstop.stopping.controller.StopOutcome`).
        landing_soon: The landing-soon rule kept the original step.
        speed_ratio: Joint-speed ratio of the method's swing re-plan.
        method_s1: The method's own choice of s1 before the landing-soon rule [m].
        method_ts1: Its T_s1 [s].
        metrics: What the run measured (fall, travel, rest, ZMP error, margin).
        decision: Method-specific decision details (t_f, interval, ...).
        obstacle: Obstacle facts (clearance, touched), when there was one.
        rrd: Recording path, if one was written.
        disturbance: The trial's disturbance parameters
            (:meth:`hrpstop.sim.disturbances.Disturbance.to_dict`), None when undisturbed.
        push_applied: Impulse actually applied at the waist [N s] (less than asked
            when the run ended first).
    """

    robot: str
    method: str
    tc: float | None
    step: int | None
    command_time: float | None
    phase: str | None
    s1: float | None
    ts1: float | None
    rule: str | None
    landing_soon: bool
    speed_ratio: float | None
    method_s1: float | None
    method_ts1: float | None
    metrics: StopMetrics
    decision: dict[str, Any] = field(default_factory=dict)
    obstacle: dict[str, Any] | None = None
    rrd: str | None = None
    disturbance: dict[str, Any] | None = None
    push_applied: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """Flat JSON-ready dict (the metrics at the top level)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out.pop("metrics")
        out["decision_rule"] = self.rule
        out.update(dataclasses.asdict(self.metrics))
        return out


def prepare_method(
    name: str,
    session: Session,
    walk: Any,
    map_path: str | None = None,
    cache_dir: str | None = None,
) -> StopMethod:
    """The method ``name`` prepared for the session's controller parameters and walk."""
    ctx = MethodContext(walk, session.controller.gains.params, map_path, cache_dir)
    return get_method(name, ctx)


def result_of(
    robot: str,
    method: str,
    run: StopRun,
    obstacle: dict[str, Any] | None = None,
    rrd: str | None = None,
    session: Session | None = None,
) -> TrialResult:
    """The :class:`TrialResult` of a finished run (``session``: for its disturbance)."""
    o: StopOutcome | None = run.outcome
    choice = None if o is None else o.choice
    finite = choice is not None and math.isfinite(choice.s1)
    dist = None if session is None else session.disturbance
    return TrialResult(
        robot=robot,
        method=method,
        tc=None if o is None or o.tc is None else round(o.tc, 9),
        step=None if o is None else o.step_index,
        command_time=None if o is None else round(o.time, 9),
        phase=None if o is None else o.phase,
        s1=None if o is None else o.s1,
        ts1=None if o is None else o.ts1,
        rule=None if o is None else o.rule,
        landing_soon=bool(o is not None and o.landing_soon),
        speed_ratio=None if o is None else o.speed_ratio,
        method_s1=choice.s1 if finite else None,
        method_ts1=choice.ts1 if finite else None,
        metrics=run.metrics,
        decision={} if o is None else dict(o.details),
        obstacle=obstacle,
        rrd=rrd,
        disturbance=None if dist is None else dist.d.to_dict(),
        push_applied=None if dist is None else float(dist.pushed),
    )


def run_stop_trial(
    tc: float | None = None,
    step: int = DEFAULT_STEP,
    method: str = DEFAULT_METHOD,
    robot_name: str | None = None,
    n_steps: int = DEFAULT_STEPS,
    rrd_path: str | None = None,
    frames_path: str | None = None,
    at: float | None = None,
    obstacle: Any = None,
    s1_request: float | None = None,
    config: Any = None,
    map_path: str | None = None,
    disturbance: Disturbance | None = None,
) -> dict[str, Any]:
    """Walk, command a stop, and report (the dict of :meth:`TrialResult.to_dict`).

    Args:
        tc: Command time on step ``step``'s phase clock [s]: [0, SS) its single
            support, [SS, SS + DS) the double support after it.
        step: Index of the step whose phase clock ``tc`` is on.
        method: A stop method name (:func:`hrpstop.stopping.methods.list_methods`).
        robot_name: Robot (default: the default robot).
        n_steps: Full-length steps of the interrupted walk.
        rrd_path: Write a Rerun recording there.
        frames_path: Write a filmstrip PNG of MuJoCo renders of the run there.
        at: Command time on the plan clock [s] instead of ``tc``.
        obstacle: An :class:`hrpstop.stopping.obstacle.ObstacleSpec`: the command comes
            when the rangefinder sees it (instead of ``tc``/``at``).
        s1_request: Wished foothold [m] (the admissible s1 nearest it is taken).
        config: :class:`hrpstop.control.walking.WalkingConfig` of the walking controller.
        map_path: Criteria map file for ``map3d``/``map2d`` (default: the disk cache).
        disturbance: Pushes, model error, F/T noise/delay, floor changes
            (:class:`hrpstop.sim.disturbances.Disturbance`). Model, floor and sensor
            disturbances act from the start of the walk; the push timing counts from
            the stop command. Recorded in the result (``disturbance``, ``push_applied``).

    Raises:
        ConfigError: Unknown method (the message lists them), bad times or obstacle.
        PlanError: Step index out of range.
    """
    from hrpstop.errors import ConfigError

    if method not in list_methods():
        get_method(method, None)  # type: ignore[arg-type]  # raises, listing the names
    robot = get_robot(robot_name)
    walk = walk_params_for(robot, n_steps)
    plan: FootstepPlan = straight_walk(walk)
    dt = (WalkingConfig() if config is None else config).control_dt
    hooks: tuple = ()
    model = None
    watcher = None
    if obstacle is not None:
        if tc is not None or at is not None:
            raise ConfigError("give either a command time (tc/at) or an obstacle, not both")
        from hrpstop.stopping.obstacle import ObstacleWatcher, obstacle_scene

        model = obstacle_scene(robot, obstacle)
        trigger_time = None
    else:
        trigger_time = command_time(plan, dt, tc=tc, step=step, at=at)
    if disturbance is not None and model is not None and disturbance.changes_model:
        raise ConfigError(
            "an obstacle scene cannot be combined with a model/floor disturbance "
            f"(mass_error, com_error, friction, floor_tilt, step_height): {disturbance}"
        )
    # The push counts from the command; an obstacle's command time is known only when
    # the rangefinder fires, so the reference is set then (see below).
    session = Session(
        robot,
        plan,
        config,
        model=model,
        disturbance=disturbance,
        push_reference_time=math.inf if trigger_time is None else trigger_time,
    )
    stop_method = prepare_method(method, session, walk, map_path)
    stopper = StopController(session.controller, stop_method)
    if obstacle is not None:
        watcher = ObstacleWatcher(session, obstacle, plan)
        trigger = _push_at_command(session, watcher.trigger)
        hooks = (watcher.hook,)
        timeout = plan.steps[-1].landing_time
    else:
        trigger = TimeTrigger(trigger_time)
        timeout = trigger_time + session.dt
    recorder = None
    if rrd_path is not None:
        from hrpstop.viz.recording import TrialRecorder

        recorder = TrialRecorder(rrd_path, session.sim.model)
    try:
        run = stop_run(
            session,
            stopper,
            trigger,
            timeout=timeout + MAX_AFTER_END,
            recorder=recorder,
            hooks=hooks,
            s1_request=s1_request,
        )
    except BaseException:
        if recorder is not None:
            recorder.abort()
        raise
    if recorder is not None:
        recorder.close()
    facts = None if watcher is None else watcher.report(run)
    result = result_of(robot.name, method, run, facts, rrd_path, session)
    out = result.to_dict()
    if frames_path is not None:
        from hrpstop.viz.filmstrip import render_filmstrip

        marks = {}
        if out.get("command_time") is not None:
            marks[float(out["command_time"])] = "stop command"
        render_filmstrip(
            session.sim.model,
            np.asarray(run.trace.qpos),
            np.asarray(run.trace.time),
            frames_path,
            marks=marks,
            title=f"{robot.name}, {method}: stop trial",
        )
        out["frames"] = frames_path
    return out


def _push_at_command(session: Session, trigger: Any) -> Any:
    """``trigger``, which also starts the disturbance's push clock when it fires."""

    def fire(s: Session, out: Any, meas: Any) -> bool:
        fired = bool(trigger(s, out, meas))
        if fired and session.disturbance is not None:
            session.disturbance.reference_time = s.time
        return fired

    return fire
