"""A trial's states become an MP4 with the frame count the frame rate implies."""

from __future__ import annotations

import numpy as np
import pytest

from hrpstop.errors import ConfigError
from hrpstop.robots import get_robot, mujoco_model, new_data
from hrpstop.viz.video import frame_times, render_video, video_info


@pytest.fixture(scope="module")
def swaying_states():
    """Half a second of kairo swaying its chest (states, no physics), (T, nq) and (T,)."""
    robot = get_robot("kairo")
    model = mujoco_model(robot)
    data = new_data(robot, model)
    times = np.arange(0.0, 0.5 + 1e-9, 0.005)
    qpos = np.repeat(data.qpos[None], len(times), axis=0)
    adr = model.jnt_qposadr[model.joint("chest_yaw").id]
    qpos[:, adr] = 0.3 * np.sin(2 * np.pi * times)
    return model, qpos, times


def test_frame_times_follow_the_rate():
    times = np.linspace(0.0, 2.0, 401)
    assert len(frame_times(times, 30.0)) == 61  # 0, 1/30, ..., 2.0
    assert len(frame_times(times, 30.0, speed=2.0)) == 31


def test_video_has_the_expected_frame_count(swaying_states, tmp_path):
    model, qpos, times = swaying_states
    path = tmp_path / "sway.mp4"
    info = render_video(model, qpos, times, path, fps=20.0, size=(160, 120))
    assert info.frames == len(frame_times(times, 20.0)) == 11
    frames, seconds = video_info(path)
    assert frames == 11
    assert seconds == pytest.approx(11 / 20.0, abs=0.06)
    assert not list(tmp_path.glob(".*"))  # no temporary file left


def test_video_frames_show_the_motion(swaying_states, tmp_path):
    import imageio_ffmpeg

    model, qpos, times = swaying_states
    path = tmp_path / "sway.mp4"
    render_video(model, qpos, times, path, fps=20.0, size=(160, 120))
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    assert tuple(meta["size"]) == (160, 120)
    frames = [np.frombuffer(f, np.uint8).reshape(120, 160, 3) for f in reader]
    assert len(frames) == 11
    assert frames[0].std() > 10  # a picture, not a blank frame
    assert np.abs(frames[0].astype(int) - frames[5]).mean() > 0.5  # the chest moved


def test_bad_arguments_leave_no_file(swaying_states, tmp_path):
    model, qpos, times = swaying_states
    with pytest.raises(ConfigError, match=r"must end in \.mp4"):
        render_video(model, qpos, times, tmp_path / "x.avi")
    with pytest.raises(ConfigError, match="even width"):
        render_video(model, qpos, times, tmp_path / "x.mp4", size=(161, 120))
    with pytest.raises(ConfigError, match="matching qpos"):
        render_video(model, qpos[:5], times, tmp_path / "x.mp4")
    assert not list(tmp_path.iterdir())
