"""Benchmark of the criteria maps: exact full map vs the paper's cell-by-cell simulation."""

from __future__ import annotations

import time

import numpy as np


def run(quick: bool = False) -> dict[str, float]:
    """Map build time, one brute-force cell, its extrapolation to the grid, online criteria.

    ``brute_force_full_grid_s`` is an extrapolation: one brute-force trial (both
    axes, tick by tick on the actual stop plan) times the number of x-map cells.
    """
    from hrpstop.maps.brute import brute_force_cell
    from hrpstop.maps.build import MapBuilder
    from hrpstop.maps.config import MapConfig
    from hrpstop.maps.online import OnlineCriteria, decide_stop
    from hrpstop.maps.responses import response_table
    from hrpstop.pattern.generator import PatternGenerator
    from hrpstop.pattern.preview import PreviewGains

    cfg = MapConfig()
    response_table.cache_clear()
    t0 = time.perf_counter()
    builder = MapBuilder(cfg)
    cmap = builder.build()
    build_s = time.perf_counter() - t0
    plan, j = builder.walk.plan, builder.walk.command_step
    gains = PreviewGains.from_params(cfg.controller)
    trials = []
    for _ in range(1 if quick else 3):
        t0 = time.perf_counter()
        brute_force_cell(cfg, plan, j, 0.5, 0.69, 0.082, gains=gains)
        trials.append(time.perf_counter() - t0)
    trial = float(np.median(trials))
    full = trial * cfg.grid.n_cells
    online = OnlineCriteria(cfg)
    gen = PatternGenerator(gains, plan.zmp_reference())
    lift = round(plan.steps[j].liftoff_time / cfg.dt)
    gen.run(lift)
    costs = []
    for _ in range(cfg.grid.n_tc if not quick else 20):
        decide_stop(online, gen, plan, j)  # warm (geometry cache)
        reps = []
        for _ in range(5):
            t0 = time.perf_counter()
            decide_stop(online, gen, plan, j)
            reps.append(time.perf_counter() - t0)
        costs.append(min(reps))
        gen.run(1 if not quick else 8)
    return {
        "map_build_s": build_s,
        "map_cells": float(cfg.grid.n_cells),
        "brute_force_trial_s": trial,
        "brute_force_full_grid_s": full,
        "map_speedup": full / build_s,
        "online_criteria_ms": float(np.median(costs)) * 1e3,
        "online_criteria_max_ms": float(np.max(costs)) * 1e3,
        "map_t_f_s": float("nan") if cmap.t_f is None else cmap.t_f,
    }
