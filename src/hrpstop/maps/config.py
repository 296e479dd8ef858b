"""Parameters of a criteria map: walk, controller, permissible errors, grid, stop ending.

A :class:`MapConfig` is frozen and validated; it round-trips through TOML (read
with :mod:`tomllib`, written by the small writer below) and JSON, so every map
file and experiment records exactly what built it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hrpstop.constants import CONTROL_DT, PAPER_SINGLE_SUPPORT, PAPER_STEP_LENGTH
from hrpstop.errors import ConfigError, check_finite, check_positive
from hrpstop.maps.toml_writer import dumps_toml
from hrpstop.pattern.ending import StopEnding
from hrpstop.pattern.gait import WalkParams
from hrpstop.pattern.preview import PreviewParams

__all__ = [
    "PAPER_VL",
    "PREVIOUS_VL_RATIO",
    "GridSpec",
    "MapConfig",
    "config_from_dict",
    "dumps_toml",
    "gait_map_config",
]

_TICK_TOL = 1e-9  # [s] a duration counts as a whole number of ticks within this
PAPER_VL = 0.05  # [m] the paper's permissible ZMP error V_L (HRP-2's sole)
# [1] the previous method's V_L (Fig. 4: 0.10 m) over the 3-D map's (0.05 m) on HRP-2
PREVIOUS_VL_RATIO = 2.0


def ticks_of(name: str, duration: float, dt: float) -> int:
    """``duration / dt`` as an int, or :class:`ConfigError` if it is not a whole number of ticks."""
    n = round(duration / dt)
    if abs(n * dt - duration) > _TICK_TOL:
        raise ConfigError(
            f"{name}={duration!r} s is not a whole number of control ticks of dt={dt!r} s; "
            f"valid: a multiple of dt (e.g. {n * dt:.6g} s)"
        )
    return n


@dataclass(frozen=True)
class GridSpec:
    """The map grid (paper Sec. III-A: 501 x 321 x 161 cells at full resolution).

    T_s1 runs from t_c to t_c + ``ts1_span`` for every t_c, so the grid is
    rectangular in (t_c, T_s1 - t_c).
    """

    s1_min: float = -0.2  # [m] shortest modified step length
    s1_max: float = 0.3  # [m] longest modified step length
    s1_step: float = 0.001  # [m]
    tc_min: float = 0.0  # [s] phase clock of the earliest stop command (single-support start)
    tc_max: float = 0.8  # [s] latest stop command (single-support end)
    tc_step: float = CONTROL_DT  # [s]
    ts1_span: float = 1.6  # [s] T_s1 - t_c ranges over [0, ts1_span] (the preview time)
    ts1_step: float = CONTROL_DT  # [s]
    ts1_2d: float = 0.8  # [s] fixed landing time of the 2-D map (the original one)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            check_finite(f.name, getattr(self, f.name))
        for name in ("s1_step", "tc_step", "ts1_step"):
            check_positive(name, getattr(self, name))
        if self.s1_max < self.s1_min:
            raise ConfigError(f"s1_max={self.s1_max} < s1_min={self.s1_min}: the s1 grid is empty")
        if self.tc_max < self.tc_min:
            raise ConfigError(f"tc_max={self.tc_max} < tc_min={self.tc_min}: the t_c grid is empty")
        if self.tc_min < 0:
            raise ConfigError(f"tc_min={self.tc_min} must be >= 0 (in single support)")
        if self.ts1_span < 0:
            raise ConfigError(f"ts1_span={self.ts1_span} must be >= 0")
        for name in ("s1", "tc", "ts1"):
            lo, hi, step = self._range(name)
            if step > (hi - lo) and hi > lo:
                raise ConfigError(f"{name}_step={step} is larger than the {name} range {hi - lo}")
        if self.n_cells > 10**9:
            raise ConfigError(f"the grid has {self.n_cells} cells; at most 1e9 are supported")

    def _range(self, name: str) -> tuple[float, float, float]:
        if name == "s1":
            return self.s1_min, self.s1_max, self.s1_step
        if name == "tc":
            return self.tc_min, self.tc_max, self.tc_step
        return 0.0, self.ts1_span, self.ts1_step

    @staticmethod
    def _count(lo: float, hi: float, step: float) -> int:
        return math.floor((hi - lo) / step + 1e-9) + 1

    @property
    def n_s1(self) -> int:
        """Number of s1 values."""
        return self._count(self.s1_min, self.s1_max, self.s1_step)

    @property
    def n_tc(self) -> int:
        """Number of t_c values."""
        return self._count(self.tc_min, self.tc_max, self.tc_step)

    @property
    def n_ts1(self) -> int:
        """Number of T_s1 values per t_c."""
        return self._count(0.0, self.ts1_span, self.ts1_step)

    def s1_values(self) -> np.ndarray:
        """The s1 grid [m], (n_s1,), rounded to 1e-12 m so that 0.088 prints as 0.088."""
        return np.round(self.s1_min + np.arange(self.n_s1) * self.s1_step, 12)

    @property
    def n_cells(self) -> int:
        """Cells of the 3-D x map."""
        return self.n_s1 * self.n_tc * self.n_ts1


@dataclass(frozen=True)
class MapConfig:
    """Everything a criteria map depends on.

    The walk's ``n_steps`` is not used: the map walks as many steps as it takes
    for the pattern to become periodic (``periodic_tol``) and stops the next one.
    """

    controller: PreviewParams = field(default_factory=PreviewParams)
    walk: WalkParams = field(default_factory=WalkParams)
    grid: GridSpec = field(default_factory=GridSpec)
    vl_x: float = PAPER_VL  # [m] permissible ZMP error, travel direction (3-D map, Fig. 6)
    vl_y: float = PAPER_VL  # [m] permissible ZMP error, transverse direction (Fig. 7)
    vl_2d: float = PREVIOUS_VL_RATIO * PAPER_VL  # [m] the previous method's 2-D map (Fig. 4)
    ending: StopEnding = field(default_factory=StopEnding)  # what follows the modified step
    settle_time: float = 3.0  # [s] simulated after the stop reference reaches rest
    periodic_tol: float = 1e-6  # [m] liftoff state vs the previous cycle's, for "steady"

    def __post_init__(self) -> None:
        if not isinstance(self.controller, PreviewParams):
            raise ConfigError(f"controller must be PreviewParams, got {type(self.controller)}")
        if not isinstance(self.walk, WalkParams):
            raise ConfigError(f"walk must be WalkParams, got {type(self.walk)}")
        if not isinstance(self.grid, GridSpec):
            raise ConfigError(f"grid must be GridSpec, got {type(self.grid)}")
        if not isinstance(self.ending, StopEnding):
            # e.g. "direct", in this map's gait
            object.__setattr__(self, "ending", StopEnding.of(self.ending, self.walk))
        for name in ("vl_x", "vl_y", "vl_2d"):
            check_positive(name, getattr(self, name))
        check_positive("periodic_tol", self.periodic_tol)
        check_finite("settle_time", self.settle_time)
        if self.settle_time < 0:
            raise ConfigError(f"settle_time={self.settle_time} must be >= 0")
        dt = self.controller.dt
        g, w = self.grid, self.walk
        if g.tc_max > w.single_support + _TICK_TOL:
            raise ConfigError(
                f"grid.tc_max={g.tc_max} s is after the end of single support "
                f"(walk.single_support={w.single_support} s); commands come in single support"
            )
        if g.ts1_2d < g.tc_max - _TICK_TOL:
            raise ConfigError(
                f"grid.ts1_2d={g.ts1_2d} s is before grid.tc_max={g.tc_max} s; the 2-D map's "
                "landing must not come before the command"
            )
        for name, value in (
            ("grid.tc_min", g.tc_min),
            ("grid.tc_step", g.tc_step),
            ("grid.ts1_step", g.ts1_step),
            ("grid.ts1_span", g.ts1_span),
            ("grid.ts1_2d", g.ts1_2d),
            ("walk.single_support", w.single_support),
            ("walk.double_support", w.double_support),
            ("walk.initial_rest + walk.start_transfer", w.initial_rest + w.start_transfer),
            ("ending.double_support", self.ending.double_support),
            ("ending.closing_single_support", self.ending.closing_single_support),
            ("settle_time", self.settle_time),
        ):
            ticks_of(name, value, dt)

    # ---- derived tick counts ---------------------------------------------------------------
    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.controller.dt

    @property
    def tc_ticks(self) -> list[int]:
        """Command ticks after liftoff, one per t_c of the grid."""
        g = self.grid
        first = ticks_of("grid.tc_min", g.tc_min, self.dt)
        step = ticks_of("grid.tc_step", g.tc_step, self.dt)
        return [first + i * step for i in range(g.n_tc)]

    @property
    def lead_ticks(self) -> list[int]:
        """Landing ticks after the command (T_s1 - t_c in ticks), one per T_s1 of the grid."""
        step = ticks_of("grid.ts1_step", self.grid.ts1_step, self.dt)
        return [j * step for j in range(self.grid.n_ts1)]

    @property
    def stop_ticks(self) -> int:
        """Ticks from the modified landing to the stop reference at rest."""
        return ticks_of("ending duration", self.ending.duration, self.dt)

    @property
    def horizon_ticks(self) -> int:
        """Ticks simulated after the command: latest landing, stop sequence, settling."""
        settle = ticks_of("settle_time", self.settle_time, self.dt)
        return self.lead_ticks[-1] + self.stop_ticks + settle

    # ---- serialisation ---------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict (sections ``controller``, ``walk``, ``grid``; scalars at the top)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            out[f.name] = dataclasses.asdict(value) if dataclasses.is_dataclass(value) else value
        return out

    def to_json(self) -> str:
        """JSON text of :meth:`to_dict`."""
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)

    def to_toml(self) -> str:
        """TOML text of :meth:`to_dict`."""
        return dumps_toml(self.to_dict())

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> MapConfig:
        """Inverse of :meth:`to_dict`; missing keys take their defaults."""
        return config_from_dict(data)

    @classmethod
    def from_json(cls, text: str) -> MapConfig:
        """Parse JSON text."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise ConfigError(f"map config is not valid JSON: {error}") from error
        return config_from_dict(data)

    @classmethod
    def from_toml(cls, text: str) -> MapConfig:
        """Parse TOML text."""
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as error:
            raise ConfigError(f"map config is not valid TOML: {error}") from error
        return config_from_dict(data)

    @classmethod
    def load(cls, path: str | Path) -> MapConfig:
        """Read a ``.toml`` or ``.json`` file."""
        p = Path(path)
        try:
            text = p.read_text()
        except OSError as error:
            raise ConfigError(f"cannot read map config {p}: {error}") from error
        return cls.from_json(text) if p.suffix.lower() == ".json" else cls.from_toml(text)


def gait_map_config(
    controller: PreviewParams,
    walk: WalkParams,
    *,
    vl: float = PAPER_VL,
    tc_max: float | None = None,
    ending: StopEnding | str | None = None,
    base: MapConfig | None = None,
    vl_2d: float | None = None,
) -> MapConfig:
    """The map of a gait: ``base`` (default :class:`MapConfig`) for this controller and walk.

    The one place map parameters are assembled from a controller and a walk
    (:meth:`hrpstop.runs.spec.TrialSpec.map_config` gives it a robot's figures).

    Args:
        controller: The preview parameters (z_c [m], dt [s], ...).
        walk: The gait; ``n_steps`` is not used by a map.
        vl: Permissible ZMP error V_L, x and y [m].
        tc_max: Latest command time of the t_c grid [s] (None: the end of
            ``walk``'s single support). The 2-D map's landing ``ts1_2d`` is the
            original landing, the end of single support.
        ending: The stop ending (None: ``base``'s, or without a base the ``close``
            ending in ``walk``'s timings, :meth:`StopEnding.for_walk`; a kind name
            also takes ``walk``'s timings).
        base: Grid ranges and steps, ``vl_2d``, settling and ``periodic_tol``;
            its controller, walk, V_L, ``tc_max`` and ``ts1_2d`` are replaced.
            None: :class:`MapConfig`'s, with the s1 range scaled by the walk's step
            length over the paper's 0.2 m and the T_s1 span by its single support
            over the paper's 0.8 s (the paper's values for the paper's gait).
        vl_2d: The previous method's V_L (the 2-D map of Fig. 4) [m]. None:
            ``base``'s if a base is given, else :data:`PREVIOUS_VL_RATIO` x ``vl``.
            The paper gives the previous method twice the 3-D map's V_L on
            HRP-2 (0.10 m vs 0.05 m); keeping that ratio for a sole of another
            size keeps the two methods' comparison the paper's. At the paper's
            V_L it is the default 0.10 m, so a map of V_L 0.05 m (kairo's) is
            unchanged by the rule.

    Raises:
        ConfigError: An invalid combination (e.g. ``tc_max`` after the single support).
    """
    given = base
    base = MapConfig() if base is None else base
    scaled = {}
    if given is None:
        # The paper's s1 range and T_s1 span are HRP-2's (0.2 m steps, 0.8 s single
        # support): another gait gets them in its own step lengths and single supports.
        # For the paper's gait (kairo, TALOS) both factors are exactly 1.
        step_scale = walk.step_length / PAPER_STEP_LENGTH
        time_scale = walk.single_support / PAPER_SINGLE_SUPPORT
        g = base.grid
        scaled = {
            "s1_min": g.s1_min * step_scale,
            "s1_max": g.s1_max * step_scale,
            "ts1_span": g.ts1_span * time_scale,
        }
    grid = dataclasses.replace(
        base.grid,
        tc_max=walk.single_support if tc_max is None else tc_max,
        ts1_2d=walk.single_support,
        **scaled,
    )
    return dataclasses.replace(
        base,
        controller=controller,
        walk=walk,
        grid=grid,
        vl_x=vl,
        vl_y=vl,
        vl_2d=(PREVIOUS_VL_RATIO * vl if given is None else given.vl_2d)
        if vl_2d is None
        else vl_2d,
        ending=base.ending if ending is None and given is not None else StopEnding.of(ending, walk),
    )


_SECTIONS = {
    "controller": PreviewParams,
    "walk": WalkParams,
    "grid": GridSpec,
    "ending": StopEnding,
}
# Map files written before the ending was one value kept it in three top-level keys.
_FLAT_ENDING = {
    "ending": "kind",
    "stop_double_support": "double_support",
    "closing_single_support": "closing_single_support",
}


def _coerce(kind: type, name: str, data: Any, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise ConfigError(f"[{name}] must be a table, got {type(data).__name__}")
    known = {f.name: f for f in dataclasses.fields(kind) if f.name not in skip}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(f"unknown key(s) {unknown} in [{name}]; valid: {sorted(known)}")
    values = {}
    for key, value in data.items():
        default = known[key].default
        # TOML and JSON write 1.0 as 1; keep float fields float.
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        values[key] = value
    return values


def _build(kind: type, name: str, data: Any) -> Any:
    try:
        return kind(**_coerce(kind, name, data))
    except TypeError as error:
        raise ConfigError(f"bad [{name}] section: {error}") from error


def config_from_dict(data: dict[str, Any]) -> MapConfig:
    """Build a :class:`MapConfig` from a nested dict, refusing unknown keys."""
    if not isinstance(data, dict):
        raise ConfigError(f"a map config must be a table, got {type(data).__name__}")
    top = dict(data)
    if not isinstance(top.get("ending", {}), dict) or any(
        k in top for k in ("stop_double_support", "closing_single_support")
    ):
        top["ending"] = {new: top.pop(old) for old, new in _FLAT_ENDING.items() if old in top}
    kwargs: dict[str, Any] = {}
    for name, kind in _SECTIONS.items():
        if name in top:
            kwargs[name] = _build(kind, name, top.pop(name))
    kwargs.update(_coerce(MapConfig, "map config", top, skip=tuple(_SECTIONS)))
    return MapConfig(**kwargs)
