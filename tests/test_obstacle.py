"""An obstacle seen by the rangefinder triggers the stop; the robot rests before touching it."""

import pytest
from conftest import stop_row

from hrpstop import ConfigError
from hrpstop.stopping.obstacle import ObstacleSpec


def test_obstacle_moved_into_the_path_stops_the_robot_before_it():
    out = stop_row(method="map3d", obstacle=ObstacleSpec(appear_at=5.0, distance=0.7))
    obs = out["obstacle"]
    assert obs["seen"] and out["commanded"]
    assert 0 < obs["range_at_command"] < 0.8
    assert out["command_time"] >= 5.0
    assert not out["fell"], out["fall_reason"]
    assert obs["rested_before_touching"] and not obs["touched"]
    assert obs["min_clearance"] > 0.05


def test_bad_obstacle_parameters_are_clear_errors():
    with pytest.raises(ConfigError, match=r"distance=-1\.0 m; valid: \[0\.2, 10\]"):
        ObstacleSpec(distance=-1.0)
    with pytest.raises(ConfigError, match="appear_at=-2"):
        ObstacleSpec(appear_at=-2.0)
    with pytest.raises(ConfigError, match="threshold"):
        ObstacleSpec(threshold=0.0)
    with pytest.raises(ConfigError, match="either a command time"):
        stop_row(0.3, obstacle=ObstacleSpec())
