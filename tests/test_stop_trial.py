"""Emergent stops in MuJoCo: no fall, and shorter than finishing the step where allowed."""

import functools

import pytest
from conftest import stop_row

from hrpstop import ConfigError, PlanError
from hrpstop.runs.spec import TrialSpec
from hrpstop.stopping.methods.map3d import MIN_LEAD

T_F = 0.265  # [s] kairo's limit time (max(T_s1) before, min(T_s1) after); checked below


@pytest.fixture(scope="module")
def kairo_map():
    return TrialSpec(robot="kairo", n_steps=6, method="map3d").stop_method().map


def expected_rule(cmap, tc):
    """The Fig. 11 rule of the map at ``tc``, with the reachable-landing rule of map3d."""
    if tc < cmap.t_f:
        return "max_ts1"
    adm = cmap.admissible_set(tc)
    earliest = float(adm.ts1[adm.y_ok].min())
    return "shortest_reachable" if earliest - adm.tc < MIN_LEAD - 1e-9 else "min_ts1"


def test_the_limit_time_is_the_maps(kairo_map):
    assert kairo_map.t_f == pytest.approx(T_F, abs=0.0026)  # the parametrization below uses it


@pytest.fixture(scope="module")
def finish():
    cache = {}

    def get(tc):
        if tc not in cache:
            cache[tc] = stop_row(tc, step=3, method="finish-step", n_steps=6)
        return cache[tc]

    return get


@pytest.mark.parametrize("tc", [0.05, T_F - 0.02, T_F + 0.02, 0.7])
def test_map3d_stop_in_single_support_does_not_fall_and_beats_finish_step(tc, finish, kairo_map):
    out = stop_row(tc, step=3, method="map3d", n_steps=6)
    naive = finish(tc)
    assert out["phase"] == "single" and naive["phase"] == "single"
    assert not out["fell"], out["fall_reason"]
    assert not naive["fell"], naive["fall_reason"]
    assert out["at_rest"]
    # V_L = 0.05 m holds up to the map's steady-walk assumption (step 3 of 6 is nearly steady).
    assert out["max_zmp_error"] <= 0.05 + 5e-3
    assert out["rule"] == expected_rule(kairo_map, tc)
    # The criteria allow a shorter step than the planned 0.2 m here: the stop is shorter.
    assert out["s1"] < naive["s1"] - 0.02
    assert out["com_travel_after_command"] < naive["com_travel_after_command"] - 0.02


def test_previous_method_constant_timing_and_online_stop_too():
    m2 = stop_row(0.4, step=3, method="map2d", n_steps=6)
    ct = stop_row(0.4, step=3, method="constant-timing", n_steps=6)
    on = stop_row(0.4, step=3, method="online", n_steps=6)
    assert not m2["fell"] and not ct["fell"] and not on["fell"]
    # Both keep the landing time; the previous method (Fig. 4) at its V_L of 0.10 m.
    assert m2["ts1"] == pytest.approx(0.8) and ct["ts1"] == pytest.approx(0.8)
    assert m2["decision"]["vl"] == 0.10 and ct["decision"]["vl"] == 0.05
    assert m2["s1"] < ct["s1"]  # the looser V_L admits a shorter step
    assert on["s1"] < ct["s1"]  # at the same V_L, re-timing the landing does (Fig. 8)


def test_online_estimated_stops_from_the_estimated_state():
    out = stop_row(0.4, step=3, method="online-estimated", n_steps=6)
    assert not out["fell"], out["fall_reason"]
    est = out["decision"]["estimate"]
    assert est["zmp_measured"]  # single support: the support foot's F/T gives the ZMP
    # The estimate is near the generator's state, but not equal to it.
    assert 0.0 < max(abs(e) for e in est["com_error"]) < 0.02
    assert out["rule"] in ("min_ts1", "shortest_reachable")


def test_stop_in_double_support_stops_in_place(finish):
    out = finish(0.85)
    assert out["phase"] == "double" and out["s1"] is None and out["ts1"] is None
    assert out["rule"] == "stop_in_place"
    assert not out["fell"], out["fall_reason"]
    assert out["steps_after_command"] == 0
    assert abs(out["com_travel_after_command"]) < 0.05


def test_landing_soon_keeps_the_original_step():
    out = stop_row(0.785, step=3, method="map3d", n_steps=6)
    assert out["landing_soon"] and out["rule"] == "landing_soon"
    assert out["s1"] == pytest.approx(0.2) and out["ts1"] == pytest.approx(0.8)
    assert out["speed_ratio"] > 1.0
    assert out["decision"]["landing_soon"]["why"] == ["re-plan time", "joint speed"]
    assert out["method_s1"] is not None and out["method_s1"] < 0.2  # what it would have taken
    assert not out["fell"], out["fall_reason"]


def test_a_landing_within_the_replan_time_keeps_the_original_step(monkeypatch):
    # 30 ms before the planned landing: the joints could re-target the swing (speed ratio
    # below 1), but that is inside the paper's 0.1 s re-plan time.
    out = stop_row(0.77, step=3, method="map3d", n_steps=6)
    assert out["landing_soon"] and out["rule"] == "landing_soon"
    assert out["speed_ratio"] < 1.0
    assert out["decision"]["landing_soon"]["why"] == ["re-plan time"]
    assert out["decision"]["landing_soon"]["lead"] == pytest.approx(0.03)
    assert out["s1"] == pytest.approx(0.2) and out["ts1"] == pytest.approx(0.8)
    assert not out["failed"], out["failure_reason"]
    assert out["min_support_margin"] > 0.02
    # Negative control: with the joint-speed rule alone the swing is re-targeted 30 ms
    # before it lands, and the measured ZMP reaches the sole's edge.
    import hrpstop.runs.trial as trial_module
    from hrpstop.stopping.controller import MIN_LEAD, StopController

    speed_only = functools.partial(StopController, replan_time=MIN_LEAD)
    monkeypatch.setattr(trial_module, "StopController", speed_only)
    old = stop_row(0.77, step=3, method="map3d", n_steps=6)
    assert old["rule"] == "shortest_reachable" and old["s1"] < 0.19
    assert old["min_support_margin"] < 0.005


def test_the_replan_time_is_checked():
    from hrpstop.runs.spec import TrialSpec
    from hrpstop.runs.trial import build_trial
    from hrpstop.stopping.controller import StopController

    trial = build_trial(TrialSpec(robot="kairo", n_steps=4, method="finish-step"))
    with pytest.raises(ConfigError, match=r"replan_time=0.001 s; valid: a time >= 0.01 s"):
        StopController(trial.session.controller, trial.method, replan_time=0.001)


def test_bad_command_time_is_a_clear_error():
    with pytest.raises(ConfigError, match=r"tc=1.5 s .*valid: \[0, 0.9\)"):
        stop_row(1.5, step=3)
    with pytest.raises(ConfigError, match=r"tc=-0\.1"):
        stop_row(-0.1, step=3)
    with pytest.raises(
        ConfigError, match=r"method='teleport'; valid: map3d, map2d, constant-timing, online"
    ):
        stop_row(0.2, method="teleport")
    with pytest.raises(PlanError, match=r"step=40; valid: 0\.\.5"):
        stop_row(0.2, step=40, n_steps=6)
    with pytest.raises(ConfigError, match="exactly one of tc"):
        stop_row(0.2, at=3.0)
    with pytest.raises(ConfigError, match=r"at=99"):
        stop_row(None, at=99.0)
