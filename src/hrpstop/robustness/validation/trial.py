"""The validation's worker: the forced stops of one (t_c, T_s1) group, from one snapshot.

A worker walks the robot once from standing to the lift-off of the command
step and keeps that snapshot (per thread: a Dask worker may run groups in
threads). A group restores it, ticks to its command time, snapshots again, and
runs each cell's forced stop from there: each trial is the trial that walking
from standing would give, without the walk.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Any

from hrpstop.jsonable import to_jsonable
from hrpstop.robustness.validation.config import Cell, ValidationConfig
from hrpstop.runs.stop_run import MAX_AFTER_END, run_stop
from hrpstop.runs.trial import Trial, build_trial

__all__ = ["RESULT_KEYS", "run_group"]

_LOCAL = threading.local()

# What each cell's line keeps of TrialResult.to_row().
RESULT_KEYS = (
    "rule", "landing_soon", "speed_ratio", "fell", "fall_reason", "failed", "failure_reason",
    "at_rest", "time_to_rest", "max_zmp_error", "min_support_margin", "edge_time",
    "max_foot_tilt", "max_slip", "zmp_error_rms", "touchdown_error", "steps_moved",
)  # fmt: skip


@dataclass
class _Context:
    trial: Trial
    t0: float  # [s] lift-off of the command step (plan clock)
    start: Any  # the session's snapshot there


def _context(cfg: ValidationConfig) -> _Context:
    cache: dict[str, _Context] = getattr(_LOCAL, "contexts", None) or {}
    _LOCAL.contexts = cache
    key = cfg.key()
    if key not in cache:
        trial = build_trial(cfg.spec())
        t0 = trial.plan.steps[cfg.step].liftoff_time
        trial.session.advance_to(t0)
        cache.clear()  # one validation at a time per worker thread
        cache[key] = _Context(trial, t0, trial.session.snapshot())
    return cache[key]


def run_group(cfg: ValidationConfig, cells: list[Cell]) -> list[dict[str, Any]]:
    """Run the forced stops of ``cells`` (one command time); one JSON line (a dict) per cell."""
    ctx = _context(cfg)
    trial, session = ctx.trial, ctx.trial.session
    session.restore(ctx.start)
    session.advance_to(ctx.t0 + cells[0].tc)
    snap = session.snapshot()
    lines = []
    for cell in cells:
        if abs(cell.tc - cells[0].tc) > 1e-9:
            raise ValueError("run_group takes the cells of one command time")
        session.restore(snap)
        method = trial.method.with_step(cell.s1, cell.ts1)  # type: ignore[union-attr]
        stopper = trial.stopper(method)
        timeout = session.controller.plan.end_time + MAX_AFTER_END + 5.0
        run = run_stop(session, stopper, None, timeout=timeout, record_trace=False)
        row = trial.result(run, method).to_row()
        verdict = dict(run.outcome.choice.details) if run.outcome.choice is not None else {}
        line = cell.to_dict()
        t_cmd = run.outcome.time if run.outcome is not None else math.nan
        line.update(key=cfg.key(), command_time=to_jsonable(round(t_cmd, 9)))
        line.update({k: to_jsonable(row[k]) for k in RESULT_KEYS})
        line.update(
            map_admissible=bool(verdict.get("admissible", False)),
            inside=to_jsonable(verdict.get("inside")),
            executed=not bool(row["landing_soon"]) and row["rule"] == "forced",
        )
        lines.append(line)
    session.restore(snap)
    return lines
