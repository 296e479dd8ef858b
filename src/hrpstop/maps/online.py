"""Online criteria: the admissible stops computed from the live controller state.

The precomputed map assumes the steady walk. :class:`OnlineCriteria` evaluates
the same exact criteria for whatever the robot is actually doing: the
controller's state at the command tick and the actually planned support foot
and step (another step length or width, a turn, a walk already modified). It
reuses the response tables, so a call costs one small matrix product for the
free response and a few vectorised passes over (candidates x horizon). The
state is the pattern generator's unless a :class:`~hrpstop.maps.cart_state.CartState`
is given (e.g. one built from the robot's estimated CoM and measured ZMP, the
method ``online-estimated``).

:func:`decide_stop` is the one entry point a stop controller calls, with either
a :class:`~hrpstop.maps.build.CriteriaMap` (``map3d``) or an
:class:`OnlineCriteria` (``online``).
"""

from __future__ import annotations

import math

import numpy as np

from hrpstop.errors import MapError, PlanError
from hrpstop.maps.build import CriteriaMap
from hrpstop.maps.cart_state import CartState
from hrpstop.maps.config import MapConfig
from hrpstop.maps.decision import AdmissibleSet, StopDecision, choose
from hrpstop.maps.kernel import LeadResponses, lead_responses
from hrpstop.maps.responses import StopGeometry, relative_state, response_table
from hrpstop.pattern.gait import FootstepPlan
from hrpstop.pattern.generator import PatternGenerator

__all__ = ["OnlineCriteria", "command_phase", "decide_stop"]


def command_phase(generator: PatternGenerator, plan: FootstepPlan, step_index: int) -> float:
    """Phase-clock time t_c [s] of the generator's current tick in step ``step_index``.

    Raises:
        PlanError: If the generator is not in that step's single support.
    """
    if not 0 <= step_index < len(plan.steps):
        raise PlanError(f"step index {step_index} is outside 0..{len(plan.steps) - 1}")
    step = plan.steps[step_index]
    t = generator.time
    if not step.liftoff_time - 1e-9 <= t < step.landing_time + 1e-9:
        raise PlanError(
            f"the stop command at t={t:.6g} s is not in the single support of step {step_index} "
            f"({step.liftoff_time:.6g}..{step.landing_time:.6g} s)"
        )
    tc = t - step.liftoff_time
    ticks = tc / generator.dt
    if abs(ticks - round(ticks)) < 1e-6:  # liftoff on the tick grid: exact tick multiple
        tc = round(ticks) * generator.dt
    return tc


_BLOCK = 64  # candidate rows evaluated together
_TAIL_SHARE = 0.05  # responses are cut once they stay below this share of V_L


class _Prepared:
    """Lead responses of one geometry with their inverses for V_L (reused across calls).

    Rows (landing leads) are grouped in blocks; block ``i`` is evaluated in full
    over its first ``cut[i]`` ticks only. The tail after the cut is covered by
    precomputed bounds on ``|b|`` and ``|lat|``; a call checks, with the bound on
    its own free response, that the tail cannot change the result, and evaluates
    the tail too where it could. Results are therefore exact, only faster.
    """

    def __init__(self, resp: LeadResponses, vl: float, vl_y: float, s1_span: float) -> None:
        self.resp = resp
        self.inv, self.vinv, zero = resp.inverse(vl)
        self.neg_vinv = -self.vinv
        self.zero = zero
        n_rows, m1 = resp.b.shape
        self.blocks: list[tuple[slice, int, float, int, float, bool]] = []
        # b == 0 happens on a few early ticks only: keep those columns per block.
        self.zero_cols: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        for start in range(0, n_rows, _BLOCK):
            sl = slice(start, min(start + _BLOCK, n_rows))
            # Cut each block where its responses have decayed to a small share of
            # V_L; the per-call check below decides whether the tail can matter.
            if resp.fwd is None:
                cut_x, tail_b = _cut(np.abs(resp.b[sl]).max(axis=0), _TAIL_SHARE * vl / s1_span)
            else:  # no separate bound on a forward part that does not scale with s1
                cut_x, tail_b = m1, 0.0
            cut_y, tail_lat = _cut(np.abs(resp.lat[sl]).max(axis=0), _TAIL_SHARE * vl_y)
            tail_zero = bool(zero[sl, cut_x:].any())
            self.blocks.append((sl, cut_x, tail_b, cut_y, tail_lat, tail_zero))
            cols = np.flatnonzero(zero[sl].any(axis=0))
            self.zero_cols.append((cols, zero[sl][:, cols], cols[cols < cut_x]))


def _cut(envelope: np.ndarray, threshold: float) -> tuple[int, float]:
    """First tick after which ``envelope`` stays <= ``threshold``, and its max after it."""
    tail = _suffix_max_abs(envelope)  # (len + 1,)
    cut = max(1, int(np.argmax(tail <= threshold)))  # keep a tick: reductions need one
    return cut, float(tail[cut])


def _suffix_max_abs(v: np.ndarray) -> np.ndarray:
    """out[m] = max |v[m:]|, with out[len] = 0, (len + 1,)."""
    out = np.zeros(v.size + 1)
    out[:-1] = np.maximum.accumulate(np.abs(v)[::-1])[::-1]
    return out


class OnlineCriteria:
    """Exact criteria from the controller state at the command tick.

    Args:
        config: Criteria parameters (V_L, grid of T_s1 - t_c and s1, ending, horizon).
            Its walk is not used: the geometry comes from the actual plan.
    """

    def __init__(self, config: MapConfig | None = None) -> None:
        self.config = MapConfig() if config is None else config
        self.table = response_table(self.config.controller, self.config.horizon_ticks)
        self.leads = np.array(self.config.lead_ticks)
        self.s1_grid = self.config.grid.s1_values()
        self._cache: dict[StopGeometry, _Prepared] = {}

    def _prepared(self, geometry: StopGeometry) -> _Prepared:
        prep = self._cache.get(geometry)
        if prep is None:
            if len(self._cache) > 64:
                self._cache.clear()
            resp = lead_responses(self.table, geometry, self.leads)
            prep = self._cache[geometry] = _Prepared(
                resp, self.config.vl_x, self.config.vl_y, float(np.abs(self.s1_grid).max())
            )
        return prep

    def admissible_set(
        self,
        generator: PatternGenerator,
        plan: FootstepPlan,
        step_index: int,
        full: bool = False,
        cart: CartState | None = None,
    ) -> AdmissibleSet:
        """Every candidate landing of the stop commanded now, with its exact criteria.

        Args:
            generator: The pattern generator at the command tick (its time, gains
                and, without ``cart``, its state are read).
            plan: The plan it is following (whose step ``step_index`` is in single support).
            step_index: The step to modify.
            full: Also compute the x intervals where the y criterion fails (else NaN
                there: such landings are not admissible anyway).
            cart: Start the criteria from this state instead of the generator's.

        Returns:
            The admissible set; its x intervals are clipped to the s1 grid's span
            (exact there), NaN where empty.
        """
        cfg = self.config
        if generator.gains.params != cfg.controller:
            raise MapError(
                "the online criteria were set up for other controller parameters: "
                f"{cfg.controller} vs the generator's {generator.gains.params}"
            )
        tc = command_phase(generator, plan, step_index)
        geometry = StopGeometry.of(plan, step_index, cfg.ending)
        prep = self._prepared(geometry)
        support = plan.support_pose(step_index)
        c = CartState.of_generator(generator) if cart is None else cart
        z = relative_state(c.state, c.prev_state, c.jerk, support.xy, support.yaw)
        a = self.table.free @ z  # (M + 1, 2) support-frame error with the support as reference
        r = prep.resp
        base = a[:, 0] if r.fwd is None else None
        a_lat = a[:, 1]
        n = self.leads.size
        ts1 = (generator.tick + self.leads) * generator.dt - plan.steps[step_index].liftoff_time
        valid = ts1 > 1e-9
        # y first: x intervals only matter where the y criterion holds, so (unless
        # ``full``) they are computed for blocks holding y-admissible candidates only.
        y_vmax = np.empty(n)
        tail_a_lat = _suffix_max_abs(a_lat)
        for sl, _, _, cut, tail_lat, _ in prep.blocks:
            lat = a_lat[:cut] + r.lat[sl, :cut]
            v = np.maximum(np.maximum.reduce(lat, axis=1), -np.minimum.reduce(lat, axis=1))
            redo = tail_a_lat[cut] + tail_lat > v
            if np.any(redo):
                rows = np.arange(sl.start, sl.stop)[redo]
                lat = a_lat + r.lat[rows]
                v[redo] = np.maximum(np.max(lat, axis=1), -np.min(lat, axis=1))
            y_vmax[sl] = v
        y_ok = valid & (y_vmax <= cfg.vl_y)
        lo = np.full(n, np.nan)
        hi = np.full(n, np.nan)
        stuck = np.zeros(n, dtype=bool)
        span = max(abs(self.s1_grid[0]), abs(self.s1_grid[-1]))
        tail_base = None if base is None else _suffix_max_abs(base)
        vl = cfg.vl_x
        for (sl, cut, tail_b, _, _, tail_zero), (cols, zero, head_cols) in zip(
            prep.blocks, prep.zero_cols, strict=True
        ):
            if not (full or y_ok[sl].any()):
                continue
            bsl = (a[:, 0] + r.fwd[sl]) if base is None else base
            # The tail admits every s1 of the grid span unless this bound fails.
            if base is None or tail_zero or tail_base[cut] + span * tail_b > vl:
                cut = bsl.shape[-1]
                head_cols = cols
            bh = bsl[..., :cut]
            t = bh * prep.inv[sl, :cut]
            lo[sl] = np.maximum.reduce(prep.neg_vinv[sl, :cut] - t, axis=1)
            hi[sl] = np.minimum.reduce(prep.vinv[sl, :cut] - t, axis=1)
            if head_cols.size:
                over = np.abs(bh[..., head_cols]) > vl
                stuck[sl] = np.any(zero[:, : head_cols.size] & over, axis=1)
        empty = stuck | ~valid
        lo[empty] = np.nan
        hi[empty] = np.nan
        # Exact within the s1 grid span (the tail may cut only outside it): clip.
        lo = np.maximum(lo, self.s1_grid[0])
        hi = np.minimum(hi, self.s1_grid[-1])
        bad = ~(lo <= hi)
        lo[bad] = np.nan
        hi[bad] = np.nan
        return AdmissibleSet(
            tc=tc,
            ts1=ts1,
            x_lo=lo,
            x_hi=hi,
            y_vmax=y_vmax,
            y_ok=y_ok,
            s1_grid=self.s1_grid,
            source="online",
        )


def decide_stop(
    criteria: CriteriaMap | OnlineCriteria,
    generator: PatternGenerator,
    plan: FootstepPlan,
    step_index: int,
    s1_request: float | None = None,
    ts1: float | None = None,
    t_f: float | None = math.nan,
    cart: CartState | None = None,
) -> StopDecision:
    """The stop to take now (Fig. 11), from a precomputed map or from the online criteria.

    Args:
        criteria: A :class:`CriteriaMap` (looked up at the grid t_c nearest the
            command) or an :class:`OnlineCriteria` (computed from the state).
        generator: The pattern generator at the command tick.
        plan: The plan being followed.
        step_index: The step in single support.
        s1_request: Wished foothold [m]; the nearest admissible s1 is returned too.
        ts1: Force this landing time [s] (phase clock).
        t_f: Limit time [s]. Default: the map's t_f for a map; for the online
            criteria, None, i.e. whichever of max/min(T_s1) gives the shorter step.
        cart: For the online criteria: the state to start from (default: the
            generator's).

    Raises:
        MapError: Other controller parameters than the generator's, or a ``cart``
            with a map (a map assumes the steady walk's state).
    """
    if isinstance(criteria, CriteriaMap):
        if cart is not None:
            raise MapError(
                "a criteria map assumes the steady walk's state; a cart state is for "
                "OnlineCriteria (the methods online and online-estimated)"
            )
        if generator.gains.params != criteria.config.controller:
            raise MapError(
                "the map was built for other controller parameters than the generator's: "
                f"{criteria.config.controller} vs {generator.gains.params}"
            )
        adm = criteria.admissible_set(command_phase(generator, plan, step_index))
        limit = criteria.t_f if t_f is not None and math.isnan(t_f) else t_f
    else:
        adm = criteria.admissible_set(generator, plan, step_index, cart=cart)
        limit = None if t_f is not None and math.isnan(t_f) else t_f
    return choose(adm, limit, s1_request=s1_request, ts1=ts1)
