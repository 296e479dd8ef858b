"""Brute-force reference: simulate one cell on the actual stop plan, as the paper did.

The robot walks the steady walk with the tick-by-tick pattern generator; at the
command tick the reference is swapped for ``plan.with_stop(...)``; the ZMP
error against the new reference is recorded over the same horizon the fast map
uses. Nothing here uses the response tables.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hrpstop.maps.config import MapConfig, ticks_of
from hrpstop.pattern.gait import FootstepPlan
from hrpstop.pattern.generator import PatternGenerator
from hrpstop.pattern.preview import PreviewGains

__all__ = ["BruteCell", "brute_force_cell"]


@dataclass(frozen=True)
class BruteCell:
    """One brute-force trial: the maximal support-frame ZMP errors from the command on."""

    v_max_x: float  # [m]
    v_max_y: float  # [m]
    admissible_x: bool
    admissible_y: bool


def brute_force_cell(
    config: MapConfig,
    plan: FootstepPlan,
    step_index: int,
    tc: float,
    ts1: float,
    s1: float,
    gains: PreviewGains | None = None,
) -> BruteCell:
    """Simulate the stop (tc, ts1, s1) of step ``step_index`` of ``plan`` tick by tick.

    Args:
        config: Criteria parameters (V_L, ending, horizon).
        plan: The walk before the command (e.g. ``MapBuilder(config).walk.plan``).
        step_index: The step in single support at the command.
        tc: Command time on that step's phase clock [s].
        ts1: Modified landing time on the phase clock [s].
        s1: Modified step length [m].
        gains: Preview gains (default: from ``config.controller``).
    """
    gains = PreviewGains.from_params(config.controller) if gains is None else gains
    dt = config.dt
    k_c = ticks_of("liftoff", plan.steps[step_index].liftoff_time, dt) + ticks_of("tc", tc, dt)
    stop = plan.with_stop(
        step_index,
        s1,
        ts1,
        ending=config.ending,
    )
    gen = PatternGenerator(gains, plan.zmp_reference())
    gen.run(k_c)
    gen.replace_reference(stop.zmp_reference())
    first = gen.controller.zmp - gen.window()[0]
    out = gen.run(config.horizon_ticks)
    err = np.concatenate([first[None], out["zmp"] - out["zmp_ref"]])  # world, (M + 1, 2)
    support = plan.support_pose(step_index)
    c, s = np.cos(support.yaw), np.sin(support.yaw)
    fwd = err @ np.array([c, s])
    lat = err @ np.array([-s, c])
    vx, vy = float(np.max(np.abs(fwd))), float(np.max(np.abs(lat)))
    return BruteCell(vx, vy, vx <= config.vl_x, vy <= config.vl_y)
