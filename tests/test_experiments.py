"""The experiment scripts and the runner: every result is produced, with its PNG, JSON and row.

One quick run of the runner (each script's ``main(["--out", tmp, "--quick"])``)
is shared by the tests; one script is also run on its own to check the
standalone entry point.
"""

import importlib.util
import json
import math
from pathlib import Path

import pytest

from hrpstop.errors import ConfigError
from hrpstop.reproduction.report import format_value
from hrpstop.reproduction.results import Comparison, ExperimentResult, load_result, write_result
from hrpstop.reproduction.runner import EXPERIMENTS, experiments_dir, run_experiments

ROOT = Path(__file__).resolve().parents[1]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="session")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("experiments")
    results, report = run_experiments(out, quick=True, progress=False)
    return out, {r.name: r for r in results}, report


def _load_script(name: str):
    path = ROOT / "experiments" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"test_experiment_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("spec", EXPERIMENTS, ids=[s.name for s in EXPERIMENTS])
def test_each_script_writes_png_and_json(quick_run, spec):
    out, results, _ = quick_run
    result = results[spec.name]
    assert result.status == "done", result.reason
    data = out / "data" / f"{spec.name}.json"
    assert data.is_file()
    assert load_result(data).name == spec.name
    assert result.quick
    assert result.figures
    for fig in result.figures:
        png = out / fig
        assert png.read_bytes()[:8] == PNG_MAGIC, fig
        assert png.stat().st_size > 5_000
    assert result.comparisons
    assert f"experiments/{spec.script}" in result.command


def test_report_has_a_row_per_result(quick_run):
    _, results, report = quick_run
    text = report.read_text()
    summary = text.split("## Summary", 1)[1].split("\n## ", 1)[0]
    rows = [ln for ln in summary.splitlines() if ln.startswith("| [")]
    assert len(rows) == len(EXPERIMENTS)
    for spec in EXPERIMENTS:
        assert any(f"[{spec.reproduces}]" in row and spec.script in row for row in rows)
    assert "Quick run" in text
    assert "## Where ours differ from the paper, and why" in text
    for r in results.values():
        for fig in r.figures:
            assert f"]({fig})" in text


def test_numbers_come_from_the_run_not_the_paper(quick_run):
    _, results, _ = quick_run
    maps = {c.key: c for c in results["maps_figures"].comparisons}
    # The map's own t_f, not the paper's 0.28: our default differs and must say why.
    assert maps["t_f"].ours is not None and maps["t_f"].paper == 0.28
    if not maps["t_f"].match:
        assert "unstated" in maps["t_f"].note
    stops = {c.key: c for c in results["fig12_13_stop_trials"].comparisons}
    assert stops["fell_at_0.2"].ours is False and stops["fell_at_0.4"].ours is False
    sec4 = {c.key: c for c in results["sec4_tc05"].comparisons}
    assert sec4["s1"].ours < sec4["s1_const"].ours  # the proposed method stops shorter


def test_a_script_runs_on_its_own(tmp_path, capsys):
    module = _load_script("fig03_pattern_swap")
    assert module.main(["--quick", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "figures" / "fig03_pattern_swap.png").read_bytes()[:8] == PNG_MAGIC
    data = json.loads((tmp_path / "data" / "fig03_pattern_swap.json").read_text())
    assert data["reproduces"] == "Fig. 3" and data["quick"] is True
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("spec", EXPERIMENTS, ids=[s.name for s in EXPERIMENTS])
def test_scripts_parse_arguments_before_work(spec):
    module = _load_script(Path(spec.script).stem)
    with pytest.raises(SystemExit) as exit_info:
        module.main(["--help"])
    assert exit_info.value.code == 0


def test_comparison_match_rules():
    assert Comparison("a", "q", "s", 0.28, 0.29, 0.02).match is True
    assert Comparison("a", "q", "s", 0.28, 0.245, 0.02).match is False
    assert Comparison("a", "q", "", False, False).match is True
    assert Comparison("a", "q", "m", "plot only", 0.1).match is None
    assert Comparison("a", "q", "m", 0.1, None, 0.01).match is False
    assert format_value(None) == "—" and format_value(0.1234, "m") == "0.123 m"
    assert format_value(True) == "yes" and format_value(-2.25, "mm") == "-2.2 mm"


def test_result_round_trip_and_bad_input(tmp_path):
    r = ExperimentResult(
        "x",
        "Fig. 0",
        "t",
        "cmd",
        False,
        comparisons=[Comparison("k", "q", "m", 0.1, math.nan, 0.01)],
    )
    back = load_result(write_result(r, tmp_path))
    assert back.comparisons[0].ours is None  # non-finite becomes null, not NaN in JSON
    with pytest.raises(ConfigError, match="status"):
        ExperimentResult("x", "Fig. 0", "t", "cmd", False, status="maybe")
    (tmp_path / "bad.json").write_text("[1, 2]")
    with pytest.raises(ConfigError, match="not an experiment result"):
        load_result(tmp_path / "bad.json")


def test_runner_refuses_unknown_names_and_folders(tmp_path):
    with pytest.raises(ConfigError, match="valid: fig03_pattern_swap"):
        run_experiments(tmp_path, only=["fig99"], progress=False)
    with pytest.raises(ConfigError, match="lacks"):
        experiments_dir(tmp_path)


def test_only_keeps_the_other_results_in_the_report(quick_run):
    out, _, _ = quick_run
    results, report = run_experiments(out, quick=True, only=["fig03_pattern_swap"], progress=False)
    assert [r.name for r in results] == ["fig03_pattern_swap"]
    rows = [ln for ln in report.read_text().splitlines() if ln.startswith("| [")]
    assert len(rows) == len(EXPERIMENTS)
