"""Export the state trajectory of a run: every control tick's MuJoCo state, and the scene.

A state file (``.npz``, written by :func:`save_states`, read by
:func:`load_states`) holds, per control tick ``k`` (n ticks):

* ``time`` (n,) [s]: the plan clock at the end of the tick (the trace's time);
* ``sim_time`` (n,) [s]: MuJoCo's ``data.time`` then (the plan clock plus the settling);
* ``qpos`` (n, nq), ``qvel`` (n, nv): the state *after* the tick's physics steps,
  the one the tick's measurement was read from (free joint: position [m] and
  wxyz quaternion in world, then joint angles [rad]);
* ``ctrl`` (n, nu) [rad]: the servo input of the tick's last physics step;
* ``joint_refs`` (n, nu) [rad]: the tick's joint references (``ctrl[k] -
  joint_refs[k]`` is its velocity feed-forward). The simulator ramps the servo
  input over the tick (first-order hold): physics step ``i`` of ``m`` in tick
  ``k`` applies ``ctrl[k-1] + (ctrl[k] - ctrl[k-1]) i/m`` (``initial_ctrl`` for
  ``k = 0``); when ``ramp_feedforward`` is False (the feed-forward held, the
  model before 2026-12-17) it applies ``joint_refs[k-1] + (joint_refs[k] -
  joint_refs[k-1]) i/m + (ctrl[k] - joint_refs[k])``. So a replay can apply
  exactly what the simulator applied;
* ``xfrc_applied`` (n, nbody, 6): external force [N] and torque [N m] on each
  body, in world, during the tick (a push acts on the waist);
* ``qacc_warmstart`` (n, nv): the constraint solver's warm start after the tick
  (part of MuJoCo's integration state: with it a one-tick re-simulation from
  ``qpos[k], qvel[k]`` reproduces ``qpos[k+1]`` to rounding, without it to about 1e-9);
* ``mocap_pos`` (n, nmocap, 3) [m], ``mocap_quat`` (n, nmocap, 4): mocap bodies
  (an obstacle that appears) after the tick;

and, once: ``initial_qpos``, ``initial_qvel``, ``initial_joint_refs``,
``initial_time`` (the state before the first tick, so tick 0 can be replayed too),
``scene_xml`` (the simulated scene as MuJoCo compiled it, see
:mod:`hrpstop.sim.scene_file`), ``robot`` (name), ``control_dt`` [s],
``physics_dt`` [s] and ``format_version``; ``initial_ctrl`` and ``ramp_feedforward``
(files written before them load with ``initial_joint_refs`` and False).
"""

from __future__ import annotations

import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hrpstop.atomic import atomic_path
from hrpstop.control.walking import TickOutput
from hrpstop.errors import ConfigError
from hrpstop.robots.measurement import Measurement
from hrpstop.runs.loop import Loop, Observer

__all__ = [
    "FORMAT_VERSION",
    "StateRecorder",
    "StateTrajectory",
    "check_states_path",
    "load_states",
    "save_states",
]

FORMAT_VERSION = 1
SERIES = ("time", "sim_time", "qpos", "qvel", "ctrl", "joint_refs", "xfrc_applied")
SERIES += ("qacc_warmstart", "mocap_pos", "mocap_quat")
INITIAL = ("initial_time", "initial_qpos", "initial_qvel", "initial_joint_refs")
SCALARS = ("scene_xml", "robot", "control_dt", "physics_dt", "format_version")
OPTIONAL = ("initial_ctrl", "ramp_feedforward")  # absent from files written before them


@dataclass(frozen=True)
class StateTrajectory:
    """A run's per-tick MuJoCo states and its scene (the content of a state file).

    The per-tick arrays are those of the module docstring; ``initial_*`` is the
    state before the first tick.
    """

    time: np.ndarray  # (n,) [s] plan clock
    sim_time: np.ndarray  # (n,) [s] MuJoCo time
    qpos: np.ndarray  # (n, nq)
    qvel: np.ndarray  # (n, nv)
    ctrl: np.ndarray  # (n, nu) [rad]
    joint_refs: np.ndarray  # (n, nu) [rad]
    xfrc_applied: np.ndarray  # (n, nbody, 6) [N], [N m] in world
    qacc_warmstart: np.ndarray  # (n, nv)
    mocap_pos: np.ndarray  # (n, nmocap, 3) [m]
    mocap_quat: np.ndarray  # (n, nmocap, 4) wxyz
    initial_time: float  # [s] plan clock
    initial_qpos: np.ndarray  # (nq,)
    initial_qvel: np.ndarray  # (nv,)
    initial_joint_refs: np.ndarray  # (nu,) [rad]
    scene_xml: str
    robot: str
    control_dt: float  # [s]
    physics_dt: float  # [s]
    format_version: int = FORMAT_VERSION
    initial_ctrl: np.ndarray | None = None  # (nu,) [rad] servo input before the first tick
    ramp_feedforward: bool = False  # the servo input ramps from ctrl[k-1] to ctrl[k]

    @property
    def n_ticks(self) -> int:
        """Number of recorded control ticks."""
        return int(self.time.shape[0])

    def model(self) -> object:
        """The scene as a :class:`mujoco.MjModel` (compiled from ``scene_xml``)."""
        import mujoco

        return mujoco.MjModel.from_xml_string(self.scene_xml)


def check_states_path(path: str | os.PathLike[str]) -> Path:
    """``path`` as a Path if it names a ``.npz`` file; :class:`ConfigError` otherwise."""
    p = Path(path)
    if p.suffix.lower() != ".npz":
        raise ConfigError(f"state file {p} must end in .npz (a NumPy archive)")
    return p


class StateRecorder(Observer):
    """Records the simulator's state at every tick, for :func:`save_states`.

    Args:
        path: Write the file here at the end of the run (None: keep it in
            :attr:`trajectory` only). Checked before the run starts.

    Attributes:
        trajectory: The recorded states, after the run (also when it fell).
    """

    def __init__(self, path: str | os.PathLike[str] | None = None) -> None:
        self.path = None if path is None else check_states_path(path)
        self.trajectory: StateTrajectory | None = None
        self._rows: dict[str, list[np.ndarray]] = {k: [] for k in SERIES}
        self._once: dict[str, object] = {}

    def on_start(self, loop: Loop) -> None:
        """Keep the scene and the state before the first tick."""
        sim = loop.session.sim
        d = sim.data
        refs = sim.joint_refs
        self._once = {
            "initial_time": float(loop.session.time),
            "initial_qpos": d.qpos.copy(),
            "initial_qvel": d.qvel.copy(),
            "initial_joint_refs": d.ctrl.copy() if refs is None else refs,
            "scene_xml": sim.scene_xml(),
            "robot": sim.robot.name,
            "control_dt": float(sim.control_dt),
            "physics_dt": float(sim.model.opt.timestep),
            "initial_ctrl": d.ctrl.copy(),
            "ramp_feedforward": bool(sim.ramp_feedforward),
        }

    def on_tick(self, loop: Loop, out: TickOutput, meas: Measurement) -> None:
        """Record the state after this tick's physics steps."""
        sim = loop.session.sim
        d = sim.data
        rows = self._rows
        rows["time"].append(np.float64(out.time))
        rows["sim_time"].append(np.float64(d.time))
        rows["qpos"].append(d.qpos.copy())
        rows["qvel"].append(d.qvel.copy())
        rows["ctrl"].append(d.ctrl.copy())
        refs = sim.joint_refs
        rows["joint_refs"].append(d.ctrl.copy() if refs is None else refs)
        rows["xfrc_applied"].append(d.xfrc_applied.copy())
        rows["qacc_warmstart"].append(d.qacc_warmstart.copy())
        rows["mocap_pos"].append(d.mocap_pos.copy())
        rows["mocap_quat"].append(d.mocap_quat.copy())

    def on_end(self, loop: Loop) -> None:
        """Assemble the trajectory and write the file."""
        m = loop.session.sim.model
        shapes = {
            "time": (0,),
            "sim_time": (0,),
            "qpos": (0, m.nq),
            "qvel": (0, m.nv),
            "ctrl": (0, m.nu),
            "joint_refs": (0, m.nu),
            "xfrc_applied": (0, m.nbody, 6),
            "qacc_warmstart": (0, m.nv),
            "mocap_pos": (0, m.nmocap, 3),
            "mocap_quat": (0, m.nmocap, 4),
        }
        arrays = {
            k: np.array(v, dtype=float) if v else np.zeros(shapes[k]) for k, v in self._rows.items()
        }
        self.trajectory = StateTrajectory(**arrays, **self._once)  # type: ignore[arg-type]
        if self.path is not None:
            save_states(self.path, self.trajectory)


def save_states(path: str | os.PathLike[str], states: StateTrajectory) -> Path:
    """Write ``states`` to ``path`` (``.npz``, compressed), atomically."""
    p = check_states_path(path)
    payload = {k: np.asarray(getattr(states, k)) for k in SERIES + INITIAL + SCALARS}
    payload["initial_ctrl"] = np.asarray(
        states.initial_joint_refs if states.initial_ctrl is None else states.initial_ctrl
    )
    payload["ramp_feedforward"] = np.asarray(bool(states.ramp_feedforward))
    with atomic_path(p) as tmp, open(tmp, "wb") as fh:
        np.savez_compressed(fh, **payload)
    return p


def _fail(path: Path, what: str) -> ConfigError:
    return ConfigError(
        f"{path} is not an hrpstop state file: {what}; write one with "
        "`hrpstop walk --states PATH.npz` or `hrpstop stop ... --states PATH.npz`"
    )


def load_states(path: str | os.PathLike[str], *, check_scene: bool = True) -> StateTrajectory:
    """Read a state file written by :func:`save_states`, checking keys and shapes.

    Args:
        path: The ``.npz`` file.
        check_scene: Also compile ``scene_xml`` and check its sizes against the arrays.

    Raises:
        ConfigError: A missing file, another suffix, not a NumPy archive, a
            missing key, inconsistent shapes, another format version, or a
            scene that does not load or does not fit the states.
    """
    p = check_states_path(path)
    if not p.is_file():
        raise ConfigError(f"state file {p} does not exist")
    try:
        with np.load(p, allow_pickle=False) as npz:
            raw = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as error:
        raise _fail(p, f"not a readable NumPy .npz archive ({error})") from error
    missing = [k for k in SERIES + INITIAL + SCALARS if k not in raw]
    if missing:
        raise _fail(p, f"missing keys {missing} (it has {sorted(raw)})")
    version = int(raw["format_version"])
    if version != FORMAT_VERSION:
        raise _fail(p, f"format_version {version}; this hrpstop reads {FORMAT_VERSION}")
    n = raw["time"].shape[0]
    for k in SERIES:
        if raw[k].shape[:1] != (n,):
            raise _fail(p, f"{k} has shape {raw[k].shape}, not {n} ticks like time")
    fields = {k: raw[k] for k in SERIES}
    fields.update({k: raw[k] for k in ("initial_qpos", "initial_qvel", "initial_joint_refs")})
    states = StateTrajectory(
        **fields,
        initial_time=float(raw["initial_time"]),
        scene_xml=str(raw["scene_xml"]),
        robot=str(raw["robot"]),
        control_dt=float(raw["control_dt"]),
        physics_dt=float(raw["physics_dt"]),
        format_version=version,
        initial_ctrl=raw.get("initial_ctrl", raw["initial_joint_refs"]),
        ramp_feedforward=bool(raw["ramp_feedforward"]) if "ramp_feedforward" in raw else False,
    )
    if check_scene:
        _check_scene(p, states)
    return states


def _check_scene(p: Path, states: StateTrajectory) -> None:
    """The scene loads and its sizes fit the arrays."""
    try:
        m = states.model()
    except ValueError as error:
        raise _fail(p, f"its scene_xml does not load in MuJoCo ({error})") from error
    want = {
        "qpos": (m.nq,),  # type: ignore[attr-defined]
        "qvel": (m.nv,),  # type: ignore[attr-defined]
        "ctrl": (m.nu,),  # type: ignore[attr-defined]
        "joint_refs": (m.nu,),  # type: ignore[attr-defined]
        "qacc_warmstart": (m.nv,),  # type: ignore[attr-defined]
        "xfrc_applied": (m.nbody, 6),  # type: ignore[attr-defined]
        "mocap_pos": (m.nmocap, 3),  # type: ignore[attr-defined]
    }
    for k, tail in want.items():
        got = getattr(states, k).shape[1:]
        if got != tail:
            raise _fail(p, f"{k} rows have shape {got} but its scene needs {tail}")
