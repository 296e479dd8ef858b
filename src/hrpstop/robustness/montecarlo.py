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

import json
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hrpstop.atomic import atomic_write_text
from hrpstop.errors import ConfigError
from hrpstop.provenance import source_commit
from hrpstop.robustness.config import (
    PARAMS_FILE,
    RUNS_FILE,
    TRIALS_FILE,
    MonteCarloConfig,
    OutputFolderError,
    TrialDraw,
    acts_after_command,
    draw_trial,
    trial_spec,
)
from hrpstop.robustness.folder import check_folder, load_trials
from hrpstop.robustness.trial import run_trial

__all__ = [
    "MonteCarloConfig",
    "OutputFolderError",
    "TrialDraw",
    "acts_after_command",
    "check_folder",
    "config_from_params",
    "draw_trial",
    "load_trials",
    "run_montecarlo",
    "run_trial",
    "trial_spec",
]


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
        facts = dict(backend.describe(), commit=source_commit())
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
    for m in cfg.methods:
        trial_spec(cfg, m).stop_method()


def config_from_params(
    params: dict[str, Any], trials: int, controller: Any = None
) -> MonteCarloConfig:
    """The config recorded in a ``params.json`` (for re-summarizing a folder).

    The walking controller is recorded as its repr only: give ``controller`` (a
    ``WalkingConfig``) for a folder run with another one than the defaults. A
    controller that is not the folder's is a ``ConfigError``.
    """
    from hrpstop.robustness.spec import parse_spec

    cfg = MonteCarloConfig(
        spec=parse_spec(params["spec"]),
        trials=trials,
        seed=params["seed"],
        methods=tuple(params["methods"]),
        robot=params["robot"],
        n_steps=params["n_steps"],
        first_step=params["first_step"],
        tc=params["tc"],
        map_path=params["map_path"],
        controller=controller,
    )
    recorded = params.get("controller")
    ours = cfg.params()["controller"]
    if recorded is not None and recorded != ours:
        raise ConfigError(
            f"the folder's trials ran the controller {recorded}; this config has {ours}: "
            "pass that WalkingConfig as controller="
        )
    return cfg
