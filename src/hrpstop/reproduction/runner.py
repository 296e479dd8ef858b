"""Run every experiment script of ``experiments/`` and write the report.

Each script is loaded from its file and its ``main(argv)`` called in this
process with ``--out OUT`` (and ``--quick``), so they share imports and the
criteria-map cache; each writes ``OUT/figures/*.png`` and ``OUT/data/<name>.json``
(:mod:`hrpstop.reproduction.results`). A script that raises is reported as
failed (its traceback goes to standard error) and the others still run; the
exit code says so.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import sys
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from hrpstop.atomic import atomic_write_text
from hrpstop.errors import ConfigError
from hrpstop.reproduction.results import ExperimentResult, data_dir, load_result, script_command

__all__ = ["EXPERIMENTS", "ExperimentSpec", "experiments_dir", "run_experiments"]


@dataclass(frozen=True)
class ExperimentSpec:
    """One experiment script.

    Attributes:
        name: Its name (and its JSON's: ``data/<name>.json``).
        script: File name in ``experiments/``.
        reproduces: The paper's item.
        summary: What it does, one line.
        mujoco: Whether it runs physics trials (slower).
    """

    name: str
    script: str
    reproduces: str
    summary: str
    mujoco: bool = False


EXPERIMENTS: tuple[ExperimentSpec, ...] = (
    ExperimentSpec(
        "fig03_pattern_swap", "fig03_pattern_swap.py", "Fig. 3",
        "pattern generator: swap the previewed ZMP reference, 3rd step 0.2 -> 0.1 m",
    ),
    ExperimentSpec(
        "maps_figures", "maps_figures.py", "Figs. 4, 6-10",
        "criteria maps, minimum step length, t_f, slices at t_c = 0.2 / 0.4 s",
    ),
    ExperimentSpec(
        "paper_numbers", "paper_numbers.py", "Sec. III-B, IV (numbers)",
        "t_f, T_s1, s1, reductions: paper vs our default and variants",
    ),
    ExperimentSpec(
        "fig12_13_stop_trials", "fig12_13_stop_trials.py", "Figs. 12-13",
        "stops at t_c = 0.2 s and 0.4 s in MuJoCo on kairo (swing foot, CoM, ZMP)",
        mujoco=True,
    ),
    ExperimentSpec(
        "sec4_tc05", "sec4_tc05.py", "Sec. IV (Fig. 14)",
        "t_c = 0.5 s, 3rd step: map choice vs constant timing and the previous method "
        "(map2d, Fig. 4), in MuJoCo too",
        mujoco=True,
    ),
    ExperimentSpec(
        "method_comparison", "method_comparison.py", "methods (sweep)",
        "every method over every command time of a cycle: map3d vs the previous method "
        "(map2d, Fig. 4, V_L 0.10 m) and constant-timing; map vs estimated state",
        mujoco=True,
    ),
    ExperimentSpec(
        "map_validation", "map_validation.py", "beyond the paper",
        "does the criteria map predict physics? forced stops across its boundaries",
        mujoco=True,
    ),
)  # fmt: skip


def experiments_dir(
    explicit: str | os.PathLike[str] | None = None,
    specs: Sequence[ExperimentSpec] = EXPERIMENTS,
) -> Path:
    """The folder of the experiment scripts: ``explicit``, else the checkout's ``experiments/``.

    Args:
        explicit: The folder, if not the checkout's.
        specs: The experiments whose scripts must be there.

    Raises:
        ConfigError: If the folder does not hold the scripts (e.g. a non-editable install).
    """
    if explicit is not None:
        path = Path(explicit)
    else:
        import hrpstop

        path = Path(hrpstop.__file__).resolve().parents[2] / "experiments"
    missing = [s.script for s in specs if not (path / s.script).is_file()]
    if missing:
        raise ConfigError(
            f"experiments folder {path} lacks {missing}; run from a checkout of the repository "
            "(editable install) or pass --experiments-dir"
        )
    return path


def _load(path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"hrpstop_experiment_{path.stem}", path)
    if spec is None or spec.loader is None:
        raise ConfigError(f"cannot load the experiment script {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if not callable(getattr(module, "main", None)):
        raise ConfigError(f"{path} has no main(argv)")
    return module


def run_one(
    spec: ExperimentSpec,
    out: Path,
    quick: bool,
    directory: Path,
    extra: Sequence[str] = (),
) -> ExperimentResult:
    """Run one script; its result (``failed`` with the error if it raised or wrote none).

    Args:
        spec: The experiment.
        out: Output folder.
        quick: Pass ``--quick``.
        directory: The scripts' folder.
        extra: More arguments for the script.
    """
    argv = ["--out", str(out)] + (["--quick"] if quick else []) + list(extra)
    command = script_command(spec.script, out, quick) + "".join(f" {a}" for a in extra)
    t0 = time.perf_counter()
    log = io.StringIO()  # the scripts' prints; shown only if one fails
    try:
        with contextlib.redirect_stdout(log):
            code = _load(directory / spec.script).main(argv)
        if code:
            raise RuntimeError(f"main() returned exit code {code}")
        result = load_result(data_dir(out) / f"{spec.name}.json")
    except Exception as error:  # reported as failed, with its output and traceback on stderr
        sys.stderr.write(log.getvalue())
        traceback.print_exc(file=sys.stderr)
        return ExperimentResult(
            name=spec.name,
            reproduces=spec.reproduces,
            title=spec.summary,
            command=command,
            quick=quick,
            status="failed",
            reason=f"{type(error).__name__}: {error}",
            seconds=time.perf_counter() - t0,
        )
    return result


def run_experiments(
    out: str | os.PathLike[str],
    quick: bool = False,
    only: Sequence[str] | None = None,
    directory: str | os.PathLike[str] | None = None,
    progress: bool = True,
    command: str | None = None,
    sweep_from: str | os.PathLike[str] | None = None,
    validation_from: Sequence[str | os.PathLike[str]] = (),
) -> tuple[list[ExperimentResult], Path]:
    """Run the experiments (all, or those named in ``only``) and write ``out/report.md``.

    With ``only``, the report also shows the other experiments' earlier results found
    in ``out/data`` (each row with the command that produced it).

    Args:
        out: Output folder (``figures/``, ``data/``, ``report.md``).
        quick: Pass ``--quick`` to every script.
        only: Names of the experiments to run (default: all).
        directory: The scripts' folder (default: :func:`experiments_dir`).
        progress: Show a tqdm progress bar on standard error.
        command: The command line to print in the report (default: the CLI's).
        sweep_from: A folder written by ``hrpstop sweep`` for ``method_comparison`` to
            read instead of running the sweep.
        validation_from: Folders written by ``hrpstop map validate`` (one per robot)
            for ``map_validation`` to read instead of validating kairo's map.

    Returns:
        The results (in :data:`EXPERIMENTS` order) and the report's path.

    Raises:
        ConfigError: An unknown name in ``only`` (the message lists the valid ones).
    """
    from tqdm import tqdm

    from hrpstop.reproduction.report import render_report

    names = [s.name for s in EXPERIMENTS]
    unknown = sorted(set(only or ()) - set(names))
    if unknown:
        raise ConfigError(f"unknown experiment(s) {unknown}; valid: {', '.join(names)}")
    specs = [s for s in EXPERIMENTS if not only or s.name in only]
    folder = experiments_dir(directory, specs)
    out_path = Path(out)
    results = []
    bar = tqdm(specs, desc="experiments", unit="exp", file=sys.stderr, disable=not progress)
    for spec in bar:
        bar.set_postfix_str(spec.name)
        reads_sweep = sweep_from is not None and spec.name == "method_comparison"
        extra = ["--from", str(sweep_from)] if reads_sweep else []
        if spec.name == "map_validation":
            extra = [a for f in validation_from for a in ("--from", str(f))]
        results.append(run_one(spec, out_path, quick, folder, extra))
    bar.close()
    if command is None:
        command = f"hrpstop experiments run --out {out}" + (" --quick" if quick else "")
        if only:
            command += " --only " + " ".join(only)
        if sweep_from:
            command += f" --sweep-from {sweep_from}"
        command += "".join(f" --validation-from {f}" for f in validation_from)
    fresh = {r.name: r for r in results}
    earlier = {r.name: r for r in previous_results(out_path, exclude=fresh)} if only else {}
    shown = [fresh.get(s.name, earlier.get(s.name)) for s in EXPERIMENTS]
    report_results = [r for r in shown if r is not None]
    report = out_path / "report.md"
    atomic_write_text(report, render_report(report_results, out_path, command, quick))
    return results, report


def previous_results(out: Path, exclude: dict | None = None) -> list[ExperimentResult]:
    """The results already in ``out/data`` (from an earlier run), except those in ``exclude``.

    A run of some experiments (``--only``) keeps the others' earlier results in its
    report; each row shows the command that produced it.
    """
    found = []
    for spec in EXPERIMENTS:
        path = out / "data" / f"{spec.name}.json"
        if (exclude and spec.name in exclude) or not path.is_file():
            continue
        found.append(load_result(path))
    return found
