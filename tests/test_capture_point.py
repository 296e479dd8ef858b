"""The capture-point baseline: registered, reachable, and a real stop in MuJoCo."""

import pytest
from conftest import stop_row

from hrpstop.stopping.methods import list_methods


def test_registered():
    assert "capture-point" in list_methods()


@pytest.mark.parametrize("tc", [0.1, 0.7])
def test_capture_point_stop_does_not_fall_and_beats_finish_step(tc):
    cp = stop_row(tc, step=3, method="capture-point", n_steps=6)
    naive = stop_row(tc, step=3, method="finish-step", n_steps=6)
    assert not cp["fell"], cp["fall_reason"]
    assert cp["ts1"] >= tc + 0.1 - 1e-9  # lands at least the re-plan time after the command
    # It steps onto the capture point (clipped to the maps' step-length grid), at the earliest
    # landing the swing leg can reach within its joint-speed limits.
    assert cp["rule"] == "capture_point"
    assert cp["s1"] == pytest.approx(min(max(cp["decision"]["capture_x_unclipped"], -0.2), 0.3))
    assert cp["speed_ratio"] is None or cp["speed_ratio"] <= 1.0
    assert cp["com_travel_after_command"] < naive["com_travel_after_command"]
