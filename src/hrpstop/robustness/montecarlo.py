"""Monte Carlo stop trials under random disturbances, paired across methods, resumable.

Trial ``i`` of a run with seed ``S`` draws, from ``numpy.random.SeedSequence(S,
spawn_key=(i,))`` and in this order: the seed of its sensor noise, its command
tick over the gait cycle (steps ``first_step`` and ``first_step + 1``; or the
fixed ``tc``), and its disturbance from the :class:`DisturbanceSpec`. Nothing
else enters a trial, so it is the same wherever and whenever it runs.

A trial walks the robot from standing to the command tick under the drawn
model error, floor and sensor disturbance (a trial whose disturbance acts only
after the command reuses a per-worker snapshot of the nominal walk, which is
the same walk bit for bit), snapshots there, and runs every method's stop from
that snapshot with the push timed from the command: every method sees the same
draw (a paired comparison). Methods that install the identical plan share one
simulation (``shared_with``), as in :mod:`hrpstop.runs.sweep`. A walk that
falls before the command (model error, low friction) is recorded with
``walk_fell`` and no method results.

Output folder:

* ``params.json``: what the results depend on and its hash (everything but the
  trial count, so a rerun with more trials extends the run);
* ``trials.jsonl``: one line per trial, appended and flushed as each finishes; a
  rerun reads it and runs only the missing trials. Sorted by trial index at the end;
* ``runs.jsonl``: one line per invocation (backend, workers, trials run, wall time);
* ``robustness.json``, ``robustness.md``, ``trials.csv``, ``success_vs_push.png``:
  the summary (:mod:`hrpstop.robustness.summary`), written atomically at the end.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hrpstop.atomic import atomic_write_text
from hrpstop.errors import ConfigError, HrpstopError, SimulationError
from hrpstop.robustness.spec import DisturbanceSpec
from hrpstop.sim.disturbances import Disturbance, DisturbanceState

__all__ = [
    "FORMAT",
    "MonteCarloConfig",
    "OutputFolderError",
    "TrialDraw",
    "draw_trial",
    "load_trials",
    "run_montecarlo",
    "run_trial",
]

FORMAT = "hrpstop-montecarlo/1"
DEFAULT_METHODS = ("map3d", "map2d", "finish-step", "capture-point")
PARAMS_FILE = "params.json"
TRIALS_FILE = "trials.jsonl"
RUNS_FILE = "runs.jsonl"
_FOREIGN = ("sweep.jsonl", "summary.json", "robustness.json", TRIALS_FILE)


class OutputFolderError(HrpstopError):
    """The output folder holds results of other parameters (or of an unknown run)."""


@dataclass(frozen=True)
class MonteCarloConfig:
    """What a Monte Carlo runs (everything but ``trials`` fixes the results).

    Attributes:
        spec: The disturbance distribution.
        trials: Trials to run (indices 0 .. trials - 1).
        seed: Master seed; trial i derives its own from (seed, i).
        methods: Stop methods, each run on every trial.
        robot: Robot name (None: the default robot).
        n_steps: Full-length steps of the walk.
        first_step: The command times are drawn over steps ``first_step``, ``first_step + 1``.
        tc: A fixed command time on step ``first_step``'s phase clock [s] instead.
        map_path: Criteria map file for the map methods (default: the disk cache).
    """

    spec: DisturbanceSpec
    trials: int
    seed: int = 0
    methods: tuple[str, ...] = DEFAULT_METHODS
    robot: str | None = None
    n_steps: int = 6
    first_step: int = 3
    tc: float | None = None
    map_path: str | None = None

    def __post_init__(self) -> None:
        from hrpstop.stopping.methods import list_methods

        known = list_methods()
        bad = [m for m in self.methods if m not in known]
        if bad or not self.methods or len(set(self.methods)) != len(self.methods):
            raise ConfigError(
                f"Monte Carlo methods={list(self.methods)}: give distinct names from "
                f"{', '.join(known)}"
            )
        for name in ("trials", "seed", "n_steps", "first_step"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool):
                raise ConfigError(f"{name}={v!r} must be an integer")
        if self.trials < 1:
            raise ConfigError(f"trials={self.trials} must be >= 1")
        if self.seed < 0:
            raise ConfigError(f"seed={self.seed} must be >= 0")
        if not 0 <= self.first_step <= self.n_steps - 2:
            raise ConfigError(
                f"first_step={self.first_step}; valid: 0..{self.n_steps - 2} "
                f"for n_steps={self.n_steps}"
            )
        if not isinstance(self.spec, DisturbanceSpec):
            raise ConfigError(f"spec must be a DisturbanceSpec, got {type(self.spec).__name__}")
        self.cycle()  # validates robot and tc

    def cycle(self) -> tuple[float, int, float, int | None]:
        """(cycle start [s], ticks in the cycle, control period [s], the fixed tick or None)."""
        return _cycle(self.robot, self.n_steps, self.first_step, self.tc)

    def params(self) -> dict[str, Any]:
        """Everything the results depend on (not ``trials``), JSON-ready."""
        from hrpstop import __version__

        robot, _, _ = _walk(self.robot, self.n_steps)
        return {
            "format": FORMAT,
            "hrpstop": __version__,
            "spec": self.spec.text(),
            "seed": self.seed,
            "methods": list(self.methods),
            "robot": robot.name,
            "n_steps": self.n_steps,
            "first_step": self.first_step,
            "tc": self.tc,
            "map_path": None if self.map_path is None else str(Path(self.map_path).resolve()),
        }

    def key(self) -> str:
        """16 hex digits of the SHA-256 of :meth:`params`."""
        return _key(self)


@functools.lru_cache(maxsize=16)
def _key(cfg: MonteCarloConfig) -> str:
    text = json.dumps(cfg.params(), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@functools.lru_cache(maxsize=16)
def _cycle(
    robot: str | None, n_steps: int, first_step: int, tc: float | None
) -> tuple[float, int, float, int | None]:
    from hrpstop.control.walking import WalkingConfig
    from hrpstop.runs.sweep import command_grid
    from hrpstop.stopping.injector import command_time

    _, _, plan = _walk(robot, n_steps)
    dt = WalkingConfig().control_dt
    t0, n = command_grid(plan, first_step, dt)
    fixed = None
    if tc is not None:
        t = command_time(plan, dt, tc=tc, step=first_step)
        fixed = round((t - t0) / dt)
    return t0, n, dt, fixed


@dataclass(frozen=True)
class TrialDraw:
    """What trial ``index`` drew.

    Attributes:
        index: Trial index.
        tick: Command tick from the start of the gait cycle [1] (× dt in [s]).
        disturbance: Its disturbance (``seed``: its sensor-noise seed).
    """

    index: int
    tick: int
    disturbance: Disturbance


def draw_trial(cfg: MonteCarloConfig, index: int) -> TrialDraw:
    """Trial ``index``'s draw (a pure function of ``cfg.seed``, ``cfg.spec`` and ``index``)."""
    _, n, _, fixed = cfg.cycle()
    rng = np.random.default_rng(np.random.SeedSequence(cfg.seed, spawn_key=(index,)))
    noise_seed = int(rng.integers(0, 2**31 - 1))
    tick = fixed if fixed is not None else int(rng.integers(0, n))
    return TrialDraw(index, tick, cfg.spec.draw(rng, noise_seed))


def _walk(robot_name: str | None, n_steps: int) -> tuple[Any, Any, Any]:
    from hrpstop.pattern.gait import straight_walk
    from hrpstop.robots.registry import get_robot
    from hrpstop.runs.walk import walk_params_for

    robot = get_robot(robot_name)
    walk = walk_params_for(robot, n_steps)
    return robot, walk, straight_walk(walk)


def acts_after_command(d: Disturbance) -> bool:
    """Whether the disturbance leaves the walk before the command nominal (push only)."""
    return not d.changes_model and d.ft_noise == 0.0 and d.ft_delay == 0.0


# ---- worker side ----------------------------------------------------------------------------
# Per thread (a Dask worker may run several trials at once in threads): the prepared
# methods and a snapshot of the nominal walk at the cycle start. Both are restored or
# used read-only, so a trial never depends on what ran before it in the same worker.
_LOCAL = threading.local()


@dataclass
class _Context:
    robot: Any
    walk: Any
    plan: Any
    t0: float
    methods: dict[str, Any]
    session: Any
    start: Any


def _context(cfg: MonteCarloConfig) -> _Context:
    cache: dict[str, _Context] = getattr(_LOCAL, "contexts", None) or {}
    _LOCAL.contexts = cache
    key = cfg.key()
    if key not in cache:
        from hrpstop.runs.session import Session
        from hrpstop.runs.trial import prepare_method

        robot, walk, plan = _walk(cfg.robot, cfg.n_steps)
        session = Session(robot, plan)
        t0, _, _, _ = cfg.cycle()
        session.advance_to(t0)
        methods = {m: prepare_method(m, session, walk, cfg.map_path) for m in cfg.methods}
        cache.clear()  # one run at a time per worker thread
        cache[key] = _Context(robot, walk, plan, t0, methods, session, session.snapshot())
    return cache[key]


def _clean(v: Any) -> Any:
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _method_result(run: Any, first: Any, shared: str | None, pushed: float | None) -> dict:
    m = run.metrics
    o = first  # this method's own decision (its plan equals the owner's when shared)
    return {
        k: _clean(v)
        for k, v in {
            "shared_with": shared,
            "phase": o.phase,
            "step": o.step_index,
            "tc": None if o.tc is None else round(o.tc, 9),
            "rule": o.rule,
            "s1": o.s1,
            "ts1": o.ts1,
            "landing_soon": bool(o.landing_soon),
            "speed_ratio": o.speed_ratio,
            "fell": bool(m.fell),
            "fall_reason": m.fall_reason,
            "fall_after_command": None
            if m.fall_time is None or m.command_time is None
            else round(m.fall_time - m.command_time, 9),
            "at_rest": bool(m.at_rest),
            "com_travel_after_command": m.com_travel_after_command,
            "time_to_rest": m.time_to_rest,
            "max_zmp_error": m.max_zmp_error,
            "min_support_margin": m.min_support_margin,
            "steps_after_command": m.steps_after_command,
            "push_applied": pushed,
        }.items()
    }


def run_trial(cfg: MonteCarloConfig, index: int) -> dict[str, Any]:
    """Run trial ``index`` for every method; its JSON line (a dict; no wall-clock fields)."""
    from hrpstop.runs.session import Session
    from hrpstop.runs.stop_run import MAX_AFTER_END, stop_run
    from hrpstop.stopping.controller import StopController

    ctx = _context(cfg)
    draw = draw_trial(cfg, index)
    d = draw.disturbance
    dt = ctx.session.dt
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
        session = ctx.session
        session.restore(ctx.start)
        session.advance_to(t_cmd)
        base = session.sim.model.body(ctx.robot.base_body).id
        session.disturbance = DisturbanceState(d, base, dt)
        session.disturbance.reference_time = math.inf
    else:
        session = Session(ctx.robot, ctx.plan, disturbance=d, push_reference_time=math.inf)
        try:
            session.advance_to(t_cmd)
        except SimulationError as error:
            line["walk_fell"] = str(error)
            return line
    snap = session.snapshot()
    done: dict[Any, tuple[str, Any, float | None]] = {}
    for name in cfg.methods:
        session.restore(snap)
        first = StopController(session.controller, ctx.methods[name]).command()
        key = (first.plan, first.rule == "stop_in_place")
        if key in done:  # the same plan from the same state: the identical trial
            owner, run, pushed = done[key]
            line["results"][name] = _method_result(run, first, owner, pushed)
            continue
        session.restore(snap)
        session.disturbance.reference_time = session.time  # the push counts from the command
        stopper = StopController(session.controller, ctx.methods[name])
        end = session.controller.plan.end_time + MAX_AFTER_END + 5.0
        run = stop_run(session, stopper, None, timeout=end, record_trace=False)
        pushed = float(session.disturbance.pushed)
        done[key] = (name, run, pushed)
        line["results"][name] = _method_result(run, first, None, pushed)
    session.restore(snap)
    return line


# ---- the output folder ----------------------------------------------------------------------
def _differences(old: dict[str, Any], new: dict[str, Any]) -> str:
    keys = sorted(set(old) | set(new))
    diffs = [f"{k}: {old.get(k)!r} -> {new.get(k)!r}" for k in keys if old.get(k) != new.get(k)]
    return "; ".join(diffs) or "(hash differs)"


def check_folder(out: Path, cfg: MonteCarloConfig) -> None:
    """Refuse a folder with results of other parameters (or results without ``params.json``).

    Raises:
        OutputFolderError: What differs, and what to do.
    """
    params = out / PARAMS_FILE
    if params.is_file():
        try:
            head = json.loads(params.read_text())
            old_key, old_params = head["key"], head["params"]
        except (ValueError, KeyError, TypeError) as error:
            raise OutputFolderError(
                f"{params} is not a Monte Carlo parameters file ({error}); use another --out"
            ) from None
        if old_key != cfg.key():
            raise OutputFolderError(
                f"{out} holds Monte Carlo results of other parameters "
                f"({_differences(old_params, cfg.params())}); use another --out, or rerun "
                "with the same parameters to resume"
            )
        return
    present = [name for name in _FOREIGN if (out / name).exists()]
    if present:
        raise OutputFolderError(
            f"{out} holds results ({', '.join(present)}) but no {PARAMS_FILE}: they are not "
            "from this Monte Carlo; use another --out"
        )


def load_trials(out: str | os.PathLike[str], key: str | None = None) -> dict[int, dict]:
    """The finished trials in ``out/trials.jsonl`` by index (first copy of each index).

    Unparsable lines (a trial cut off mid-write) are skipped.

    Raises:
        OutputFolderError: A line of another run (``key`` differs).
    """
    path = Path(out) / TRIALS_FILE
    found: dict[int, dict] = {}
    if not path.is_file():
        return found
    for text in path.read_text().splitlines():
        try:
            line = json.loads(text)
            index = int(line["trial"])
        except (ValueError, KeyError, TypeError):
            continue
        if key is not None and line.get("key") != key:
            raise OutputFolderError(
                f"{path} has a trial of another run (key {line.get('key')!r}, expected "
                f"{key!r}); use another --out"
            )
        found.setdefault(index, line)
    return found


def _dump(line: dict) -> str:
    return json.dumps(line, sort_keys=True, allow_nan=False)


def run_montecarlo(
    cfg: MonteCarloConfig,
    out_dir: str | os.PathLike[str],
    workers: int = 2,
    scheduler: str | None = None,
    progress: bool = False,
    on_trial: Callable[[dict], None] | None = None,
    max_new_trials: int | None = None,
    bins: int = 6,
) -> dict[str, Any]:
    """Run (or resume) a Monte Carlo into ``out_dir``; return lines, summary and files.

    Everything is checked before the first trial: the folder (:func:`check_folder`),
    the scheduler (reachable, with workers), the criteria maps (built once here).

    Args:
        cfg: What to run.
        out_dir: Output folder (created; resumed when it holds this run's trials).
        workers: Local worker processes (1: in this process).
        scheduler: ``tcp://HOST:PORT`` of a Dask scheduler instead of the local pool.
        progress: Show a progress bar on standard error.
        on_trial: Called with each finished line, after it is on disk (may raise to stop).
        max_new_trials: Run at most this many missing trials now (the summary is
            written only once every trial is there).
        bins: Push-magnitude bins of the summary.

    Raises:
        OutputFolderError: The folder holds other results.
        SchedulerError: The scheduler is unreachable.
    """
    from tqdm import tqdm

    from hrpstop.robustness.backends import open_backend
    from hrpstop.robustness.summary import write_summary

    out = Path(out_dir)
    check_folder(out, cfg)
    key = cfg.key()
    done = load_trials(out, key)
    todo = [i for i in range(cfg.trials) if i not in done]
    if max_new_trials is not None:
        todo = todo[: max(0, max_new_trials)]
    with open_backend(workers, scheduler) as backend:
        out.mkdir(parents=True, exist_ok=True)
        if not (out / PARAMS_FILE).is_file():
            head = {"key": key, "params": cfg.params()}
            atomic_write_text(out / PARAMS_FILE, json.dumps(head, indent=2) + "\n")
        _prebuild_maps(cfg)
        path = out / TRIALS_FILE
        # Rewrite what is there cleanly (drops a line cut off by a kill) before appending.
        atomic_write_text(path, "".join(_dump(line) + "\n" for line in done.values()))
        wall = time.perf_counter()
        bar = tqdm(total=len(todo), desc="Monte Carlo trials", unit="trial",
                   file=sys.stderr, disable=not progress)  # fmt: skip
        facts = backend.describe()
        ran = 0
        try:
            with open(path, "a", encoding="utf-8") as stream:
                for line in backend.run(run_trial, [(cfg, i) for i in todo]):
                    stream.write(_dump(line) + "\n")
                    stream.flush()
                    os.fsync(stream.fileno())
                    done.setdefault(line["trial"], line)
                    ran += 1
                    bar.update(1)
                    if on_trial is not None:
                        on_trial(line)
        finally:  # a log of every invocation, interrupted or not (wall times add up)
            bar.close()
            wall = time.perf_counter() - wall
            record = dict(facts, wall_s=round(wall, 3), trials=ran, cpu_count=os.cpu_count())
            with open(out / RUNS_FILE, "a", encoding="utf-8") as log:
                log.write(json.dumps(record, sort_keys=True) + "\n")
    ordered = [done[i] for i in sorted(done)]
    atomic_write_text(path, "".join(_dump(line) + "\n" for line in ordered))
    lines = [line for line in ordered if line["trial"] < cfg.trials]
    result: dict[str, Any] = {"lines": lines, "complete": len(lines) == cfg.trials}
    run_facts = dict(facts, wall_s=wall, trials_run_now=ran, cpu_count=os.cpu_count())
    if result["complete"]:
        summary, files = write_summary(lines, cfg, out, bins=bins, run=run_facts)
        result.update(summary=summary, files=files)
    else:
        result.update(summary=None, files={"trials": str(path)}, run=run_facts)
    return result


def _prebuild_maps(cfg: MonteCarloConfig) -> None:
    """Build and cache the criteria maps once, before the workers start."""
    from hrpstop.runs.session import Session
    from hrpstop.runs.trial import prepare_method

    robot, walk, plan = _walk(cfg.robot, cfg.n_steps)
    probe = Session(robot, plan, settle=0.0)
    for m in cfg.methods:
        prepare_method(m, probe, walk, cfg.map_path)


def config_from_params(params: dict[str, Any], trials: int) -> MonteCarloConfig:
    """The config recorded in a ``params.json`` (for re-summarizing a folder)."""
    from hrpstop.robustness.spec import parse_spec

    return MonteCarloConfig(
        spec=parse_spec(params["spec"]),
        trials=trials,
        seed=params["seed"],
        methods=tuple(params["methods"]),
        robot=params["robot"],
        n_steps=params["n_steps"],
        first_step=params["first_step"],
        tc=params["tc"],
        map_path=params["map_path"],
    )
