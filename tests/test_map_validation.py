"""Map validation: forced stops around the map's boundaries, judged in MuJoCo; bad input."""

import json

import pytest

from hrpstop import ConfigError
from hrpstop.cli import main
from hrpstop.robustness.folder import load_trials
from hrpstop.robustness.montecarlo import OutputFolderError
from hrpstop.robustness.validation.config import ValidationConfig, map_cells
from hrpstop.robustness.validation.run import CELLS_FILE, run_validation
from hrpstop.robustness.validation.summary import boundary_table, confusion, vl_table
from hrpstop.runs.spec import TrialSpec
from hrpstop.stopping.methods.forced import map_verdict

# A short walk: the commands come in step 1's single support of 4.
SHORT = {"n_steps": 4, "step": 1}


def _line(tc, s1, admissible, failed, side="lo", executed=True, b=0.05):
    return {"tc": tc, "ts1": 0.6, "s1": s1, "boundary": side, "lo": b, "hi": 0.2,
            "map_admissible": admissible, "failed": failed, "executed": executed}  # fmt: skip


# ---- summary arithmetic (no physics) --------------------------------------------------------
def test_confusion_counts_false_safe_and_false_unsafe_and_leaves_out_unexecuted():
    lines = [
        _line(0.1, 0.06, True, False),
        _line(0.1, 0.07, True, True),  # false safe
        _line(0.1, 0.04, False, False),  # false unsafe
        _line(0.1, 0.03, False, True),
        _line(0.1, 0.02, False, True, executed=False),
    ]
    c = confusion(lines)
    assert (c["false_safe"], c["false_unsafe"], c["not_executed"]) == (1, 1, 1)
    assert c["matrix"] == {"admissible": {"safe": 1, "failed": 1},
                           "inadmissible": {"safe": 1, "failed": 1}}  # fmt: skip
    assert c["safe_if_admissible"]["trials"] == 2 and c["safe_if_admissible"]["rate"] == 0.5


def test_physical_boundary_is_the_last_safe_step_walking_outwards():
    # lo side: inside is above; the cells at 0.05 and 0.04 are safe, 0.03 fails.
    lines = [_line(0.1, s, s >= 0.05, s < 0.035) for s in (0.07, 0.06, 0.05, 0.04, 0.03, 0.02)]
    (row,) = boundary_table(lines)
    assert row["physical_s1"] == 0.04 and not row["censored"] and row["false_unsafe"] == 1
    safe = [_line(0.1, s, s >= 0.05, False) for s in (0.06, 0.04)]
    assert boundary_table(safe)[0]["censored"]  # nothing failed: beyond what was tested


def test_vl_table_finds_the_largest_vl_without_false_safe():
    lines = [_line(0.1, 0.05, None, False), _line(0.1, 0.01, None, True)]
    v = vl_table(lines, {0.03: [False, False], 0.05: [True, False], 0.07: [True, True]})
    assert v["largest_vl"] == 0.05 and v["bounded"]
    assert [r["false_safe"] for r in v["rows"]] == [0, 0, 1]


# ---- the forced method ----------------------------------------------------------------------
def test_forced_stop_needs_its_step_and_only_it_takes_a_landing_time(capsys):
    with pytest.raises(ConfigError, match="needs s1_request"):
        TrialSpec(method="forced", s1_request=0.1)
    with pytest.raises(ConfigError, match="forced method's landing time"):
        TrialSpec(method="map3d", ts1_request=0.6)
    with pytest.raises(ConfigError, match="valid: a finite s1 and a T_s1 > 0"):
        TrialSpec(method="forced", s1_request=0.1, ts1_request=-0.2).stop_method()
    assert main(["stop", "--tc", "0.3", "--method", "map3d", "--s1", "0.1", "--ts1", "0.6"]) == 2
    assert "--ts1 forces the step" in capsys.readouterr().err


def test_map_verdict_is_the_exact_interval_and_the_y_criterion():
    cfg = ValidationConfig(**SHORT, tc_values=(0.3,))
    cmap = cfg.load_map()
    adm = cmap.admissible_set(0.3)
    j = int(next(k for k in range(adm.ts1.size) if adm.y_ok[k] and adm.ts1[k] > 0.55))
    lo, hi = float(adm.x_lo[j]), float(adm.x_hi[j])
    ts1 = float(adm.ts1[j])
    assert map_verdict(cmap, 0.3, lo, ts1)["admissible"]  # the boundary itself is inside
    assert not map_verdict(cmap, 0.3, lo - 1e-6, ts1)["admissible"]
    assert map_verdict(cmap, 0.3, 0.5 * (lo + hi), ts1)["inside"] > 0
    bad = [k for k in range(adm.ts1.size) if not adm.y_ok[k] and cmap.valid[cmap.tc_index(0.3), k]]
    assert (
        bad and not map_verdict(cmap, 0.3, 0.5 * (lo + hi), float(adm.ts1[bad[-1]]))["admissible"]
    )


def test_cells_straddle_both_unclipped_boundaries():
    cfg = ValidationConfig(**SHORT, tc_values=(0.3,), n_ts1=2, offsets=(-0.01, 0.0, 0.01))
    cells = map_cells(cfg, cfg.load_map())
    assert cells and [c.index for c in cells] == list(range(len(cells)))
    for c in cells:
        assert c.s1 == pytest.approx((c.lo if c.boundary == "lo" else c.hi) + c.offset, abs=1e-12)
        assert c.ts1 - c.tc >= 0.1 - 1e-9  # a landing the swing may make
    assert len({c.ts1 for c in cells}) == 2


# ---- physics --------------------------------------------------------------------------------
def test_validation_runs_resumes_and_a_step_past_the_forward_boundary_fails(tmp_path):
    # t_c = 0.4 s, the earliest admissible landing: a step on the backward boundary is
    # safe; 4 cm past the forward boundary the trial must fail (the negative control).
    cfg = ValidationConfig(**SHORT, tc_values=(0.4,), n_ts1=1, offsets=(0.0, 0.04))
    seen = []
    res = run_validation(cfg, tmp_path, workers=1, vls=(0.05, 0.1), on_group=seen.append)
    assert res["complete"] and len(seen) >= 1
    lines = {(ln["boundary"], ln["offset"]): ln for ln in res["lines"]}
    on_lo, past_hi = lines[("lo", 0.0)], lines[("hi", 0.04)]
    assert on_lo["executed"] and on_lo["map_admissible"] and not on_lo["failed"]
    assert past_hi["executed"] and not past_hi["map_admissible"] and past_hi["failed"]
    s = res["summary"]
    assert s["cells"] == len(res["lines"]) and s["false_safe"] >= 0
    assert {r["vl"] for r in s["vl"]["rows"]} == {0.05, 0.1}
    summary = json.loads((tmp_path / "validation.json").read_text())
    assert summary["matrix"] == s["matrix"] and (tmp_path / "validation.md").is_file()
    # Resume: nothing left to run; the lines on disk are this run's.
    again = []
    res2 = run_validation(cfg, tmp_path, workers=1, vls=(0.05,), on_group=again.append)
    assert again == [] and res2["summary"]["matrix"] == s["matrix"]
    assert sorted(load_trials(tmp_path, cfg.key(), CELLS_FILE, "cell")) == sorted(
        ln["cell"] for ln in res["lines"]
    )
    other = ValidationConfig(**SHORT, tc_values=(0.4,), n_ts1=1, offsets=(0.0,))
    with pytest.raises(OutputFolderError, match="map validation results of other parameters"):
        run_validation(other, tmp_path, workers=1)


def test_forced_stop_from_the_cli_reports_the_map_verdict(capsys):
    code = main(["stop", "--tc", "0.3", "--step", "1", "--steps", "4", "--s1", "0.05",
                 "--ts1", "0.6", "--json"])  # fmt: skip
    row = json.loads(capsys.readouterr().out)
    assert code == 0 and row["method"] == "forced" and row["rule"] == "forced"
    assert (row["s1"], row["ts1"]) == (0.05, 0.6)
    assert row["decision"]["admissible"] == (row["decision"]["inside"] >= 0)


def test_bad_validation_input_is_refused_before_any_trial(tmp_path, capsys):
    with pytest.raises(ConfigError, match=r"valid: 0 <= t_c < 0\.8 s"):
        ValidationConfig(**SHORT, tc_values=(0.9,))
    with pytest.raises(ConfigError, match="multiple of the control period"):
        ValidationConfig(tc_step=0.013)
    with pytest.raises(ConfigError, match="n_ts1"):
        ValidationConfig(n_ts1=0)
    with pytest.raises(SystemExit) as exit_info:
        main(["map", "validate", "--out", str(tmp_path), "--offsets", "a,b"])
    assert exit_info.value.code == 2 and "comma-separated numbers" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())
