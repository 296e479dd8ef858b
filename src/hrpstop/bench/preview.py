"""Benchmark of one pattern-generator tick (the real robot's servo period is 5 ms)."""

from __future__ import annotations

import time

import numpy as np


def run(quick: bool = False) -> dict[str, float]:
    """Median cost of one controller tick, per axis [µs] (both axes tick together)."""
    from hrpstop.pattern.gait import WalkParams, straight_walk
    from hrpstop.pattern.generator import PatternGenerator
    from hrpstop.pattern.preview import PreviewGains

    gains = PreviewGains.from_params()
    plan = straight_walk(WalkParams(n_steps=10))
    gen = PatternGenerator(gains, plan.zmp_reference())
    n = 500 if quick else 3000
    costs = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter_ns()
        gen.step()
        costs[i] = time.perf_counter_ns() - t0
    return {"preview_tick_us": float(np.median(costs)) / 1e3 / 2.0}
