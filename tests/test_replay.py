"""A stop trial's recording holds the robot, CoM, ZMPs, polygon, feet and the stop annotations."""

import pytest
from conftest import stop_row

from hrpstop.cli import main
from hrpstop.viz.recording import ENTITIES, recorded_entities


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("rrd") / "stop.rrd"
    out = stop_row(0.3, step=2, method="map3d", n_steps=4, rrd=str(path))
    assert not out["fell"]
    return path


def test_recording_has_the_trial_and_the_stop_annotations(recording):
    found = recorded_entities(recording)
    missing = [e for e in ENTITIES if e not in found]
    assert not missing
    assert any(e.startswith("world/robot/") for e in found)
    assert {"stop/command", "stop/s1", "stop/ts1", "world/stop/landing"} <= found


def test_replay_check_and_headless_message(recording, capsys, monkeypatch):
    assert main(["replay", str(recording), "--check"]) == 0
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["replay", str(recording)]) == 0
    assert "no display" in capsys.readouterr().out
    assert main(["replay", str(recording) + ".missing"]) == 2
