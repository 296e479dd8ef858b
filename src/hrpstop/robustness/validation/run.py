"""Run (or resume) a map validation into a folder; summarize it when every cell is there.

Output folder:

* ``params.json``: what the results depend on (robot, the map's fingerprint, the
  command times, landing times per t_c, offsets, controller) and its hash;
* ``cells.jsonl``: one line per forced stop, appended and flushed as each group
  finishes; a rerun runs only the missing cells;
* ``runs.jsonl``: one line per invocation (backend, workers, cells run, wall time);
* ``validation.json``, ``validation.md`` and ``slice_tc*.png``: the summary
  (:mod:`.summary`) and the slices (:mod:`hrpstop.viz.validation_plots`), written
  atomically at the end.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections import defaultdict
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from hrpstop.atomic import atomic_write_text
from hrpstop.errors import ConfigError
from hrpstop.provenance import source_commit
from hrpstop.robustness.folder import check_folder, load_trials
from hrpstop.robustness.validation.config import Cell, ValidationConfig, map_cells
from hrpstop.robustness.validation.summary import DEFAULT_VLS, summarize
from hrpstop.robustness.validation.trial import run_group

__all__ = ["CELLS_FILE", "rejudge", "run_validation", "vl_verdicts"]

PARAMS_FILE = "params.json"
CELLS_FILE = "cells.jsonl"
RUNS_FILE = "runs.jsonl"
SUMMARY_FILE = "validation.json"
_FOREIGN = (CELLS_FILE, SUMMARY_FILE, "trials.jsonl", "sweep.jsonl", "summary.json")
WHAT = "map validation"


def _dump(line: dict) -> str:
    return json.dumps(line, sort_keys=True, allow_nan=False)


def rejudge(lines: list[dict[str, Any]], cmap: Any) -> list[dict[str, Any]]:
    """The lines with the map's verdict (``map_admissible``, ``inside``) computed on ``cmap`` now.

    The summary judges with the criteria of the map being validated, whatever
    the worker recorded.
    """
    from hrpstop.stopping.methods.forced import map_verdict

    out = []
    for ln in lines:
        v = map_verdict(cmap, ln["tc"], ln["s1"], ln["ts1"])
        out.append(dict(ln, map_admissible=v["admissible"], inside=v["inside"]))
    return out


def vl_verdicts(
    cfg: ValidationConfig, lines: list[dict[str, Any]], vls: Sequence[float]
) -> dict[float, list[bool]]:
    """Per V_L [m]: the verdict of the robot's map at that V_L on each tested cell."""
    from hrpstop.stopping.mapcache import cached_map
    from hrpstop.stopping.methods.forced import map_verdict

    spec = cfg.spec()
    out = {}
    for vl in vls:
        cmap, _, _ = cached_map(spec.map_config(vl=vl))
        out[float(vl)] = [
            map_verdict(cmap, ln["tc"], ln["s1"], ln["ts1"])["admissible"] for ln in lines
        ]
    return out


def run_validation(
    cfg: ValidationConfig,
    out_dir: str | os.PathLike[str],
    workers: int = 2,
    scheduler: str | None = None,
    progress: bool = False,
    vls: Sequence[float] | None = None,
    on_group: Callable[[list[dict]], None] | None = None,
    max_new_groups: int | None = None,
) -> dict[str, Any]:
    """Run (or resume) ``cfg`` into ``out_dir``; return the lines, the summary and the files.

    The folder, the scheduler and the map are checked (and the map built) before
    the first trial.

    Args:
        cfg: What to validate.
        out_dir: Output folder (created; resumed when it holds this validation's cells).
        workers: Local worker processes (1: in this process).
        scheduler: ``tcp://HOST:PORT`` of a Dask scheduler instead of the local pool.
        progress: A progress bar on standard error.
        vls: V_L candidates [m] to re-judge the cells with (default: :data:`DEFAULT_VLS`
            when the robot's own map is validated, none for a map file).
        on_group: Called with each finished group's lines, after they are on disk.
        max_new_groups: Run at most this many missing (t_c, T_s1) groups now.

    Raises:
        OutputFolderError: The folder holds other results.
        SchedulerError: The scheduler is unreachable.
    """
    from tqdm import tqdm

    from hrpstop.robustness.backends import open_backend

    out = Path(out_dir)
    check_folder(out, cfg, WHAT, _FOREIGN)
    cmap = cfg.load_map()  # built and cached here, before the workers start
    cells = map_cells(cfg, cmap)
    if not cells:
        raise ConfigError(f"the map admits no stop at the command times {cfg.command_times()}")
    key = cfg.key()
    done = load_trials(out, key, CELLS_FILE, "cell")
    groups: dict[tuple[float, float], list[Cell]] = defaultdict(list)
    for c in cells:
        if c.index not in done:
            groups[(c.tc, c.ts1)].append(c)
    todo = [groups[k] for k in sorted(groups)]
    if max_new_groups is not None:
        todo = todo[: max(0, max_new_groups)]
    with open_backend(workers, scheduler) as backend:
        out.mkdir(parents=True, exist_ok=True)
        if not (out / PARAMS_FILE).is_file():
            head = {"key": key, "params": cfg.params()}
            atomic_write_text(out / PARAMS_FILE, json.dumps(head, indent=2) + "\n")
        path = out / CELLS_FILE
        atomic_write_text(path, "".join(_dump(ln) + "\n" for ln in done.values()))
        wall = time.perf_counter()
        bar = tqdm(total=sum(map(len, todo)), desc="forced stops", unit="trial",
                   file=sys.stderr, disable=not progress)  # fmt: skip
        facts = dict(backend.describe(), commit=source_commit())
        ran = 0
        try:
            with open(path, "a", encoding="utf-8") as stream:
                for got in backend.run(run_group, [(cfg, g) for g in todo]):
                    stream.write("".join(_dump(ln) + "\n" for ln in got))
                    stream.flush()
                    os.fsync(stream.fileno())
                    for ln in got:
                        done.setdefault(ln["cell"], ln)
                    ran += len(got)
                    bar.update(len(got))
                    if on_group is not None:
                        on_group(got)
        finally:
            bar.close()
            wall = time.perf_counter() - wall
            record = dict(facts, wall_s=round(wall, 3), cells=ran, cpu_count=os.cpu_count())
            with open(out / RUNS_FILE, "a", encoding="utf-8") as log:
                log.write(json.dumps(record, sort_keys=True) + "\n")
    lines = [done[i] for i in sorted(done) if i < len(cells)]
    atomic_write_text(path, "".join(_dump(ln) + "\n" for ln in lines))
    run_facts = dict(facts, wall_s=wall, cells_run_now=ran, cpu_count=os.cpu_count())
    result: dict[str, Any] = {"lines": lines, "complete": len(lines) == len(cells)}
    if not result["complete"]:
        result.update(summary=None, files={"cells": str(path)}, run=run_facts)
        return result
    if vls is None:
        vls = DEFAULT_VLS if cfg.map_path is None else ()
    lines = rejudge(lines, cmap)
    summary = summarize(lines, vl_verdicts(cfg, lines, vls) if vls else None)
    summary.update(robot=cfg.params()["robot"], vl_map=float(cmap.config.vl_x),
                   key=key, run=run_facts)  # fmt: skip
    files = _write_summary(out, summary, lines, cfg)
    result.update(summary=summary, files=files)
    return result


def _write_summary(
    out: Path, summary: dict[str, Any], lines: list[dict[str, Any]], cfg: ValidationConfig
) -> dict[str, str]:
    from hrpstop.robustness.validation.report import markdown
    from hrpstop.viz.validation_plots import plot_slices

    files = {"cells": str(out / CELLS_FILE)}
    atomic_write_text(out / SUMMARY_FILE, json.dumps(summary, indent=2, sort_keys=True) + "\n")
    files["summary"] = str(out / SUMMARY_FILE)
    figures = plot_slices(lines, cfg.load_map(), out, worst_tc=summary["worst_tc"])
    files.update(figures)
    atomic_write_text(out / "validation.md", markdown(summary, cfg.params(), figures))
    files["report"] = str(out / "validation.md")
    return files
