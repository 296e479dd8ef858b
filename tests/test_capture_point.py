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
    assert cp["ts1"] > tc  # lands after the command
    assert -0.2 <= cp["s1"] <= 0.3
    assert cp["com_travel_after_command"] < naive["com_travel_after_command"]
