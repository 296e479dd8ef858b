"""One Monte Carlo trial: the nominal walk to the drawn command tick, then every method's stop.

Built with the one trial builder (:func:`hrpstop.runs.trial.build_trial`) on the
Monte Carlo's :func:`~hrpstop.robustness.montecarlo.trial_spec`; each method's
result is a selection of :meth:`hrpstop.runs.result.TrialResult.to_row`.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from hrpstop.errors import SimulationError
from hrpstop.robustness.config import (
    MonteCarloConfig,
    acts_after_command,
    draw_trial,
    trial_spec,
)
from hrpstop.runs.result import TrialResult
from hrpstop.runs.stop_run import MAX_AFTER_END, run_stop
from hrpstop.runs.trial import Trial, build_trial
from hrpstop.sim.disturbances import DisturbanceState

__all__ = ["run_trial"]

# Per thread (a Dask worker may run several trials at once in threads): the prepared
# methods and a snapshot of the nominal walk at the cycle start. Both are restored or
# used read-only, so a trial never depends on what ran before it in the same worker.
_LOCAL = threading.local()


@dataclass
class _Context:
    trial: Trial  # the nominal walk's session, standing at the cycle start in ``start``
    t0: float
    methods: dict[str, Any]
    start: Any


def _context(cfg: MonteCarloConfig) -> _Context:
    cache: dict[str, _Context] = getattr(_LOCAL, "contexts", None) or {}
    _LOCAL.contexts = cache
    key = cfg.key()
    if key not in cache:
        trial = build_trial(trial_spec(cfg))
        t0, _, _, _ = cfg.cycle()
        trial.session.advance_to(t0)
        methods = {m: trial_spec(cfg, m).stop_method() for m in cfg.methods}
        cache.clear()  # one run at a time per worker thread
        cache[key] = _Context(trial, t0, methods, trial.session.snapshot())
    return cache[key]


def _clean(v: Any) -> Any:
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


# The keys of each method's result in a trial's line, taken from TrialResult.to_row().
_RESULT_KEYS = (
    "phase", "step", "tc", "rule", "s1", "ts1", "landing_soon", "speed_ratio", "fell",
    "fall_reason", "failed", "failure_reason", "at_rest", "com_travel_after_command",
    "time_to_rest", "max_zmp_error", "min_support_margin", "edge_time", "max_foot_tilt",
    "max_slip", "zmp_error_rms", "touchdown_error", "steps_after_command", "push_applied",
    "swing_yield_time", "steps_moved",
)  # fmt: skip


def _method_result(result: TrialResult, shared: str | None) -> dict:
    row = result.to_row()
    out = {"shared_with": shared, **{k: row[k] for k in _RESULT_KEYS}}
    ft, ct = row["fall_time"], row["command_time"]
    out["fall_after_command"] = None if ft is None or ct is None else round(ft - ct, 9)
    return {k: _clean(v) for k, v in out.items()}


def run_trial(cfg: MonteCarloConfig, index: int) -> dict[str, Any]:
    """Run trial ``index`` for every method; its JSON line (a dict; no wall-clock fields)."""
    ctx = _context(cfg)
    trial = ctx.trial
    draw = draw_trial(cfg, index)
    d = draw.disturbance
    dt = trial.session.dt
    t_cmd = ctx.t0 + draw.tick * dt
    line: dict[str, Any] = {
        "trial": index,
        "key": cfg.key(),
        "tick": draw.tick,
        "t_cycle": round(draw.tick * dt, 9),
        "command_time": round(t_cmd, 9),
        "disturbance": d.to_dict(),
        "walk_fell": None,
        "results": {},
    }
    if acts_after_command(d):
        session = trial.session
        session.restore(ctx.start)
        session.advance_to(t_cmd)
        base = session.sim.model.body(trial.robot.base_body).id
        session.disturbance = DisturbanceState(d, base, dt)
        session.disturbance.reference_time = math.inf
    else:
        trial = build_trial(dataclasses.replace(trial_spec(cfg), disturbance=d))
        session = trial.session
        try:
            session.advance_to(t_cmd)
        except SimulationError as error:
            line["walk_fell"] = str(error)
            return line
    snap = session.snapshot()
    done: dict[Any, tuple[str, TrialResult]] = {}
    for name in cfg.methods:
        method = ctx.methods[name]
        session.restore(snap)
        first = trial.stopper(method).command()
        key = (first.plan, first.rule == "stop_in_place")
        if key in done:  # the same plan from the same state: the identical trial
            owner, result = done[key]
            mine = dataclasses.replace(
                TrialResult.of(trial.robot.name, name, first, result.metrics),
                push_applied=result.push_applied,
                balance=result.balance,
            )
            line["results"][name] = _method_result(mine, owner)
            continue
        session.restore(snap)
        end = session.controller.plan.end_time + MAX_AFTER_END + 5.0
        run = run_stop(session, trial.stopper(method), None, timeout=end, record_trace=False)
        result = trial.result(run, method)
        done[key] = (name, result)
        line["results"][name] = _method_result(result, None)
    session.restore(snap)
    return line
