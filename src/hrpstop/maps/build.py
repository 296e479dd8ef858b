"""Building criteria maps exactly, at full resolution, from the response tables.

The 3-D x map stores, for every (t_c, T_s1), the exact admissible interval of
s1 at ``vl_x``; any s1 grid cell is admissible iff it lies in it, so the
paper's 161 x 321 x 501 grid is represented without loss (and without a
single per-cell simulation). The y criterion stores the maximal lateral errors
towards the left and the right of the support foot per (t_c, T_s1).

Landing at liftoff (T_s1 = 0, only possible for t_c = 0) is not a step: those
cells are marked invalid and are never admissible.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hrpstop.errors import MapError
from hrpstop.maps.config import MapConfig, ticks_of
from hrpstop.maps.kernel import LeadResponses, interval_of, lead_responses
from hrpstop.maps.responses import (
    ResponseTable,
    SteadyWalk,
    StopGeometry,
    response_table,
    steady_walk,
)

__all__ = ["CriteriaMap", "MapBuilder", "build_map"]

Progress = Callable[[int, int], None]  # (done, total)


@dataclass(frozen=True, eq=False)
class CriteriaMap:
    """A built map: the grids, the exact x intervals, the y maxima and the 2-D maps.

    Attributes:
        config: Parameters that built it.
        tc: Command times on the phase clock [s], (n_tc,).
        ts1_offset: T_s1 - t_c [s], (n_ts1,).
        s1: Step-length grid [m], (n_s1,).
        x_lo: Lower (backward) boundary of admissible s1 at vl_x [m], (n_tc, n_ts1); NaN: none.
        x_hi: Upper (forward) boundary [m], (n_tc, n_ts1); NaN: none.
        y_vmax_left: max lateral error to the left of the stop reference [m], (n_tc, n_ts1).
        y_vmax_right: max lateral error to the right [m], (n_tc, n_ts1).
        valid: Cells that are a step at all (T_s1 > 0), (n_tc, n_ts1).
        lo_2d: Previous method (T_s1 = ts1_2d, V_L = vl_2d): lower s1 boundary [m], (n_tc,).
        hi_2d: Its upper boundary [m], (n_tc,).
        lo_const: Constant timing (T_s1 = ts1_2d) at vl_x: lower boundary [m], (n_tc,).
        hi_const: Its upper boundary [m], (n_tc,).
        info: Facts about the build (command step, periodicity, timing).
    """

    config: MapConfig
    tc: np.ndarray
    ts1_offset: np.ndarray
    s1: np.ndarray
    x_lo: np.ndarray
    x_hi: np.ndarray
    y_vmax_left: np.ndarray
    y_vmax_right: np.ndarray
    valid: np.ndarray
    lo_2d: np.ndarray
    hi_2d: np.ndarray
    lo_const: np.ndarray
    hi_const: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    ARRAYS = (
        "tc",
        "ts1_offset",
        "s1",
        "x_lo",
        "x_hi",
        "y_vmax_left",
        "y_vmax_right",
        "valid",
        "lo_2d",
        "hi_2d",
        "lo_const",
        "hi_const",
    )

    # ---- criteria --------------------------------------------------------------------------
    @property
    def y_vmax(self) -> np.ndarray:
        """Max |lateral error| [m], (n_tc, n_ts1)."""
        return np.maximum(self.y_vmax_left, self.y_vmax_right)

    @property
    def y_mask(self) -> np.ndarray:
        """T_s1 admissible by the y criterion, (n_tc, n_ts1)."""
        return self.valid & (self.y_vmax <= self.config.vl_y)

    def ts1_grid(self, i_tc: int) -> np.ndarray:
        """T_s1 values [s] of row ``i_tc``, (n_ts1,)."""
        return self.tc[i_tc] + self.ts1_offset

    def tc_index(self, tc: float) -> int:
        """Index of the grid t_c nearest ``tc`` [s]; MapError outside the grid."""
        g = self.config.grid
        half = 0.5 * g.tc_step + 1e-9
        if not np.isfinite(tc) or tc < self.tc[0] - half or tc > self.tc[-1] + half:
            raise MapError(
                f"t_c={tc!r} s is outside the map; valid: {self.tc[0]:.6g}..{self.tc[-1]:.6g} s"
            )
        return int(np.argmin(np.abs(self.tc - tc)))

    def ts1_index(self, i_tc: int, ts1: float) -> int:
        """Index of the grid T_s1 nearest ``ts1`` in row ``i_tc``; MapError outside."""
        grid = self.ts1_grid(i_tc)
        half = 0.5 * self.config.grid.ts1_step + 1e-9
        if not np.isfinite(ts1) or ts1 < grid[0] - half or ts1 > grid[-1] + half:
            raise MapError(
                f"T_s1={ts1!r} s is outside the map at t_c={self.tc[i_tc]:.6g} s; valid: "
                f"{grid[0]:.6g}..{grid[-1]:.6g} s"
            )
        return int(np.argmin(np.abs(grid - ts1)))

    def x_mask(self, i_tc: int) -> np.ndarray:
        """Admissible (T_s1, s1) grid cells of row ``i_tc`` by the x criterion, (n_ts1, n_s1)."""
        lo, hi = self.x_lo[i_tc][:, None], self.x_hi[i_tc][:, None]
        with np.errstate(invalid="ignore"):
            return (self.s1[None, :] >= lo) & (self.s1[None, :] <= hi)

    def admissible_set(self, tc: float):
        """The map's admissible set at the grid command time nearest ``tc``."""
        from hrpstop.maps.decision import AdmissibleSet

        i = self.tc_index(tc)
        y_ok = self.y_mask[i]
        return AdmissibleSet(
            tc=float(self.tc[i]),
            ts1=self.ts1_grid(i),
            x_lo=self.x_lo[i],
            x_hi=self.x_hi[i],
            y_vmax=self.y_vmax[i],
            y_ok=y_ok,
            s1_grid=self.s1,
            source="map3d",
        )

    @property
    def min_step(self) -> dict[str, np.ndarray]:
        """The Fig. 8 curves per t_c (NaN where undefined).

        Keys: ``ts1_min``/``ts1_max`` (the y criterion's range [s]), ``s1_at_ts1_max``
        and ``s1_at_ts1_min`` (shortest admissible grid s1 there [m]), ``s1_best``
        (shortest over all y-admissible T_s1 [m]), ``s1_const`` (constant timing [m]).
        """
        from hrpstop.maps.decision import shortest_on_grid

        n = self.tc.size
        out = {k: np.full(n, np.nan) for k in ("ts1_min", "ts1_max", "s1_at_ts1_max")}
        out.update({k: np.full(n, np.nan) for k in ("s1_at_ts1_min", "s1_best", "s1_const")})
        mask = self.y_mask
        for i in range(n):
            out["s1_const"][i] = shortest_on_grid(self.lo_const[i], self.hi_const[i], self.s1)
            rows = np.flatnonzero(mask[i])
            if rows.size == 0:
                continue
            grid = self.ts1_grid(i)
            jmin, jmax = rows[0], rows[-1]
            out["ts1_min"][i], out["ts1_max"][i] = grid[jmin], grid[jmax]
            out["s1_at_ts1_min"][i] = shortest_on_grid(
                self.x_lo[i, jmin], self.x_hi[i, jmin], self.s1
            )
            out["s1_at_ts1_max"][i] = shortest_on_grid(
                self.x_lo[i, jmax], self.x_hi[i, jmax], self.s1
            )
            best = [shortest_on_grid(self.x_lo[i, j], self.x_hi[i, j], self.s1) for j in rows]
            best_arr = np.array(best)
            if np.any(np.isfinite(best_arr)):
                out["s1_best"][i] = np.nanmin(best_arr)
        return out

    @property
    def t_f(self) -> float | None:
        """Limit time t_f [s]: the first t_c at which min(T_s1) gives a shorter step than max(T_s1).

        Before it the shortest step uses max(T_s1) of the y criterion, after it
        min(T_s1) (paper Sec. III-B). None if min(T_s1) never wins.
        """
        if "t_f" in self.info:
            value = self.info["t_f"]
            return None if value is None else float(value)
        return _limit_time(self.tc, self.min_step)


def _limit_time(tc: np.ndarray, curves: dict[str, np.ndarray]) -> float | None:
    a = np.nan_to_num(curves["s1_at_ts1_max"], nan=np.inf)
    b = np.nan_to_num(curves["s1_at_ts1_min"], nan=np.inf)
    wins = np.flatnonzero(b < a)
    return float(tc[wins[0]]) if wins.size else None


class MapBuilder:
    """Holds the steady walk and the response tables for one :class:`MapConfig`.

    It builds the whole map (:meth:`build`) and evaluates any single cell
    exactly (:meth:`cell`), for checks against the brute force.
    """

    def __init__(self, config: MapConfig) -> None:
        self.config = config
        self.walk: SteadyWalk = steady_walk(
            config.controller, config.walk, config.tc_ticks, config.periodic_tol
        )
        self.table: ResponseTable = response_table(config.controller, config.horizon_ticks)
        self.geometry = StopGeometry.of(
            self.walk.plan,
            self.walk.command_step,
            config.ending,
        )
        self.leads = np.array(config.lead_ticks)
        self.responses: LeadResponses = lead_responses(self.table, self.geometry, self.leads)

    # ---- one cell ----------------------------------------------------------------------------
    def errors(self, tc: float, ts1: float, s1: float) -> np.ndarray:
        """Support-frame ZMP error (fwd, lat) from the command to rest [m], (M + 1, 2)."""
        dt = self.config.dt
        k_tc = ticks_of("tc", tc, dt)
        lead = ticks_of("ts1 - tc", ts1 - tc, dt)
        if k_tc not in self.config.tc_ticks:
            raise MapError(f"t_c={tc} s is not on the map grid")
        i = self.config.tc_ticks.index(k_tc)
        a = self.table.free @ self.walk.states[i]  # (M + 1, 2)
        one = lead_responses(self.table, self.geometry, np.array([lead]))
        fwd = a[:, 0] + s1 * one.b[0] + (0.0 if one.fwd is None else one.fwd[0])
        lat = a[:, 1] + one.lat[0]
        return np.stack([fwd, lat], axis=1)

    def cell(self, tc: float, ts1: float, s1: float) -> tuple[float, float]:
        """(V_max in x, V_max in y) [m] of one cell, from the tables."""
        e = self.errors(tc, ts1, s1)
        return float(np.max(np.abs(e[:, 0]))), float(np.max(np.abs(e[:, 1])))

    # ---- the map -------------------------------------------------------------------------------
    def build(self, progress: Progress | None = None) -> CriteriaMap:
        """Build every criterion of the map."""
        t0 = time.perf_counter()
        cfg, grid = self.config, self.config.grid
        dt = cfg.dt
        r = self.responses
        n_tc, n_ts1 = grid.n_tc, grid.n_ts1
        inv, vinv, zero = r.inverse(cfg.vl_x)
        x_lo = np.empty((n_tc, n_ts1))
        x_hi = np.empty((n_tc, n_ts1))
        y_left = np.empty((n_tc, n_ts1))
        y_right = np.empty((n_tc, n_ts1))
        tc_ticks = np.array(cfg.tc_ticks)
        tc = tc_ticks * dt
        valid = (tc_ticks[:, None] + self.leads[None, :]) > 0
        k2d = ticks_of("grid.ts1_2d", grid.ts1_2d, dt)
        lead_2d = k2d - tc_ticks  # (n_tc,), >= 0 (checked by MapConfig)
        r2d = lead_responses(self.table, self.geometry, lead_2d)
        lo_2d, hi_2d = np.empty(n_tc), np.empty(n_tc)
        lo_c, hi_c = np.empty(n_tc), np.empty(n_tc)
        free = self.table.free
        for i in range(n_tc):
            a = free @ self.walk.states[i]  # (M + 1, 2)
            base = a[:, 0] if r.fwd is None else a[:, 0] + r.fwd
            x_lo[i], x_hi[i] = interval_of(base, inv, vinv, zero, cfg.vl_x)
            lat = a[:, 1] + r.lat
            y_left[i] = np.max(lat, axis=1)
            y_right[i] = -np.min(lat, axis=1)
            one = LeadResponses(r2d.leads[i : i + 1], r2d.b[i : i + 1], None, r2d.lat[i : i + 1])
            base2 = a[:, 0] if r2d.fwd is None else a[:, 0] + r2d.fwd[i]
            for vl, lo_out, hi_out in ((cfg.vl_2d, lo_2d, hi_2d), (cfg.vl_x, lo_c, hi_c)):
                lo, hi = interval_of(base2, *one.inverse(vl), vl)
                lo_out[i], hi_out[i] = lo[0], hi[0]
            if progress is not None:
                progress(i + 1, n_tc)
        x_lo[~valid] = np.nan
        x_hi[~valid] = np.nan
        s1 = grid.s1_values()
        support = self.walk.plan.steps[self.walk.command_step].foot
        cmap = CriteriaMap(
            config=cfg,
            tc=tc,
            ts1_offset=self.leads * dt,
            s1=s1,
            x_lo=x_lo,
            x_hi=x_hi,
            y_vmax_left=y_left,
            y_vmax_right=y_right,
            valid=valid,
            lo_2d=lo_2d,
            hi_2d=hi_2d,
            lo_const=lo_c,
            hi_const=hi_c,
            info={
                "command_step": self.walk.command_step,
                "support_foot": "left" if support == "right" else "right",
                "steps_walked": self.walk.walk.n_steps,
                "periodic_error": self.walk.periodic_error,
                "horizon_ticks": cfg.horizon_ticks,
            },
        )
        cmap.info["t_f"] = _limit_time(cmap.tc, cmap.min_step)
        cmap.info["build_s"] = time.perf_counter() - t0
        return cmap


def build_map(config: MapConfig | None = None, progress: Progress | None = None) -> CriteriaMap:
    """Build the criteria map of ``config`` (default: the paper's setup)."""
    config = MapConfig() if config is None else config
    return MapBuilder(config).build(progress)
