"""What a map validation runs: its parameters and the (t_c, T_s1, s1) cells they give."""

from __future__ import annotations

import functools
import hashlib
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hrpstop.constants import PAPER_REPLAN_TIME
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.errors import ConfigError
from hrpstop.runs.spec import TrialSpec

__all__ = ["FORMAT", "Cell", "ValidationConfig", "map_cells"]

FORMAT = "hrpstop-map-validation/1"
FULL_TC_STEP = 0.02  # [s] command-time spacing of the full validation
FULL_OFFSETS = tuple(round(0.01 * k, 3) for k in range(-4, 5))  # [m] -40 .. +40 mm, 9 values
QUICK_TC = 5  # command times of --quick
QUICK_TS1 = 2  # landing times per command time of --quick
QUICK_OFFSETS = (-0.04, -0.02, 0.0, 0.02, 0.04)  # [m]
MIN_LEAD = PAPER_REPLAN_TIME  # [s] earliest landing after the command a cell asks for (a
# sooner one would be the stop controller's landing-soon rule, not the cell's step)


@dataclass(frozen=True)
class Cell:
    """One forced stop: command phase, landing, step length, and which boundary it probes.

    Attributes:
        index: Position in the validation's cell list (the resume key).
        tc: Command time on the step's phase clock [s] (a control tick).
        ts1: Landing time on the same clock [s] (a map grid value).
        s1: Step length from the support foot [m].
        boundary: ``"lo"`` (the backward, shortest-step boundary) or ``"hi"``.
        offset: s1 minus that boundary [m] (negative: below it).
        lo: The map's lower boundary at (t_c, T_s1) [m].
        hi: The map's upper boundary [m].
    """

    index: int
    tc: float
    ts1: float
    s1: float
    boundary: str
    offset: float
    lo: float
    hi: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "cell": self.index, "tc": self.tc, "ts1": self.ts1, "s1": self.s1,
            "boundary": self.boundary, "offset": self.offset, "lo": self.lo, "hi": self.hi,
        }  # fmt: skip


@dataclass(frozen=True)
class ValidationConfig:
    """What a validation runs (every field fixes the results).

    Attributes:
        robot: Robot name or robot ``.toml`` path (made absolute); None: the default.
        map_path: Criteria map to validate (default: the robot's map from the cache).
        vl: V_L [m] of the map to validate when no ``map_path`` (None: the robot's).
        n_steps: Full-length steps of the walk.
        step: The step in whose single support the commands come.
        tc_step: Spacing of the command times [s] (a multiple of the control period).
        tc_values: Explicit command times [s] instead (``--quick``: 5 across single support).
        n_ts1: Landing times per command time, evenly across the y-admissible range
            (those at least :data:`MIN_LEAD` after the command).
        offsets: Step lengths relative to each boundary [m].
        controller: The walking controller's configuration.
    """

    robot: str | None = None
    map_path: str | None = None
    vl: float | None = None
    n_steps: int = 8
    step: int = 4
    tc_step: float = FULL_TC_STEP
    tc_values: tuple[float, ...] | None = None
    n_ts1: int = 6
    offsets: tuple[float, ...] = FULL_OFFSETS
    controller: WalkingConfig = field(default_factory=WalkingConfig)

    def __post_init__(self) -> None:
        from hrpstop.robots.registry import robot_reference

        object.__setattr__(self, "robot", robot_reference(self.robot))
        if self.map_path is not None and self.vl is not None:
            raise ConfigError("give either a map file or a V_L to build one, not both")
        if self.vl is not None and not (math.isfinite(self.vl) and self.vl > 0):
            raise ConfigError(f"vl={self.vl!r}; valid: a V_L > 0 [m]")
        if not isinstance(self.n_ts1, int) or self.n_ts1 < 1:
            raise ConfigError(f"n_ts1={self.n_ts1!r}; valid: an integer >= 1")
        if not self.offsets or not all(math.isfinite(o) for o in self.offsets):
            raise ConfigError(f"offsets={self.offsets!r}; valid: finite step-length offsets [m]")
        if not 0 <= self.step < self.n_steps:
            raise ConfigError(f"step={self.step}; valid: 0..{self.n_steps - 1}")
        dt = self.controller.control_dt
        ticks = self.tc_step / dt
        if self.tc_values is None and not (self.tc_step > 0 and abs(ticks - round(ticks)) < 1e-6):
            raise ConfigError(
                f"tc_step={self.tc_step!r} s; valid: a positive multiple of the control period "
                f"{dt:g} s"
            )
        ss = self.spec().walk.single_support
        for tc in self.tc_values or ():
            if not 0.0 <= tc < ss:
                raise ConfigError(f"tc={tc!r} s; valid: 0 <= t_c < {ss:g} s (single support)")

    @classmethod
    def quick(cls, **kw: Any) -> ValidationConfig:
        """The ``--quick`` validation: 5 command times, 2 landing times, 5 offsets each."""
        probe = cls(**kw)
        ss, dt = probe.spec().walk.single_support, probe.controller.control_dt
        tcs = np.linspace(0.0, ss, QUICK_TC + 1)[:-1] + 0.5 * ss / QUICK_TC
        tc_values = tuple(float(round(t / dt) * dt) for t in tcs)
        kw = dict(kw, tc_values=tc_values, n_ts1=QUICK_TS1, offsets=QUICK_OFFSETS)
        return cls(**kw)

    def spec(self, s1: float = 0.0, ts1: float = 1.0) -> TrialSpec:
        """A forced stop's trial (s1 [m], T_s1 [s]), without a trigger (the worker commands)."""
        return TrialSpec(
            robot=self.robot, n_steps=self.n_steps, method="forced", s1_request=s1,
            ts1_request=ts1, map_path=self.map_path, controller=self.controller,
        )  # fmt: skip

    def map_config(self) -> Any:
        """The map validated when no file is given (the robot's, at :attr:`vl`)."""
        return self.spec().map_config(vl=self.vl)

    def command_times(self) -> tuple[float, ...]:
        """The command phases [s]."""
        if self.tc_values is not None:
            return tuple(self.tc_values)
        ss, dt = self.spec().walk.single_support, self.controller.control_dt
        k = round(self.tc_step / dt)
        return tuple(float(i * dt) for i in range(0, math.ceil(ss / dt - 1e-9), k))

    def params(self) -> dict[str, Any]:
        """Everything the results depend on, JSON-ready (with the map's fingerprint)."""
        from hrpstop import __version__
        from hrpstop.provenance import source_digest
        from hrpstop.robots.loading import robot_digest

        robot = self.spec().robot_description
        return {
            "format": FORMAT,
            "hrpstop": __version__,
            "source": source_digest(),  # the package's source (hrpstop.provenance)
            "robot": robot.name,
            "robot_digest": robot_digest(robot),
            "map": _map_fingerprint(self),
            "n_steps": self.n_steps,
            "step": self.step,
            "tc": list(self.command_times()),
            "n_ts1": self.n_ts1,
            "offsets": list(self.offsets),
            "controller": repr(self.controller),
        }

    def key(self) -> str:
        """16 hex digits of the SHA-256 of :meth:`params`."""
        return _key(self)

    def load_map(self) -> Any:
        """The criteria map validated (its file, else the cache)."""
        return self.spec().stop_method().map


@functools.lru_cache(maxsize=8)
def _key(cfg: ValidationConfig) -> str:
    return hashlib.sha256(json.dumps(cfg.params(), sort_keys=True).encode()).hexdigest()[:16]


def _map_fingerprint(cfg: ValidationConfig) -> str:
    if cfg.map_path is not None:
        from pathlib import Path

        data = Path(cfg.map_path).read_bytes()
        return "file:" + hashlib.sha256(data).hexdigest()[:16]
    from hrpstop.stopping.mapcache import config_key

    return "config:" + config_key(cfg.map_config())


def map_cells(cfg: ValidationConfig, cmap: Any) -> list[Cell]:
    """The forced stops of ``cfg`` on ``cmap``: each boundary of each (t_c, T_s1), each offset.

    For every command time, ``n_ts1`` landing times evenly across the y-admissible
    range at least :data:`MIN_LEAD` after the command (grid values); at each, the
    admissible s1 interval [lo, hi] and s1 = boundary + offset for both boundaries.
    A boundary where the interval is clipped by the map's s1 grid is not a
    criterion boundary and is skipped.
    """
    cells: list[Cell] = []
    s_first, s_last = float(cmap.s1[0]), float(cmap.s1[-1])
    for tc in cfg.command_times():
        adm = cmap.admissible_set(tc)
        ok = [j for j in np.flatnonzero(adm.y_ok) if adm.ts1[j] - adm.tc >= MIN_LEAD - 1e-9]
        ok = [j for j in ok if adm.s1_interval(int(j)) is not None]
        if not ok:
            continue
        picks = sorted({ok[round(p)] for p in np.linspace(0, len(ok) - 1, cfg.n_ts1)})
        for j in picks:
            lo, hi = adm.s1_interval(int(j))
            ts1 = float(round(adm.ts1[j], 9))
            for name, b, clipped in (("lo", lo, lo <= s_first), ("hi", hi, hi >= s_last)):
                if clipped:
                    continue
                for off in cfg.offsets:
                    s1 = b + off  # exactly the boundary at offset 0
                    cells.append(Cell(len(cells), float(tc), ts1, s1, name, off, lo, hi))
    return cells
