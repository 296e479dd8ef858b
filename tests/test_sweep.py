"""A small sweep: the table, the summary and the plots, and the snapshot trials are exact."""

import csv
import json

import pytest

from hrpstop import ConfigError
from hrpstop.runs.spec import TrialSpec
from hrpstop.runs.stop_run import run_stop
from hrpstop.runs.sweep import SweepConfig, run_sweep
from hrpstop.runs.sweep_report import write_outputs
from hrpstop.runs.trial import build_trial
from hrpstop.stopping.controller import StopController
from hrpstop.stopping.injector import TimeTrigger, command_time

TICKS = (10, 60, 100, 165, 230, 350)  # early/late single support and double support, both steps


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    result = run_sweep(SweepConfig(methods=("map3d", "finish-step"), ticks=TICKS, chunk=2), False)
    return result, write_outputs(result, out)


def test_small_sweep_writes_its_table_and_plots(sweep):
    result, files = sweep
    rows = result["rows"]
    assert len(rows) == 2 * len(TICKS)
    with open(files["csv"]) as f:
        table = list(csv.DictReader(f))
    assert len(table) == len(rows) and {"method", "t_cycle", "fell", "s1"} <= set(table[0])
    lines = open(files["jsonl"]).read().splitlines()
    assert len(lines) == len(rows) and json.loads(lines[0])["method"] == "map3d"
    for key in ("travel_png", "success_png"):
        assert open(files[key], "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    summary = json.load(open(files["summary"]))
    assert summary["methods"]["map3d"]["falls"] == 0
    assert summary["trials_simulated"] <= len(rows)


def test_small_sweep_map3d_never_falls_and_is_shorter_in_single_support(sweep):
    result, _ = sweep
    by = {(r["method"], r["t_cycle"]): r for r in result["rows"]}
    phases = {r["phase"] for r in result["rows"]}
    assert phases == {"single", "double"}
    for k in TICKS:
        t = round(k * 0.005, 9)
        m3, fs = by[("map3d", t)], by[("finish-step", t)]
        assert not m3["fell"], (t, m3["fall_reason"])
        if m3["phase"] == "double":
            assert m3["shared_with"] is None and fs["shared_with"] == "map3d"  # same stop in place
        elif m3["s1"] < fs["s1"] - 0.02:
            assert m3["com_travel_after_command"] < fs["com_travel_after_command"]


def test_sweep_trials_judge_only_the_landings_they_saw(sweep):
    # Each sweep trial restarts from a snapshot taken during the walk: the landings
    # before it were never seen by its judge and must not count as missed (they gave
    # touchdown errors of several seconds, the time since those landings).
    # A stop in double support after an on-time landing has no landing to judge (None).
    result, _ = sweep
    judged = [r for r in result["rows"] if r["touchdown_error"] is not None]
    assert len(judged) >= len(result["rows"]) // 2
    for r in judged:
        assert r["touchdown_error"] < 0.3, r


@pytest.mark.parametrize("ramp", [False, True], ids=["held-feedforward", "ramped-feedforward"])
def test_a_trial_from_a_snapshot_is_the_trial_from_standing(ramp):
    from hrpstop.control.walking_config import WalkingConfig

    spec = TrialSpec(
        robot="kairo", n_steps=6, method="map3d", controller=WalkingConfig(ramp_feedforward=ramp)
    )
    plan = spec.plan
    t_cmd = command_time(plan, spec.dt, tc=0.3, step=3)
    a = build_trial(spec).session
    method = spec.stop_method()
    run_a = run_stop(a, StopController(a.controller, method), TimeTrigger(t_cmd), timeout=t_cmd)
    b = build_trial(spec).session
    b.advance_to(t_cmd - 0.5)
    snap = b.snapshot()
    for _ in range(40):  # wander off, then come back
        b.tick()
    b.restore(snap)
    run_b = run_stop(b, StopController(b.controller, method), TimeTrigger(t_cmd), timeout=t_cmd)
    assert run_a.metrics == run_b.metrics


def test_bad_sweep_parameters_are_clear_errors():
    with pytest.raises(ConfigError, match="valid: map3d, map2d"):
        SweepConfig(methods=("map9d",))
    with pytest.raises(ConfigError, match="workers=0"):
        SweepConfig(workers=0)


def test_a_walk_that_leaves_its_plan_before_the_cycle_is_a_clear_error():
    # iCub's 6 cm soles with the push recovery's reach 20 mm inside them (its reach until
    # 2026-12-18): the trigger fires in the undisturbed walk and stops it after the first
    # step, so every command would find it already stopping.
    from pathlib import Path

    from hrpstop.control.step_adjustment import StepAdjustmentParams
    from hrpstop.control.walking_config import WalkingConfig

    icub = Path(__file__).resolve().parents[1] / "models" / "icub" / "icub.toml"
    old_reach = StepAdjustmentParams(reach_margin=0.02)
    cfg = SweepConfig(
        methods=("map3d",), robot=str(icub), ticks=(0,), workers=1,
        controller=WalkingConfig(step_adjustment=True, step_adjustment_params=old_reach),
    )  # fmt: skip
    with pytest.raises(ConfigError, match=r"left its plan: the step adjustment moved a step"):
        run_sweep(cfg, progress=False)
