"""Does the criteria map predict physics? The map's verdict against forced stops in MuJoCo.

Not in the paper: the paper certifies a bound V_L on the cart-table ZMP error and
shows stops that do not fall; it does not measure how well "admissible in the
map" predicts "physically safe". For command times across single support and
landing times across the y-admissible range this runs ``forced`` stops at step
lengths straddling both boundaries of the map's admissible s1 interval, judges
each by the balance failure rule, and reports the confusion matrix, false-safe
and false-unsafe counts, the physical boundaries next to the map's, and the
largest V_L without a false safe (``hrpstop map validate``).

    python experiments/map_validation.py --out out/experiments [--quick]

Without ``--from`` it validates kairo's map as ``hrpstop map validate`` does by
default: every 20 ms of single support, 6 landing times each, -40..+40 mm in
10 mm steps (about 40 minutes on 2 cores; ``--quick``: 5 command times, 2
landing times, 20 mm steps). ``--from DIR`` (repeatable, one per robot) reads
folders written by ``hrpstop map validate --out DIR`` instead.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import time
from pathlib import Path

NAME = "map_validation"
SCRIPT = "map_validation.py"
VALIDATE_COMMAND = "hrpstop map validate --robot {robot} --out DIR"
PAPER_VL = 0.05  # [m] the paper's V_L (HRP-2)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from hrpstop.reproduction.results import experiment_parser

    p = experiment_parser(__doc__, "5 command times, 2 landing times, 20 mm steps (CI)")
    p.add_argument(
        "--from", dest="sources", action="append", default=None, metavar="DIR",
        help="a finished `hrpstop map validate --out DIR` folder (repeatable)",
    )  # fmt: skip
    return p.parse_args(argv)


def _run_kairo(folder: Path, quick: bool) -> None:
    from hrpstop.robustness.validation.config import ValidationConfig
    from hrpstop.robustness.validation.run import run_validation

    cfg = ValidationConfig.quick(robot="kairo") if quick else ValidationConfig(robot="kairo")
    run_validation(cfg, folder, workers=2)


def _commit(folder: Path) -> str | None:
    """The commit of the folder's last invocation (``runs.jsonl``), if it recorded one."""
    runs = folder / "runs.jsonl"
    if not runs.is_file():
        return None
    lines = [json.loads(t) for t in runs.read_text().splitlines() if t.strip()]
    return lines[-1].get("commit") if lines else None


def _load(folder: Path) -> tuple[dict, dict]:
    from hrpstop.errors import ConfigError

    path = folder / "validation.json"
    if not path.is_file():
        raise ConfigError(
            f"no finished validation at {folder} (no validation.json); run "
            f"`{VALIDATE_COMMAND.format(robot='NAME').replace('DIR', str(folder))}` "
            "to the end first"
        )
    return json.loads(path.read_text()), json.loads((folder / "params.json").read_text())


def validate_command(params: dict, folder: Path) -> str:
    """The ``hrpstop map validate`` command that wrote ``folder`` (from its parameters)."""
    from hrpstop.robustness.validation import config as vc

    tc, cmd = params["tc"], f"hrpstop map validate --robot {params['robot']}"
    quick = len(tc) == vc.QUICK_TC and params["n_ts1"] == vc.QUICK_TS1
    if quick and tuple(params["offsets"]) == vc.QUICK_OFFSETS:
        return f"{cmd} --quick --out {folder}"
    step = round(tc[1] - tc[0], 6) if len(tc) > 1 else None
    if step is not None and step != vc.FULL_TC_STEP:
        cmd += f" --tc-step {step:g}"
    if params["n_ts1"] != 6:
        cmd += f" --ts1-per-tc {params['n_ts1']}"
    if tuple(params["offsets"]) != vc.FULL_OFFSETS:
        cmd += " --offsets " + ",".join(f"{o:g}" for o in params["offsets"])
    return f"{cmd} --out {folder}"


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from hrpstop.atomic import atomic_write_text
    from hrpstop.reproduction.results import (
        Comparison,
        ExperimentResult,
        data_dir,
        figures_dir,
        script_command,
        write_result,
    )
    from hrpstop.robustness.validation.report import markdown

    t0 = time.perf_counter()
    command = script_command(SCRIPT, args.out, args.quick)
    if args.sources:
        folders = [Path(s) for s in args.sources]
        command += "".join(f" --from {f}" for f in folders)
    else:
        folders = [data_dir(args.out) / NAME / "kairo"]
        _run_kairo(folders[0], args.quick)
    figures, comparisons, numbers, sections = [], [], {}, []
    for folder in folders:
        summary, head = _load(folder)
        robot = summary["robot"]
        shown = {}
        for png in sorted(folder.glob("slice_tc*.png")):
            dest = figures_dir(args.out) / f"{NAME}_{robot}_{png.name}"
            shutil.copyfile(png, dest)
            figures.append(f"figures/{dest.name}")
            shown[png.stem] = f"figures/{dest.name}"
        text = markdown(summary, head["params"], {}, boundaries=False)
        body = [("##" + ln) if ln.startswith(("# ", "## ")) else ln for ln in text.splitlines()]
        made = f"Made by `{validate_command(head['params'], folder)}`"
        from hrpstop.control.walking_config import WalkingConfig, config_matches

        current = repr(WalkingConfig())
        stored = head["params"].get("controller")
        if stored is not None and not config_matches(stored, WalkingConfig()):
            made += (
                f" **with another controller than the current default** (its: "
                f"`{head['params']['controller']}`; now: `{current}`): rerun that command "
                "into a new folder to measure this one"
            )
        from hrpstop.provenance import source_note

        recorded = {"source": head["params"].get("source"), "commit": _commit(folder)}
        made += "; " + source_note(recorded, "its cells")
        table = os.path.relpath(folder / "validation.md", args.out)
        where = f"the map's and the physical boundary at every (t_c, T_s1): [{table}]({table})"
        sections += [*body, "", f"{made}; slices: {', '.join(shown) or 'none'}; {where}.", ""]
        vl = summary.get("vl") or {}
        numbers[robot] = {k: summary[k] for k in ("cells", "executed", "not_executed",
                          "false_safe", "false_unsafe", "matrix", "safe_if_admissible",
                          "failed_if_inadmissible", "worst_tc", "failure_reasons",
                          "min_support_margin", "vl_map")}  # fmt: skip
        numbers[robot]["vl"] = vl
        comparisons.append(Comparison(
            f"false_safe_{robot}", f"{robot}: forced stops the map admits that fail in MuJoCo",
            "", None, summary["false_safe"], None,
            f"of {summary['matrix']['admissible']['safe'] + summary['false_safe']} admissible "
            "tested cells; the paper does not measure this", "MuJoCo",
        ))  # fmt: skip
        if vl:
            low = min(r["vl"] for r in vl["rows"])
            if vl.get("largest_vl") is None:
                why = (f"no candidate from {low:g} m up admits only safe cells: the failed "
                       "cells it admits at small V_L are whole-body balance failures the "
                       "cart-table bound does not see")  # fmt: skip
            else:
                n = next(r["admissible"] for r in vl["rows"] if r["vl"] == vl["largest_vl"])
                why = (f"the largest candidate whose map admits no tested cell that failed "
                       f"(it admits {n} of the {summary['executed']} executed cells; the "
                       "failures it admits at larger V_L are whole-body balance failures the "
                       "cart-table bound does not see)"
                       + ("" if vl.get("bounded") else " (not bounded from above)"))  # fmt: skip
            comparisons.append(Comparison(
                f"vl_{robot}", f"{robot}: largest V_L with no false safe among the tested cells",
                "m", PAPER_VL, vl.get("largest_vl"), 0.0,
                f"the paper's V_L is a design choice for HRP-2, not measured; ours: {why}",
                "MuJoCo",
            ))  # fmt: skip
    atomic_write_text(data_dir(args.out) / f"{NAME}.md", "\n".join(sections) + "\n")
    result = ExperimentResult(
        name=NAME,
        reproduces="beyond the paper",
        title="does the criteria map predict physics? forced stops across its boundaries",
        command=command,
        quick=args.quick,
        figures=figures,
        comparisons=comparisons,
        numbers=numbers,
        seconds=time.perf_counter() - t0,
    )
    print(f"wrote {write_result(result, args.out)} ({result.status})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
