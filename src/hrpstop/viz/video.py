"""Videos of trials: MuJoCo offscreen renders of recorded states, encoded to MP4.

The encoder is the ffmpeg binary that the ``imageio-ffmpeg`` wheel ships, so
nothing is downloaded at run time. Rendering is offscreen; on a machine
without a display set ``MUJOCO_GL=egl``. The camera follows the CoM from the
front-left and slightly above, at a distance scaled to the robot's height.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hrpstop.atomic import atomic_path
from hrpstop.errors import ConfigError, SimulationError

__all__ = ["VideoInfo", "frame_times", "render_video", "video_info"]


@dataclass(frozen=True)
class VideoInfo:
    """What a written video holds.

    Attributes:
        path: the MP4 file.
        frames: number of frames.
        fps: frame rate [1] / [s].
        duration: frames / fps [s].
        size: (width, height) [px].
    """

    path: Path
    frames: int
    fps: float  # [1] / [s]
    duration: float  # [s]
    size: tuple[int, int]  # [px]

    def to_dict(self) -> dict[str, object]:
        """Plain JSON-ready values."""
        return {
            "path": str(self.path),
            "frames": self.frames,
            "fps": self.fps,
            "duration": self.duration,
            "size": list(self.size),
        }


def frame_times(times: np.ndarray, fps: float, speed: float = 1.0) -> np.ndarray:
    """Simulation times of the video frames: every ``speed / fps`` s from the first state [s].

    ``floor((t_end - t_0) fps / speed) + 1`` frames, the last at or before ``t_end``.
    """
    times = np.asarray(times, dtype=float)
    span = float(times[-1] - times[0])
    n = int(np.floor(span * fps / speed + 1e-9)) + 1
    return times[0] + np.arange(n) * (speed / fps)


def render_video(
    model: object,
    qpos: np.ndarray,
    times: np.ndarray,
    path: str | os.PathLike[str],
    *,
    fps: float = 30.0,
    speed: float = 1.0,
    size: tuple[int, int] = (640, 480),
    distance: float | None = None,
) -> VideoInfo:
    """Render recorded states of a run into an H.264 MP4 (written atomically).

    Args:
        model: the MuJoCo scene model the states belong to.
        qpos: recorded ``qpos`` per tick, (T, nq).
        times: their times [s], (T,), increasing.
        path: the ``.mp4`` file to write.
        fps: frames per second of the video [1] / [s].
        speed: simulated seconds per video second (2: twice as fast).
        size: (width, height) [px]; both even (H.264 needs it).
        distance: camera distance [m] (default: 1.7 x the robot's CoM height x 2).

    Returns:
        What was written (the frame count is ``len(frame_times(times, fps, speed))``).

    Raises:
        ConfigError: on inconsistent arguments.
        SimulationError: if offscreen rendering or the encoder fails.
    """
    import mujoco

    qpos = np.asarray(qpos, dtype=float)
    times = np.asarray(times, dtype=float)
    if qpos.ndim != 2 or qpos.shape[0] != times.shape[0] or qpos.shape[0] < 2:
        raise ConfigError(
            f"need matching qpos (T, nq) and times (T,), T >= 2; got {qpos.shape}, {times.shape}"
        )
    if np.any(np.diff(times) <= 0):
        raise ConfigError("times must increase strictly")
    if not (0 < fps <= 240 and 0 < speed <= 100):
        raise ConfigError(f"fps={fps}, speed={speed}; valid: 0 < fps <= 240, 0 < speed <= 100")
    width, height = size
    if width % 2 or height % 2 or not (16 <= width <= 3840 and 16 <= height <= 2160):
        raise ConfigError(f"size={size}; valid: even width 16-3840 and height 16-2160 [px]")
    path = Path(path)
    if path.suffix.lower() != ".mp4":
        raise ConfigError(f"video path {path} must end in .mp4")
    try:
        import imageio_ffmpeg
    except ImportError:
        raise ConfigError("imageio-ffmpeg is not installed: `pip install imageio-ffmpeg`") from None
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as error:  # no GL context: say how to get one
        raise SimulationError(
            f"cannot render offscreen ({error}); on a machine without a display set MUJOCO_GL=egl"
        ) from error
    data = mujoco.MjData(model)
    data.qpos[:] = qpos[0]
    mujoco.mj_forward(model, data)
    com_height = float(data.subtree_com[0][2])
    cam = mujoco.MjvCamera()
    cam.distance = distance if distance is not None else 3.4 * com_height
    cam.elevation, cam.azimuth = -12.0, 135.0
    picks = frame_times(times, fps, speed)
    index = np.clip(np.searchsorted(times, picks - 1e-9), 0, len(times) - 1)
    try:
        with atomic_path(path) as tmp:
            writer = imageio_ffmpeg.write_frames(
                str(tmp), (width, height), fps=fps, codec="libx264", pix_fmt_in="rgb24",
                quality=7, macro_block_size=2, ffmpeg_log_level="error",
            )  # fmt: skip
            writer.send(None)  # start the encoder
            try:
                for k in index:
                    data.qpos[:] = qpos[k]
                    mujoco.mj_forward(model, data)
                    cam.lookat[:] = [data.subtree_com[0][0], data.subtree_com[0][1], com_height]
                    renderer.update_scene(data, cam)
                    writer.send(np.ascontiguousarray(renderer.render()))
            finally:
                writer.close()
    except (OSError, RuntimeError) as error:
        raise SimulationError(f"cannot encode {path}: {error}") from error
    finally:
        renderer.close()
    return VideoInfo(path, len(index), float(fps), len(index) / fps, (width, height))


def video_info(path: str | os.PathLike[str]) -> tuple[int, float]:
    """(frame count, duration [s]) of a video file, as ffmpeg decodes it."""
    import imageio_ffmpeg

    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"video {path} does not exist")
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(path))
    return int(frames), float(seconds)
