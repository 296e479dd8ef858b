"""Pictures of trials: a filmstrip of MuJoCo renders from a trace's recorded states.

Rendering is offscreen; on a machine without a display set ``MUJOCO_GL=egl``
(the CLI does it when no display is set). The camera follows the CoM from the
side and slightly above.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from hrpstop.atomic import atomic_path
from hrpstop.errors import ConfigError, SimulationError
from hrpstop.runs.states import StateTrajectory

__all__ = ["render_filmstrip", "render_states_filmstrip"]


def render_filmstrip(
    model: object,
    qpos: np.ndarray,
    times: np.ndarray,
    path: str | os.PathLike[str],
    n_frames: int = 8,
    marks: dict[float, str] | None = None,
    title: str = "",
    size: tuple[int, int] = (360, 300),
    mocap_pos: np.ndarray | None = None,
    azimuth: float = 110.0,
) -> Path:
    """Render ``n_frames`` evenly spaced states of a run into one PNG.

    Args:
        model: The MuJoCo scene model the states belong to.
        qpos: Recorded ``qpos`` per tick, (T, nq).
        times: Their times [s], (T,).
        path: PNG to write (atomically).
        n_frames: Frames in the strip (2..24).
        marks: Extra frames at these times [s], labelled (e.g. ``{4.8: "stop command"}``).
        title: Figure title.
        size: Width and height of one frame [px].
        mocap_pos: Mocap body positions per tick [m], (T, nmocap, 3) (e.g. an
            obstacle that appears); default: the model's.
        azimuth: The camera's azimuth [deg] (110: from the robot's left, a little
            behind; 180: from the front).
    """
    import mujoco

    if not 2 <= n_frames <= 24:
        raise ConfigError(f"n_frames={n_frames}; valid: 2..24")
    qpos = np.asarray(qpos, dtype=float)
    times = np.asarray(times, dtype=float)
    if qpos.ndim != 2 or qpos.shape[0] != times.shape[0] or qpos.shape[0] < 2:
        raise ConfigError(
            f"need matching qpos (T, nq) and times (T,); got {qpos.shape}, {times.shape}"
        )
    picks = {float(t): f"t = {t:.2f} s" for t in np.linspace(times[0], times[-1], n_frames)}
    for t, label in (marks or {}).items():
        picks[float(t)] = f"t = {t:.2f} s: {label}"
    chosen = sorted(picks.items())
    try:
        renderer = mujoco.Renderer(model, size[1], size[0])
    except Exception as error:  # no GL context: say how to get one
        raise SimulationError(
            f"cannot render offscreen ({error}); on a machine without a display set MUJOCO_GL=egl"
        ) from error
    data = mujoco.MjData(model)
    cam = mujoco.MjvCamera()
    cam.distance, cam.elevation, cam.azimuth = 2.6, -12.0, float(azimuth)
    images = []
    for t, _ in chosen:
        k = int(np.clip(np.searchsorted(times, t), 0, len(times) - 1))
        data.qpos[:] = qpos[k]
        if mocap_pos is not None and len(mocap_pos[k]):
            data.mocap_pos[:] = mocap_pos[k]
        mujoco.mj_forward(model, data)
        cam.lookat[:] = [data.subtree_com[0][0], data.subtree_com[0][1], 0.6]
        renderer.update_scene(data, cam)
        images.append(renderer.render().copy())
    renderer.close()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = min(len(images), 6)
    rows = int(np.ceil(len(images) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.3 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, img, (_, label) in zip(axes.flat, images, chosen, strict=False):
        ax.imshow(img)
        ax.set_title(label, fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)
    return Path(path)


def render_states_filmstrip(
    states: StateTrajectory,
    path: str | os.PathLike[str],
    n_frames: int = 8,
    title: str | None = None,
) -> Path:
    """:func:`render_filmstrip` of a state file's trajectory, in the scene it holds.

    Args:
        states: A loaded state file (:func:`hrpstop.runs.states.load_states`).
        path: PNG to write (atomically).
        n_frames: Frames in the strip (2..24).
        title: Figure title (default: the robot and the time span).
    """
    if states.n_ticks < 2:
        raise ConfigError(f"the state file holds {states.n_ticks} ticks; a filmstrip needs >= 2")
    if title is None:
        title = f"{states.robot}: replay of {states.time[0]:.2f}-{states.time[-1]:.2f} s"
    return render_filmstrip(
        states.model(),
        states.qpos,
        states.time,
        path,
        n_frames=n_frames,
        title=title,
        mocap_pos=states.mocap_pos,
    )
