"""Stop trials at every 5 ms of a full gait cycle, for several methods, in parallel.

A gait cycle is two steps (both single supports and both double supports): 360
command times at the 5 ms control period. Each worker process walks the robot
once from standing to the start of the cycle and keeps that snapshot
(:meth:`Session.snapshot`); a task restores it, ticks forward to its first
command time and, at each command tick, snapshots again and runs every method's
stop from there. The physics and the controller continue bit for bit from a
snapshot, so each trial is the trial that walking from standing would give,
without the walk.

Two methods that install the same plan at the same tick (e.g. every method in
double support, where all stop in place, or ``map3d`` and ``online`` when they
agree) would run the identical deterministic trial: it is simulated once and its
row is shared (``shared_with`` names the method whose run it is).

With a :class:`~hrpstop.sim.disturbances.Disturbance` (``SweepConfig.disturbance``)
every trial is disturbed the same way: model error, floor and sensor noise act
from the start of the walk, and the push comes ``push_time`` after each
trial's own command tick. (Random disturbances, drawn per trial, are the Monte
Carlo of :mod:`hrpstop.robustness`.)
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any

from hrpstop.control.ik_interface import IkGains, ik_gains_for
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.errors import ConfigError
from hrpstop.provenance import provenance
from hrpstop.robots.loading import robot_digest
from hrpstop.robots.registry import robot_reference
from hrpstop.runs.result import TrialResult
from hrpstop.runs.spec import TrialSpec
from hrpstop.runs.stop_run import MAX_AFTER_END, run_stop
from hrpstop.runs.sweep_report import COLUMNS, summarize
from hrpstop.runs.trial import build_trial
from hrpstop.sim.disturbances import Disturbance
from hrpstop.stopping.methods import list_methods

__all__ = ["ALL_METHODS", "COLUMNS", "SweepConfig", "command_grid", "run_sweep"]

#: ``--method all``: the paper's method, the previous one it compares against
#: (``map2d``, Fig. 4, V_L = ``vl_2d``), the same timing at map3d's V_L, the online
#: criteria on the generator's and on the estimated state, and the naive baseline.
ALL_METHODS = (
    "map3d", "map2d", "constant-timing", "online", "online-estimated", "finish-step"
)  # fmt: skip


@dataclass(frozen=True)
class SweepConfig:
    """What a sweep runs.

    Attributes:
        methods: Method names.
        robot: Robot name, or the path of a robot ``.toml`` file (made absolute
            here, for the workers); None: the default robot.
        first_step: The cycle is steps ``first_step`` and ``first_step + 1``.
        n_steps: Full-length steps of the walk.
        stride: Every ``stride``-th command tick of the cycle (1: all 360).
        ticks: Explicit command ticks from the cycle start (overrides ``stride``).
        workers: Worker processes.
        chunk: Command ticks per task.
        map_path: Criteria map file (default: the disk cache).
        disturbance: The same disturbance in every trial (push timed from each
            trial's command), or None.
        ending: The stop ending (None: the map's, else ``close``).
        controller: The walking controller's configuration of every trial.
    """

    methods: tuple[str, ...] = ALL_METHODS
    robot: str | None = None
    first_step: int = 4
    n_steps: int = 8
    stride: int = 1
    ticks: tuple[int, ...] | None = None
    workers: int = 2
    chunk: int = 6
    map_path: str | None = None
    disturbance: Disturbance | None = None
    ending: str | None = None
    controller: WalkingConfig = field(default_factory=WalkingConfig)

    def spec(self, method: str | None) -> TrialSpec:
        """The trial each command tick runs with ``method`` (None: the walk to the commands)."""
        return TrialSpec(
            robot=self.robot,
            n_steps=self.n_steps,
            method=method,
            disturbance=self.disturbance,
            map_path=self.map_path,
            ending=self.ending,
            controller=self.controller,
        )

    def __post_init__(self) -> None:
        object.__setattr__(self, "robot", robot_reference(self.robot))
        known = list_methods()
        bad = [m for m in self.methods if m not in known]
        if bad or not self.methods:
            raise ConfigError(f"sweep methods={list(self.methods)}; valid: {', '.join(known)}")
        if self.stride < 1 or self.workers < 1 or self.chunk < 1:
            raise ConfigError(
                f"stride={self.stride}, workers={self.workers}, chunk={self.chunk}: "
                "each must be >= 1"
            )
        if not 0 <= self.first_step <= self.n_steps - 2:
            raise ConfigError(
                f"first_step={self.first_step}; valid: 0..{self.n_steps - 2} "
                f"for n_steps={self.n_steps}"
            )


def command_grid(plan: Any, first_step: int, dt: float) -> tuple[float, int]:
    """(cycle start time [s], ticks in the cycle) of steps ``first_step``, ``first_step + 1``."""
    t0 = plan.steps[first_step].liftoff_time
    t1 = plan.steps[first_step + 2].liftoff_time
    return t0, round((t1 - t0) / dt)


# ---- worker side ----------------------------------------------------------------------------
_WORKER: dict[str, Any] = {}


def _init_worker(cfg: SweepConfig) -> None:
    # A stop trial's session: no push while walking to the commands (each trial's
    # command starts its push clock).
    trial = build_trial(cfg.spec(cfg.methods[0]))
    t0, _ = command_grid(trial.plan, cfg.first_step, trial.session.dt)
    trial.session.advance_to(t0)
    methods = {m: cfg.spec(m).stop_method() for m in cfg.methods}
    _WORKER.update(cfg=cfg, trial=trial, t0=t0, start=trial.session.snapshot(), methods=methods)
    _WORKER["error"] = _left_its_plan(trial, t0)


def _left_its_plan(trial: Any, t0: float) -> str | None:
    """Why the undisturbed walk to the cycle no longer follows the plan (None if it does).

    A controller that changes its own plan on the way (the push recovery's step
    adjustment) would hand every command a robot that is already stopping: the rows
    would all say ``already_ending`` and count as passes.
    """
    controller = trial.session.controller
    if controller.plan.steps == trial.plan.steps:
        return None
    moves = getattr(controller.step_adjustment, "adjustments", [])
    why = (
        f"the step adjustment moved a step {len(moves)} time(s), first at t = "
        f"{moves[0].time:.3f} s, and the robot stopped"
        if moves
        else "the controller changed its plan"
    )
    return (
        f"the undisturbed walk to the sweep's cycle (t = {t0:.3f} s) left its plan: {why}; "
        "every command would find the robot already stopping. Valid: a controller whose "
        "undisturbed walk follows its plan (on small soles, without --step-adjustment; "
        "docs/balance.md)"
    )


def _row(result: TrialResult, t_cycle: float, shared: str | None, wall: float) -> dict[str, Any]:
    row = result.to_row()
    row.update(t_cycle=round(t_cycle, 9), shared_with=shared, trial_wall_s=wall)
    return {c: row[c] for c in COLUMNS}


def _run_ticks(ticks: list[int]) -> tuple[list[dict], int]:
    """Run every method at each command tick (from the cycle start); rows and trials simulated."""
    w = _WORKER
    if w["error"] is not None:
        raise ConfigError(w["error"])
    cfg, trial = w["cfg"], w["trial"]
    session = trial.session
    session.restore(w["start"])
    rows: list[dict] = []
    simulated = 0
    for k in sorted(ticks):
        session.advance_to(w["t0"] + k * session.dt)
        snap = session.snapshot()
        done: dict[Any, tuple[str, Any]] = {}
        for name in cfg.methods:
            method = w["methods"][name]
            session.restore(snap)
            wall = time.perf_counter()
            first = trial.stopper(method).command()
            key = (first.plan, first.rule == "stop_in_place")
            if key in done:
                owner, result = done[key]
                # The same plan from the same state: the identical trial. Keep this
                # method's own decision fields, share the measured ones.
                shared = dataclasses.replace(
                    TrialResult.of(trial.robot.name, name, first, result.metrics),
                    push_applied=result.push_applied,
                    disturbance=result.disturbance,
                    ending=method.ending.kind,
                    balance=result.balance,
                )
                rows.append(_row(shared, k * session.dt, owner, 0.0))
                continue
            session.restore(snap)
            end = session.controller.plan.end_time + MAX_AFTER_END + 5.0
            run = run_stop(session, trial.stopper(method), None, timeout=end, record_trace=False)
            simulated += 1
            result = trial.result(run, method)
            done[key] = (name, result)
            rows.append(_row(result, k * session.dt, None, time.perf_counter() - wall))
        session.restore(snap)
    return rows, simulated


# ---- parent side ----------------------------------------------------------------------------
def run_sweep(cfg: SweepConfig, progress: bool = True) -> dict[str, Any]:
    """Run the sweep; return ``{"rows", "summary"}`` (rows sorted by method, command time)."""
    from tqdm import tqdm

    base = cfg.spec(None)
    robot = base.robot_description
    digest = robot_digest(robot)  # before the run: a robot file edited meanwhile is not this run's
    for m in cfg.methods:  # build and cache the criteria map once, before the workers start
        cfg.spec(m).stop_method()
    _, n = command_grid(base.plan, cfg.first_step, base.dt)
    ticks = list(cfg.ticks) if cfg.ticks is not None else list(range(0, n, cfg.stride))
    bad = [k for k in ticks if not 0 <= k < n]
    if bad:
        raise ConfigError(f"command ticks {bad[:5]} are outside the cycle; valid: 0..{n - 1}")
    chunks = [ticks[i : i + cfg.chunk] for i in range(0, len(ticks), cfg.chunk)]
    rows: list[dict] = []
    simulated = 0
    wall = time.perf_counter()
    bar = tqdm(
        total=len(ticks) * len(cfg.methods), desc="stop trials", unit="trial",
        file=sys.stderr, disable=not progress,
    )  # fmt: skip
    with ProcessPoolExecutor(cfg.workers, initializer=_init_worker, initargs=(cfg,)) as pool:
        futures = {pool.submit(_run_ticks, c): c for c in chunks}
        for fut in as_completed(futures):
            got, sim_count = fut.result()
            rows += got
            simulated += sim_count
            bar.update(len(got))
    bar.close()
    wall = time.perf_counter() - wall
    order = {m: i for i, m in enumerate(cfg.methods)}
    rows.sort(key=lambda r: (order[r["method"]], r["t_cycle"]))
    summary = summarize(rows, cfg)
    summary.update(
        wall_s=wall,
        rows=len(rows),
        trials_simulated=simulated,
        trials_per_s=len(rows) / wall,
        simulated_trials_per_s=simulated / wall,
        workers=cfg.workers,
        cycle_ticks=n,
        dt=base.dt,
        robot=robot.name,
        robot_digest=digest,
        cpu_count=os.cpu_count(),
        disturbance=None if cfg.disturbance is None else cfg.disturbance.to_dict(),
        angular_momentum_task=not _ik_gains(cfg.controller, robot).free_angular_momentum,
        ramp_feedforward=cfg.controller.ramp_feedforward,
        provenance=provenance(),
    )
    return {"rows": rows, "summary": summary}


def _ik_gains(controller: WalkingConfig, robot: Any) -> IkGains:
    """The IK gains the trials ran with: the configuration's, else the robot's defaults."""
    if isinstance(controller.ik_gains, IkGains):
        return controller.ik_gains
    return ik_gains_for(robot)
