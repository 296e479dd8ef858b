"""What a Monte Carlo runs: its config, the trial every draw disturbs, and the draws."""

from __future__ import annotations

import functools
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hrpstop.constants import PAPER_REPLAN_TIME
from hrpstop.errors import ConfigError, HrpstopError
from hrpstop.robustness.spec import DisturbanceSpec
from hrpstop.sim.disturbances import Disturbance
from hrpstop.stopping.controller import SPEED_LIMIT

if TYPE_CHECKING:
    from hrpstop.runs.spec import TrialSpec

__all__ = [
    "FORMAT",
    "MonteCarloConfig",
    "OutputFolderError",
    "TrialDraw",
    "draw_trial",
    "trial_spec",
]

FORMAT = "hrpstop-montecarlo/1"
# map2d is the paper's previous method (Fig. 4, V_L = vl_2d) since issue 15; before, it
# was what is now constant-timing. Neither constant-timing nor online-estimated is a
# default: each would add a stop trial to every Monte Carlo draw.
DEFAULT_METHODS = ("map3d", "map2d", "finish-step", "capture-point")
PARAMS_FILE = "params.json"
TRIALS_FILE = "trials.jsonl"
RUNS_FILE = "runs.jsonl"
_FOREIGN = ("sweep.jsonl", "summary.json", "robustness.json", TRIALS_FILE)


class OutputFolderError(HrpstopError):
    """The output folder holds results of other parameters (or of an unknown run)."""


@dataclass(frozen=True)
class MonteCarloConfig:
    """What a Monte Carlo runs (everything but ``trials`` fixes the results).

    Attributes:
        spec: The disturbance distribution.
        trials: Trials to run (indices 0 .. trials - 1).
        seed: Master seed; trial i derives its own from (seed, i).
        methods: Stop methods, each run on every trial.
        robot: Robot name, or the path of a robot ``.toml`` file (made absolute
            here: Dask workers may run in another working directory); None: the
            default robot.
        n_steps: Full-length steps of the walk.
        first_step: The command times are drawn over steps ``first_step``, ``first_step + 1``.
        tc: A fixed command time on step ``first_step``'s phase clock [s] instead.
        map_path: Criteria map file for the map methods (default: the disk cache).
        controller: The walking controller every trial runs
            (:class:`~hrpstop.control.walking_config.WalkingConfig`); None: the defaults.
    """

    spec: DisturbanceSpec
    trials: int
    seed: int = 0
    methods: tuple[str, ...] = DEFAULT_METHODS
    robot: str | None = None
    n_steps: int = 6
    first_step: int = 3
    tc: float | None = None
    map_path: str | None = None
    controller: Any = None

    def __post_init__(self) -> None:
        from hrpstop.control.walking_config import WalkingConfig
        from hrpstop.robots.registry import robot_reference

        if self.controller is not None and not isinstance(self.controller, WalkingConfig):
            raise ConfigError(
                f"controller must be a WalkingConfig or None, got {type(self.controller).__name__}"
            )
        from hrpstop.stopping.methods import list_methods

        if self.robot is not None and not isinstance(self.robot, str):
            raise ConfigError(
                f"robot={self.robot!r}; valid: a robot name or the path of a .toml robot file"
            )
        object.__setattr__(self, "robot", robot_reference(self.robot))

        known = list_methods()
        bad = [m for m in self.methods if m not in known]
        if bad or not self.methods or len(set(self.methods)) != len(self.methods):
            raise ConfigError(
                f"Monte Carlo methods={list(self.methods)}: give distinct names from "
                f"{', '.join(known)}"
            )
        for name in ("trials", "seed", "n_steps", "first_step"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool):
                raise ConfigError(f"{name}={v!r} must be an integer")
        if self.trials < 1:
            raise ConfigError(f"trials={self.trials} must be >= 1")
        if self.seed < 0:
            raise ConfigError(f"seed={self.seed} must be >= 0")
        if not 0 <= self.first_step <= self.n_steps - 2:
            raise ConfigError(
                f"first_step={self.first_step}; valid: 0..{self.n_steps - 2} "
                f"for n_steps={self.n_steps}"
            )
        if not isinstance(self.spec, DisturbanceSpec):
            raise ConfigError(f"spec must be a DisturbanceSpec, got {type(self.spec).__name__}")
        self.cycle()  # validates robot and tc

    def cycle(self) -> tuple[float, int, float, int | None]:
        """(cycle start [s], ticks in the cycle, control period [s], the fixed tick or None)."""
        return _cycle(self.robot, self.n_steps, self.first_step, self.tc)

    def params(self) -> dict[str, Any]:
        """Everything the results depend on (not ``trials``), JSON-ready."""
        from hrpstop import __version__
        from hrpstop.provenance import source_digest
        from hrpstop.robots.loading import robot_digest

        robot = trial_spec(self).robot_description
        return {
            "format": FORMAT,
            "hrpstop": __version__,
            # The package's source (hrpstop.provenance): other code is another study.
            "source": source_digest(),
            "spec": self.spec.text(),
            "seed": self.seed,
            "methods": list(self.methods),
            "robot": robot.name,
            # The robot simulated and controlled (its compiled scene and description):
            # an edited robot file is another study.
            "robot_digest": robot_digest(robot),
            "n_steps": self.n_steps,
            "first_step": self.first_step,
            "tc": self.tc,
            "map_path": None if self.map_path is None else str(Path(self.map_path).resolve()),
            # The walking controller every trial runs: another one (or a change of the
            # defaults, e.g. the servos' feed-forward ramp) is another study, not a
            # resumption.
            "controller": repr(trial_spec(self).controller),
            # The stop controller's landing-soon rule (hrpstop.stopping.controller).
            "stop_rule": {"replan_time": PAPER_REPLAN_TIME, "speed_limit": SPEED_LIMIT},
        }

    def key(self) -> str:
        """16 hex digits of the SHA-256 of :meth:`params`."""
        return _key(self)


@functools.lru_cache(maxsize=16)
def _key(cfg: MonteCarloConfig) -> str:
    text = json.dumps(cfg.params(), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@functools.lru_cache(maxsize=16)
def _cycle(
    robot: str | None, n_steps: int, first_step: int, tc: float | None
) -> tuple[float, int, float, int | None]:
    from hrpstop.runs.sweep import command_grid
    from hrpstop.stopping.injector import command_time

    spec = _spec(robot, n_steps, None, "finish-step")
    plan, dt = spec.plan, spec.dt
    t0, n = command_grid(plan, first_step, dt)
    fixed = None
    if tc is not None:
        t = command_time(plan, dt, tc=tc, step=first_step)
        fixed = round((t - t0) / dt)
    return t0, n, dt, fixed


@dataclass(frozen=True)
class TrialDraw:
    """What trial ``index`` drew.

    Attributes:
        index: Trial index.
        tick: Command tick from the start of the gait cycle [1] (× dt in [s]).
        disturbance: Its disturbance (``seed``: its sensor-noise seed).
    """

    index: int
    tick: int
    disturbance: Disturbance


def draw_trial(cfg: MonteCarloConfig, index: int) -> TrialDraw:
    """Trial ``index``'s draw (a pure function of ``cfg.seed``, ``cfg.spec`` and ``index``)."""
    _, n, _, fixed = cfg.cycle()
    rng = np.random.default_rng(np.random.SeedSequence(cfg.seed, spawn_key=(index,)))
    noise_seed = int(rng.integers(0, 2**31 - 1))
    tick = fixed if fixed is not None else int(rng.integers(0, n))
    return TrialDraw(index, tick, cfg.spec.draw(rng, noise_seed))


def trial_spec(cfg: MonteCarloConfig, method: str | None = None) -> TrialSpec:
    """The stop trial every draw disturbs (``method`` default: the first of ``cfg.methods``)."""
    return _spec(cfg.robot, cfg.n_steps, cfg.map_path, method or cfg.methods[0], cfg.controller)


@functools.lru_cache(maxsize=32)
def _spec(
    robot: str | None, n_steps: int, map_path: str | None, method: str, controller: Any = None
) -> TrialSpec:
    from hrpstop.control.walking_config import WalkingConfig
    from hrpstop.runs.spec import TrialSpec

    controller = WalkingConfig() if controller is None else controller
    return TrialSpec(
        robot=robot, n_steps=n_steps, method=method, map_path=map_path, controller=controller
    )


def acts_after_command(d: Disturbance) -> bool:
    """Whether the disturbance leaves the walk before the command nominal (push only)."""
    return not d.changes_model and d.ft_noise == 0.0 and d.ft_delay == 0.0
