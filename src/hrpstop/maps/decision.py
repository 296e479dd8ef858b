"""The stop decision of Fig. 11, common to the precomputed map and the online criteria.

An :class:`AdmissibleSet` lists, for one command, every candidate landing time
with its exact admissible s1 interval (x criterion) and its lateral error (y
criterion). :func:`choose` applies the paper's flow: T_s1 = max(T_s1) of the y
criterion before t_f, min(T_s1) from t_f on; s1 = the shortest admissible step
at that T_s1; and the admissible s1 nearest a requested foothold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

__all__ = ["AdmissibleSet", "StopDecision", "choose", "nearest_on_grid", "shortest_on_grid"]

Source = Literal["map3d", "online"]


def shortest_on_grid(lo: float, hi: float, grid: np.ndarray) -> float:
    """Smallest grid value in [lo, hi] [m], NaN if none (exact: compares the grid's floats)."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return math.nan
    i = int(np.searchsorted(grid, lo, side="left"))
    if i >= grid.size or grid[i] > hi:
        return math.nan
    return float(grid[i])


def nearest_on_grid(value: float, lo: float, hi: float, grid: np.ndarray) -> float:
    """The grid value in [lo, hi] nearest ``value`` [m], NaN if the interval holds none."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return math.nan
    i0 = int(np.searchsorted(grid, lo, side="left"))
    i1 = int(np.searchsorted(grid, hi, side="right")) - 1
    if i1 < i0:
        return math.nan
    i = int(np.clip(np.searchsorted(grid, value), i0, i1))
    cands = [j for j in (i - 1, i) if i0 <= j <= i1]
    return float(grid[min(cands, key=lambda j: abs(grid[j] - value))])


@dataclass(frozen=True, eq=False)
class AdmissibleSet:
    """Every candidate (T_s1, s1) of one stop command.

    Attributes:
        tc: Command time on the phase clock [s].
        ts1: Candidate landing times on the phase clock [s], (n,).
        x_lo: Exact lower s1 boundary of the x criterion [m], (n,); NaN: empty.
        x_hi: Exact upper boundary [m], (n,); NaN: empty.
        y_vmax: max |lateral error| [m], (n,).
        y_ok: T_s1 admissible by the y criterion (and a valid step), (n,).
        s1_grid: The step lengths a decision may take [m], (n_s1,).
        source: ``"map3d"`` or ``"online"``.
    """

    tc: float
    ts1: np.ndarray
    x_lo: np.ndarray
    x_hi: np.ndarray
    y_vmax: np.ndarray
    y_ok: np.ndarray
    s1_grid: np.ndarray
    source: Source

    @property
    def ts1_range_y(self) -> tuple[float, float] | None:
        """(min, max) of the y-admissible T_s1 [s], or None."""
        rows = np.flatnonzero(self.y_ok)
        if rows.size == 0:
            return None
        return float(self.ts1[rows[0]]), float(self.ts1[rows[-1]])

    def index_of(self, ts1: float) -> int:
        """Index of the candidate nearest ``ts1`` [s]."""
        return int(np.argmin(np.abs(self.ts1 - ts1)))

    def s1_interval(self, j: int) -> tuple[float, float] | None:
        """Admissible s1 at candidate ``j`` (x and y), clipped to the s1 grid's span, or None."""
        lo, hi = float(self.x_lo[j]), float(self.x_hi[j])
        if not self.y_ok[j] or not (math.isfinite(lo) and math.isfinite(hi)):
            return None
        lo, hi = max(lo, float(self.s1_grid[0])), min(hi, float(self.s1_grid[-1]))
        if math.isnan(shortest_on_grid(lo, hi, self.s1_grid)):
            return None
        return lo, hi

    def shortest(self, j: int) -> float:
        """Shortest admissible grid s1 at candidate ``j`` [m], NaN if none."""
        iv = self.s1_interval(j)
        return math.nan if iv is None else shortest_on_grid(iv[0], iv[1], self.s1_grid)


@dataclass(frozen=True)
class StopDecision:
    """The chosen stop and the criteria it came from (seconds on the phase clock, metres).

    Attributes:
        tc: Command time [s].
        s1: Chosen step length from the support foot [m] (None: no admissible stop).
        ts1: Chosen landing time [s] (None: no admissible stop).
        t_f: Limit time used by the rule [s] (None: the better of max/min(T_s1) was taken).
        ts1_range_y: (min, max) T_s1 of the y criterion [s], or None.
        s1_interval: Admissible [lo, hi] s1 at ``ts1`` [m], or None.
        admissible: Whether (s1, ts1) is an admissible stop.
        s1_nearest: Admissible grid s1 nearest the requested foothold [m], if one was asked.
        rule: ``"max_ts1"``, ``"min_ts1"``, ``"given_ts1"``, ``"fallback"`` or ``"none"``.
        source: ``"map3d"`` or ``"online"``.
    """

    tc: float
    s1: float | None
    ts1: float | None
    t_f: float | None
    ts1_range_y: tuple[float, float] | None
    s1_interval: tuple[float, float] | None
    admissible: bool
    s1_nearest: float | None = None
    rule: str = "none"
    source: Source = "map3d"

    def to_dict(self) -> dict[str, object]:
        """Plain JSON-ready dict (``min_step`` = {s1, ts1} as in ``hrpstop map query``)."""
        return {
            "tc": self.tc,
            "t_f": self.t_f,
            "ts1_range_y": None if self.ts1_range_y is None else list(self.ts1_range_y),
            "min_step": {"s1": self.s1, "ts1": self.ts1},
            "s1_interval": None if self.s1_interval is None else list(self.s1_interval),
            "admissible": self.admissible,
            "s1_nearest": self.s1_nearest,
            "rule": self.rule,
            "source": self.source,
        }


def choose(
    adm: AdmissibleSet,
    t_f: float | None,
    s1_request: float | None = None,
    ts1: float | None = None,
) -> StopDecision:
    """Apply the Fig. 11 flow to an admissible set.

    Args:
        adm: The admissible set of the command.
        t_f: Limit time [s]; None takes whichever of max/min(T_s1) gives the shorter step.
        s1_request: A wished foothold [m]; the nearest admissible s1 is returned too.
        ts1: Force this landing time [s] instead of the rule's.

    Returns:
        The decision. If the rule's T_s1 has no admissible s1, the y-admissible T_s1
        with the shortest admissible step is taken (``rule="fallback"``).
    """
    rng = adm.ts1_range_y
    if ts1 is not None:
        j = adm.index_of(ts1)
        rule = "given_ts1"
    elif rng is None:
        return StopDecision(adm.tc, None, None, t_f, None, None, False, None, "none", adm.source)
    else:
        j_min, j_max = adm.index_of(rng[0]), adm.index_of(rng[1])
        if t_f is None:
            a, b = adm.shortest(j_max), adm.shortest(j_min)
            use_min = np.nan_to_num(b, nan=np.inf) < np.nan_to_num(a, nan=np.inf)
        else:
            use_min = adm.tc >= t_f - 1e-9
        j, rule = (j_min, "min_ts1") if use_min else (j_max, "max_ts1")
        if math.isnan(adm.shortest(j)):
            short = np.array([adm.shortest(k) for k in np.flatnonzero(adm.y_ok)])
            if np.all(np.isnan(short)):
                return StopDecision(
                    adm.tc, None, None, t_f, rng, None, False, None, "none", adm.source
                )
            j = int(np.flatnonzero(adm.y_ok)[int(np.nanargmin(short))])
            rule = "fallback"
    iv = adm.s1_interval(j)
    s1 = adm.shortest(j)
    nearest = None
    if s1_request is not None and iv is not None:
        nearest = nearest_on_grid(s1_request, iv[0], iv[1], adm.s1_grid)
    ok = iv is not None and not math.isnan(s1)
    return StopDecision(
        tc=adm.tc,
        s1=s1 if ok else None,
        ts1=float(adm.ts1[j]),
        t_f=t_f,
        ts1_range_y=rng,
        s1_interval=iv,
        admissible=ok,
        s1_nearest=nearest,
        rule=rule,
        source=adm.source,
    )
