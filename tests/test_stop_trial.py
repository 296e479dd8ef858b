"""Emergent stops in MuJoCo: no fall, and shorter than finishing the step where allowed."""

import pytest

from hrpstop import ConfigError
from hrpstop.stop_trial import run_stop_trial


@pytest.mark.parametrize("tc", [0.1, 0.3, 0.6])
def test_online_stop_in_single_support_does_not_fall_and_beats_finish_step(tc):
    online = run_stop_trial(tc, step=3, method="online", n_steps=6)
    naive = run_stop_trial(tc, step=3, method="finish-step", n_steps=6)
    assert not online["fell"], online["fall_reason"]
    assert not naive["fell"], naive["fall_reason"]
    assert online["phase"] == "single"
    assert online["max_zmp_error"] <= 0.05 + 1e-9  # the criterion V_L holds in the loop
    if online["s1"] < naive["s1"] - 0.02:
        assert online["com_travel_after_command"] < naive["com_travel_after_command"]


def test_stop_in_double_support_stops_in_place():
    out = run_stop_trial(0.85, step=3, method="online", n_steps=6)
    assert out["phase"] == "double" and out["s1"] is None
    assert not out["fell"], out["fall_reason"]
    assert out["steps_after_command"] == 0


def test_bad_command_time_is_a_clear_error():
    with pytest.raises(ConfigError, match="tc"):
        run_stop_trial(1.5, step=3)
    with pytest.raises(ConfigError, match="method"):
        run_stop_trial(0.2, method="teleport")
