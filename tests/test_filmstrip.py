"""Filmstrips of trials: real MuJoCo renders of the recorded states."""

import numpy as np
import pytest

from hrpstop import ConfigError
from hrpstop.pattern.gait import straight_walk
from hrpstop.robots import loading
from hrpstop.robots.registry import get_robot
from hrpstop.runs.walk import run_plan, walk_params_for
from hrpstop.viz.filmstrip import render_filmstrip


def test_filmstrip_of_a_short_walk(tmp_path):
    import matplotlib.image as mpimg

    robot = get_robot("kairo")
    _, trace = run_plan(robot, straight_walk(walk_params_for(robot, 1)), duration=1.0)
    arr = trace.arrays()
    path = render_filmstrip(
        loading.mujoco_model(robot),
        arr["qpos"],
        arr["time"],
        tmp_path / "strip.png",
        n_frames=4,
        marks={0.5: "mark"},
    )
    img = mpimg.imread(path)
    assert img.shape[0] > 100 and img.shape[1] > 400
    assert float(np.std(img[..., :3])) > 0.05  # not a blank image: the robot and floor are drawn


def test_bad_filmstrip_arguments(tmp_path):
    robot = get_robot("kairo")
    model = loading.mujoco_model(robot)
    with pytest.raises(ConfigError, match="n_frames"):
        render_filmstrip(
            model, np.zeros((5, model.nq)), np.arange(5.0), tmp_path / "x.png", n_frames=1
        )
    with pytest.raises(ConfigError, match="matching"):
        render_filmstrip(model, np.zeros((5, model.nq)), np.arange(4.0), tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()
