"""Physics runs: the robots stand at half-sitting; without servos they fall."""

from __future__ import annotations

import json

import pytest

from hrpstop.cli import main
from hrpstop.robots.kairo import KAIRO_MJCF_PATH, kairo_xml
from hrpstop.robots.registry import get_robot
from hrpstop.sim.standing import StandResult, run_standing

ROBOTS = ["kairo", "talos"]


@pytest.fixture(scope="session", params=ROBOTS)
def standing(request: pytest.FixtureRequest) -> StandResult:
    return run_standing(get_robot(request.param), 10.0)


def test_stands_ten_seconds(standing: StandResult):
    assert not standing.fell
    assert standing.simulated == pytest.approx(10.0)
    assert standing.samples > 1000


def test_ft_zmp_inside_support_polygon_and_matches_cop(standing: StandResult):
    assert standing.min_support_margin > 0.01  # [m]
    assert standing.max_zmp_cop_disagreement < 0.005  # [m]


@pytest.mark.parametrize("name", ROBOTS)
def test_falls_without_servos(name: str):
    result = run_standing(get_robot(name), 3.0, servo_scale=0.0)
    assert result.fell
    assert result.simulated < 2.0


def test_committed_kairo_matches_a_fresh_build():
    assert KAIRO_MJCF_PATH.read_text() == kairo_xml(), (
        "models/kairo/kairo.xml is stale: run `python -m hrpstop.robots.kairo`"
    )


def test_robot_list_and_info_json(capsys: pytest.CaptureFixture[str]):
    assert main(["robot", "list", "--json"]) == 0
    robots = json.loads(capsys.readouterr().out)
    assert robots[0] == "kairo" and "talos" in robots
    for name in ROBOTS:
        assert main(["robot", "info", name, "--json"]) == 0
        info = json.loads(capsys.readouterr().out)
        assert info["name"] == name
        assert info["dof"] == len(get_robot(name).joint_names)
        for key in ("mass", "height", "com_height"):
            assert info[key] > 0
        assert set(info["sole"]) == {"length", "width", "ankle_to_heel"}
        robot = get_robot(name)  # the defaults scaled to the sole are printed too
        assert info["sole_scale"] == robot.sole_scale and info["default_vl"] == robot.default_vl
        assert info["state_feedback"] == pytest.approx(0.01 / robot.sole_scale)


def test_robot_info_unknown_name_lists_robots(capsys: pytest.CaptureFixture[str]):
    assert main(["robot", "info", "nope", "--json"]) == 2
    assert "kairo" in capsys.readouterr().err


def test_stand_cli_json(capsys: pytest.CaptureFixture[str]):
    assert main(["stand", "--robot", "kairo", "--seconds", "0.5", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["fell"] is False
    assert result["max_zmp_cop_disagreement"] < 0.005
