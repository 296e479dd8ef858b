r"""Response tables: the exact linear pieces every map cell is assembled from.

From the command tick k_c on, the closed loop of eq. (1) is linear in its
initial condition and in the reference, and every axis is the same system. In
the support-foot frame (x forward, y left, origin on the support foot) the stop
reference of :meth:`~hrpstop.pattern.gait.FootstepPlan.with_stop` is

.. math::

    p^{ref}(t) = [s_1, l]\,\rho(t - T_{land}) + \mathbf v_2\,\rho(t - T_{land} - T_{ds} - T_{ss})

(ending ``"close"``; ``"direct"`` has only the first ramp, halved), where ρ is
the unit ramp of one double support and l the lateral offset. Hence the ZMP
error at tick k_c + m is

.. math::

    e_m = \Phi_m z + s_1 g R_m(L) + c_1 R_m(L) + c_2 R_m(L + \Delta),

with z the controller state at the command relative to the support foot,
Φ the free response, R(L) the zero-state response to the ramp whose landing
tick leads the command by L ticks. R(L) is a sum of reference *step*
responses S(l) (one per tick of the ramp). From zero state a step at lead
l <= N is seen by the preview at the command tick, so S(l) depends on l; a step
at l > N is first seen l - N ticks later and is exactly S(N) delayed. One table
of N + 1 step responses therefore gives every cell, for any t_c and T_s1.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from hrpstop.errors import ConfigError
from hrpstop.pattern.ending import StopEnding
from hrpstop.pattern.gait import FootstepPlan, WalkParams, straight_walk
from hrpstop.pattern.preview import PreviewGains, PreviewParams, simulate_batch

__all__ = [
    "ResponseTable",
    "SteadyWalk",
    "StopGeometry",
    "relative_state",
    "response_table",
    "steady_walk",
]


@dataclass(frozen=True, eq=False)
class ResponseTable:
    """Zero-state and free error responses over ``horizon`` ticks after the command.

    Attributes:
        params: Controller parameters.
        horizon: Ticks M simulated after the command (responses have M + 1 samples).
        free: Error response to the relative state z = [x, x_prev, u_prev] (7,) per
            axis, (M + 1, 7): e_m = free[m] @ z with reference constant at 0.
        step: Error response to a unit reference step at lead l = 0..N, (N + 1, M + 1)
            (the reference is 1 from tick k_c + l on, 0 before).
    """

    params: PreviewParams
    horizon: int
    free: np.ndarray
    step: np.ndarray

    @property
    def n_preview(self) -> int:
        """Preview length N [ticks]."""
        return self.step.shape[0] - 1

    def step_at(self, leads: np.ndarray) -> np.ndarray:
        """Step responses at any leads >= 0 (delayed copies of lead N beyond N), (len, M + 1)."""
        leads = np.asarray(leads, dtype=int)
        n, m1 = self.n_preview, self.horizon + 1
        out = np.zeros((leads.size, m1))
        near = leads <= n
        out[near] = self.step[leads[near]]
        for row in np.flatnonzero(~near):
            delay = int(leads[row]) - n
            if delay < m1:
                out[row, delay:] = self.step[n, : m1 - delay]
        return out

    def ramp(self, leads: np.ndarray, offset: float, duration: float) -> np.ndarray:
        """Zero-state error response to a unit ramp, one row per landing lead, (len, M + 1).

        The ramp rises from 0 to 1 between ``offset`` and ``offset + duration`` [s]
        after the landing tick, which is ``leads`` ticks after the command; it is
        sampled at the ticks, as the plan's reference is.
        """
        dt = self.params.dt
        last = math.ceil((offset + duration) / dt - 1e-9) + 1
        q = np.arange(last + 1)
        shape = np.clip((q * dt - offset) / duration, 0.0, 1.0)
        incr = np.diff(shape)  # incr[i] = rho(q=i+1) - rho(q=i): a step at q = i + 1
        leads = np.asarray(leads, dtype=int)
        out = np.zeros((leads.size, self.horizon + 1))
        for i in np.flatnonzero(incr):
            out += incr[i] * self.step_at(leads + i + 1)
        return out


@lru_cache(maxsize=8)
def response_table(params: PreviewParams, horizon: int) -> ResponseTable:
    """Build (once per parameters and horizon) the free and step response tables."""
    if horizon < 1:
        raise ConfigError(f"horizon={horizon} ticks must be >= 1")
    gains = PreviewGains.from_params(params)
    n = gains.f.size
    length = horizon + n + 1
    # Free response: seven unit relative states with a zero reference.
    basis = np.eye(7)
    free = simulate_batch(
        gains,
        np.zeros((7, length)),
        horizon,
        initial_state=basis[:, :3],
        initial_prev_state=basis[:, 3:6],
        initial_jerk=basis[:, 6],
    )["error"].T  # (M + 1, 7)
    refs = (np.arange(length)[None, :] >= np.arange(n + 1)[:, None]).astype(float)
    zero = np.zeros((n + 1, 3))
    step = simulate_batch(
        gains, refs, horizon, initial_state=zero, initial_prev_state=zero, initial_jerk=zero[:, 0]
    )["error"]
    for arr in (free, step):
        arr.setflags(write=False)
    return ResponseTable(params=params, horizon=horizon, free=free, step=step)


def relative_state(
    state: np.ndarray, prev_state: np.ndarray, jerk: np.ndarray, origin_xy: np.ndarray, yaw: float
) -> np.ndarray:
    """Controller state in a foot frame: z (7, 2) = [x(3), x_prev(3), u_prev] per axis (fwd, left).

    Args:
        state: Cart state (3, 2) in world, rows [x, ẋ, ẍ].
        prev_state: State one tick earlier, (3, 2).
        jerk: Last jerk u_{k-1}, (2,).
        origin_xy: Frame origin in world (2,) [m].
        yaw: Frame heading [rad].
    """
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, s], [-s, c]])  # world -> foot frame
    x = np.array(state, dtype=float)
    xp = np.array(prev_state, dtype=float)
    x[0] -= origin_xy
    xp[0] -= origin_xy
    z = np.concatenate([x, xp, np.asarray(jerk, dtype=float)[None, :]], axis=0)  # (7, 2)
    return z @ rot.T


@dataclass(frozen=True)
class StopGeometry:
    """The stop reference in the support-foot frame, per unit ramp (see module docstring).

    e_fwd = a_fwd + (s1·g + c1_fwd) R(L) + c2_fwd R(L + Δ);
    e_lat = a_lat + c1_lat R(L) + c2_lat R(L + Δ).
    """

    g: float  # [1] forward ZMP move per metre of s1
    c1_fwd: float  # [m] first ramp, forward part not scaled by s1
    c1_lat: float  # [m] first ramp, lateral
    c2_fwd: float  # [m] second ramp (closing), forward
    c2_lat: float  # [m] second ramp, lateral
    second_offset: float  # [s] start of the second ramp after landing (nan: none)
    double_support: float  # [s] ramp duration

    @classmethod
    def of(
        cls,
        plan: FootstepPlan,
        step_index: int,
        ending: StopEnding,
    ) -> StopGeometry:
        """The geometry of ``plan.with_stop(step_index, s1, ts1, ending)`` for any s1 and T_s1."""
        double_support = ending.double_support
        support = plan.support_pose(step_index)
        step = plan.steps[step_index]
        _, lateral = support.relative(step.target)
        if ending.kind == "direct":
            return cls(0.5, 0.0, 0.5 * lateral, 0.0, 0.0, math.nan, double_support)
        psi = step.target.yaw - support.yaw
        # closing move: from the new foot to the feet midpoint, R(psi) [0, -l/2]
        c2f = 0.5 * lateral * math.sin(psi)
        c2l = -0.5 * lateral * math.cos(psi)
        return cls(
            1.0,
            0.0,
            lateral,
            c2f,
            c2l,
            double_support + ending.closing_single_support,
            double_support,
        )


@dataclass(frozen=True, eq=False)
class SteadyWalk:
    """The steady straight walk the maps are built on.

    Attributes:
        walk: The walk (``n_steps`` as actually walked).
        plan: Its footstep plan.
        command_step: The step whose single support receives the command.
        periodic_error: Max |z_j - z_{j-1}| of the relative controller state at
            the liftoffs of ``command_step`` and the step before it [m, m/s, ...].
        liftoff_tick: Liftoff tick of ``command_step``.
        states: Relative states z at every grid command tick, (n_tc, 7, 2).
    """

    walk: WalkParams
    plan: FootstepPlan
    command_step: int
    periodic_error: float
    liftoff_tick: int
    states: np.ndarray


def _liftoff_states(
    gains: PreviewGains, plan: FootstepPlan, end_tick: int
) -> tuple[np.ndarray, np.ndarray]:
    dt = gains.params.dt
    n = gains.f.size
    refs = plan.zmp_reference().sample_ticks(0, end_tick + n + 1, dt).T  # (2, T)
    sim = simulate_batch(gains, refs, end_tick)
    return sim["state"], sim["jerk"]  # (2, T + 1, 3), (2, T)


def _z_at(plan: FootstepPlan, j: int, k: int, states: np.ndarray, jerks: np.ndarray) -> np.ndarray:
    support = plan.support_pose(j)
    z = relative_state(states[:, k].T, states[:, k - 1].T, jerks[:, k - 1], support.xy, support.yaw)
    if plan.steps[j].foot == "left":  # right support: mirror so cycles compare
        z = z * np.array([1.0, -1.0])
    return z


def steady_walk(
    params: PreviewParams,
    walk: WalkParams,
    tc_ticks: list[int],
    tol: float,
    max_steps: int = 60,
) -> SteadyWalk:
    """Walk until the pattern is periodic, then record the states at the command ticks.

    The command step is the first j >= 2 whose relative state at liftoff (support
    frame, y mirrored for a right support) differs from step j - 1's by < ``tol``;
    the walk then continues long enough for the preview at the latest command to
    see only full-length steps.
    """
    gains = PreviewGains.from_params(params)
    dt = params.dt
    probe = straight_walk(dataclasses.replace(walk, n_steps=max_steps))
    last_lift = round(probe.steps[max_steps - 1].liftoff_time / dt)
    states, jerks = _liftoff_states(gains, probe, last_lift + 1)
    prev = None
    command = None
    error = math.inf
    for j in range(1, max_steps):
        k = round(probe.steps[j].liftoff_time / dt)
        z = _z_at(probe, j, k, states, jerks)
        if prev is not None:
            error = float(np.max(np.abs(z - prev)))
            if error < tol:
                command = j
                break
        prev = z
    if command is None:
        raise ConfigError(
            f"the walk did not become periodic to periodic_tol={tol} within {max_steps} steps "
            f"(last difference {error:.3g}); raise periodic_tol or check the walk"
        )
    extra = math.ceil((max(tc_ticks) * dt + params.preview_time) / walk.cycle) + 1
    used = dataclasses.replace(walk, n_steps=command + extra)
    plan = straight_walk(used)
    lift = round(plan.steps[command].liftoff_time / dt)
    states, jerks = _liftoff_states(gains, plan, lift + max(tc_ticks) + 1)
    zs = np.stack([_unmirror_z(plan, command, lift + t, states, jerks) for t in tc_ticks])
    zs.setflags(write=False)
    return SteadyWalk(used, plan, command, error, lift, zs)


def _unmirror_z(
    plan: FootstepPlan, j: int, k: int, states: np.ndarray, jerks: np.ndarray
) -> np.ndarray:
    support = plan.support_pose(j)
    return relative_state(
        states[:, k].T, states[:, k - 1].T, jerks[:, k - 1], support.xy, support.yaw
    )
