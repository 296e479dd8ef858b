"""Monte Carlo under disturbances: spec, Wilson, seeded paired trials, resume, bad input."""

import json
import math

import numpy as np
import pytest

from hrpstop import ConfigError, HrpstopError
from hrpstop.cli import main
from hrpstop.robustness import montecarlo as mc
from hrpstop.robustness.montecarlo import (
    MonteCarloConfig,
    OutputFolderError,
    draw_trial,
    load_trials,
    run_montecarlo,
    run_trial,
)
from hrpstop.robustness.spec import Constant, Uniform, parse_spec
from hrpstop.robustness.wilson import Rate, wilson_interval
from hrpstop.sim.disturbances import Disturbance

# A short walk (cycle on steps 1-2 of 4) keeps each trial near a second.
SHORT = {"n_steps": 4, "first_step": 1}
SPEC = "push=U(0,25),push_dir=U(-1.6,1.6),push_time=U(0,0.2),ft_noise=2"


def config(trials=4, spec=SPEC, methods=("map3d", "finish-step"), **kw):
    return MonteCarloConfig(parse_spec(spec), trials, seed=7, methods=methods, **SHORT, **kw)


# ---- spec -----------------------------------------------------------------------------------
def test_spec_parses_constants_and_ranges_in_field_order():
    spec = parse_spec("friction=U(0.4, 1.0), push=U(0,30),ft_noise=5")
    assert [k for k, _ in spec.items] == ["push", "ft_noise", "friction"]
    assert spec.get("push") == Uniform(0.0, 30.0) and spec.get("ft_noise") == Constant(5.0)
    assert parse_spec(spec.text()) == spec and spec.is_random
    assert not parse_spec("push=12").is_random and parse_spec("") == parse_spec("  ")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("push", "KEY=NUMBER or KEY=U"),
        ("push=", "KEY=NUMBER or KEY=U"),
        ("shove=U(0,1)", "unknown disturbance key 'shove'; valid keys: push"),
        ("push=U(0,30", "unbalanced"),
        ("push=U(0,(1))", "nested"),
        ("push=U(30,0)", "low end exceeds"),
        ("push=U(0,300)", r"outside the valid range \[0.0, 200.0\]"),
        ("friction=U(0.01,1)", "outside the valid range"),
        ("push=N(0,1)", "expected a number or U"),
        ("push=abc", "expected a number or U"),
        ("push=1,push=U(0,2)", "repeats a key"),
        ("seed=3", "derived from --seed"),
        ("push=U(0,inf)", "expected a number or U"),
        ("push=1,,friction=0.5", "malformed"),
    ],
)
def test_malformed_specs_are_clear_errors(text, match):
    with pytest.raises(ConfigError, match=match):
        parse_spec(text)


def test_draws_are_seeded_per_trial_and_inside_the_ranges():
    cfg = config(trials=3)
    a = [draw_trial(cfg, i) for i in range(20)]
    assert a == [draw_trial(config(trials=50), i) for i in range(20)]  # not on the trial count
    assert len({d.disturbance.push for d in a}) == 20 and len({d.tick for d in a}) > 10
    _, n, _, _ = cfg.cycle()
    for d in a:
        assert 0 <= d.disturbance.push < 25 and -1.6 <= d.disturbance.push_dir < 1.6
        assert d.disturbance.ft_noise == 2 and 0 <= d.tick < n and d.disturbance.friction == 1.0
    other = MonteCarloConfig(cfg.spec, 3, seed=8, methods=cfg.methods, **SHORT)
    assert draw_trial(other, 0) != a[0]
    fixed = config(tc=0.3)
    assert {draw_trial(fixed, i).tick for i in range(5)} == {60}  # 0.3 s into the cycle's step


# ---- Wilson -------------------------------------------------------------------------------
def test_wilson_interval_known_values_and_edges():
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson_interval(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    lo, hi = wilson_interval(81, 100)
    assert lo < 0.81 < hi and hi - lo < 0.17
    assert Rate(3, 4).text() == "3/4 0.75 [0.30, 0.95]"
    with pytest.raises(ConfigError):
        wilson_interval(3, 2)


# ---- trials -------------------------------------------------------------------------------
def test_trial_from_the_nominal_snapshot_is_the_trial_from_standing(monkeypatch):
    """A push-only trial reuses the worker's nominal walk: the same trial, bit for bit."""
    cfg = config(trials=1, spec="push=U(10,20),push_dir=U(-1,1)", tc=0.35)
    fast = run_trial(cfg, 0)
    again = run_trial(cfg, 0)  # after another trial in the same worker
    monkeypatch.setattr(mc, "acts_after_command", lambda d: False)
    slow = run_trial(cfg, 0)
    assert fast == again == slow
    r = fast["results"]
    assert r["map3d"]["phase"] == "single" and r["map3d"]["push_applied"] == pytest.approx(
        fast["disturbance"]["push"]
    )
    assert r["map3d"]["s1"] != r["finish-step"]["s1"]  # two different stops


def test_stop_trial_records_its_disturbance():
    from conftest import stop_row

    d = Disturbance(push=8.0, push_dir=math.pi / 2, push_time=0.05, friction=0.8, seed=3)
    res = stop_row(0.3, step=1, method="capture-point", n_steps=4, disturbance=d)
    assert res["disturbance"] == d.to_dict() and res["push_applied"] == pytest.approx(8.0)
    assert not res["fell"]


def test_interrupted_run_resumes_without_redoing_or_losing_trials(tmp_path):
    cfg = config(trials=4)
    ref = run_montecarlo(cfg, tmp_path / "ref", workers=2)  # uninterrupted, process pool
    assert ref["complete"] and [ln["trial"] for ln in ref["lines"]] == [0, 1, 2, 3]

    out = tmp_path / "resumed"
    seen = []

    def stop_after_two(line):
        seen.append(line["trial"])
        if len(seen) == 2:
            raise KeyboardInterrupt  # a kill after two trials

    with pytest.raises(KeyboardInterrupt):
        run_montecarlo(cfg, out, workers=1, on_trial=stop_after_two)
    assert sorted(load_trials(out)) == [0, 1]
    with open(out / "trials.jsonl", "a") as f:
        f.write('{"trial": 2, "key": "cut off mid-wri')  # a line the kill cut off
    again = []
    res = run_montecarlo(cfg, out, workers=1, on_trial=lambda ln: again.append(ln["trial"]))
    assert again == [2, 3]  # only the missing trials ran
    lines = (out / "trials.jsonl").read_text().splitlines()
    assert [json.loads(t)["trial"] for t in lines] == [0, 1, 2, 3]
    assert res["lines"] == ref["lines"]
    assert (out / "trials.jsonl").read_bytes() == (tmp_path / "ref" / "trials.jsonl").read_bytes()
    # More trials later extend the same run.
    more = run_montecarlo(config(trials=5), out, workers=1, on_trial=lambda ln: again.append(9))
    assert len(more["lines"]) == 5 and again[-1] == 9 and len(again) == 3

    summary = json.loads((out / "robustness.json").read_text())
    assert summary["trials"] == 5 and summary["key"] == cfg.key()
    runs = [json.loads(t) for t in (out / "runs.jsonl").read_text().splitlines()]
    assert (
        [r["trials"] for r in runs]
        == [2, 2, 1]
        == [r["trials"] for r in summary["run"]["invocations"]]
    )
    for m in cfg.methods:
        s = summary["methods"][m]
        assert s["trials"] + summary["walk_fell"] == 5 and s["low"] <= s["rate"] <= s["high"]
        assert sum(r["trials"] for r in summary["by_push"][m]) == s["trials"]
    paired = summary["paired_vs_map3d"]["finish-step"]["all"]
    assert sum(paired.values()) == summary["methods"]["map3d"]["trials"]
    assert (out / "success_vs_push.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "Wilson" in (out / "robustness.md").read_text()
    header = (out / "trials.csv").read_text().splitlines()[0]
    assert "d_push" in header and "fell" in header


def test_max_new_trials_leaves_a_resumable_partial_run(tmp_path):
    res = run_montecarlo(config(trials=3), tmp_path, workers=1, max_new_trials=1)
    assert not res["complete"] and len(res["lines"]) == 1 and res["summary"] is None
    assert not (tmp_path / "robustness.json").exists()


# ---- bad input, before any trial ----------------------------------------------------------
def test_a_folder_of_other_parameters_is_refused_before_any_trial(tmp_path):
    run_montecarlo(config(trials=2, spec="push=U(0,5)"), tmp_path, workers=1, max_new_trials=0)
    assert json.loads((tmp_path / "params.json").read_text())["params"]["spec"].startswith("push")
    calls = []
    with pytest.raises(OutputFolderError, match=r"other parameters.*spec"):
        run_montecarlo(config(trials=2), tmp_path, workers=1, on_trial=calls.append)
    with pytest.raises(OutputFolderError, match="seed"):
        other = MonteCarloConfig(parse_spec("push=U(0,5)"), 2, seed=1,
                                 methods=("map3d", "finish-step"), **SHORT)  # fmt: skip
        run_montecarlo(other, tmp_path, workers=1)
    assert calls == []
    sweep_dir = tmp_path / "sweep"
    sweep_dir.mkdir()
    (sweep_dir / "sweep.jsonl").write_text("{}\n")
    with pytest.raises(OutputFolderError, match=r"no params\.json"):
        run_montecarlo(config(trials=2), sweep_dir, workers=1)


def test_bad_monte_carlo_parameters_are_clear_errors():
    spec = parse_spec("push=1")
    with pytest.raises(ConfigError, match=r"valid: 0\.\.2"):
        MonteCarloConfig(spec, 2, n_steps=4, first_step=3)
    with pytest.raises(ConfigError, match="trials=0"):
        MonteCarloConfig(spec, 0)
    with pytest.raises(ConfigError, match="distinct names from map3d"):
        MonteCarloConfig(spec, 2, methods=("map9d",))
    with pytest.raises(ConfigError, match="tc=5"):
        MonteCarloConfig(spec, 2, tc=5.0)


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--trials", "2", "--disturbance", "push=U(0,30"], "unbalanced"),
        (["--trials", "2", "--disturbance", "push=U(0,500)"], "valid range"),
        (["--disturbance", "push=U(0,30)"], "give --trials N"),
        (["--scheduler", "tcp://127.0.0.1:9"], "needs --trials"),
        (["--trials", "2", "--scheduler", "127.0.0.1:9"], "malformed"),
    ],
)
def test_cli_refuses_bad_input_before_any_trial(argv, match, capsys, tmp_path):
    code = main(["sweep", "--out", str(tmp_path / "x"), "--no-progress", *argv])
    assert code == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "x" / "trials.jsonl").exists()


def test_cli_monte_carlo_runs_and_prints_json(tmp_path, capsys):
    argv = ["sweep", "--trials", "1", "--seed", "3", "--disturbance", "push=U(0,5)",
            "--method", "capture-point", "--steps", "4", "--step", "1", "--workers", "1",
            "--tc", "0.2", "--json", "--no-progress", "--out", str(tmp_path)]  # fmt: skip
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["methods"]["capture-point"]["trials"] == 1
    assert summary["params"]["spec"] == "push=U(0.0,5.0)"


def test_hrpstop_error_family():
    assert issubclass(OutputFolderError, HrpstopError)
    assert np.isfinite(wilson_interval(1, 3)[0])


def test_mcnemar_exact():
    from hrpstop.robustness.summary import mcnemar_exact

    assert mcnemar_exact(0, 0) == 1.0 and mcnemar_exact(3, 3) == 1.0
    assert mcnemar_exact(0, 6) == pytest.approx(2 / 64)
    assert mcnemar_exact(9, 23) == mcnemar_exact(23, 9) and mcnemar_exact(9, 23) < 0.05


def test_push_direction_sectors():
    from hrpstop.robustness.summary import _sector

    got = [_sector(a) for a in (0.0, 0.7, 1.6, -1.6, 3.1, -3.1, 2 * math.pi)]
    assert got == ["forward", "forward", "left", "right", "backward", "backward", "forward"]


def test_the_study_key_includes_the_walking_controller(monkeypatch):
    """A change of the controller's defaults (the servos' feed-forward ramp of
    2026-12-17) must start another study, not resume the old one's trials."""
    import dataclasses

    from hrpstop.control.walking_config import WalkingConfig
    from hrpstop.robustness import config as mc_config

    cfg = config()
    assert "ramp_feedforward=True" in cfg.params()["controller"]
    key = cfg.key()
    held = dataclasses.replace(
        mc_config.trial_spec(cfg), controller=WalkingConfig(ramp_feedforward=False)
    )
    monkeypatch.setattr(mc_config, "trial_spec", lambda c, method=None: held)
    mc_config._key.cache_clear()
    assert cfg.key() != key
    mc_config._key.cache_clear()


def test_the_study_runs_the_controller_it_is_given():
    """``MonteCarloConfig(controller=...)`` (``hrpstop sweep --trials N --deflection ...``):
    every trial runs that controller, the key says so, and a folder re-summarized
    with another controller than its own is refused."""
    from hrpstop.control.walking_config import WalkingConfig
    from hrpstop.robustness.config import trial_spec

    default = config()
    planned = config(controller=WalkingConfig(deflection="planned"))
    assert config(controller=WalkingConfig()).key() == default.key()  # None is the defaults
    assert planned.key() != default.key()
    assert trial_spec(planned, "finish-step").controller.deflection_mode == "planned"
    params = planned.params()
    with pytest.raises(ConfigError, match="pass that WalkingConfig"):
        mc.config_from_params(params, 4)
    again = mc.config_from_params(params, 4, controller=WalkingConfig(deflection="planned"))
    assert again.key() == planned.key()
    with pytest.raises(ConfigError, match="WalkingConfig or None"):
        config(controller="planned")


def test_the_sweep_command_hands_its_controller_options_to_the_study(monkeypatch):
    seen = {}

    def fake_run(cfg, out, **kw):
        seen["cfg"] = cfg
        return {"complete": False, "lines": []}

    monkeypatch.setattr(mc, "run_montecarlo", fake_run)
    main(["sweep", "--trials", "2", "--deflection", "planned", "--no-ramp-feedforward",
          "--method", "finish-step", "--no-progress"])  # fmt: skip
    controller = seen["cfg"].controller
    assert controller.deflection_mode == "planned" and controller.ramp_feedforward is False
