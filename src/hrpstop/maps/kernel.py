"""The exact per-cell criteria, vectorised over landing leads.

For one command (one relative state) and every candidate landing lead L, the
forward error is affine in s1, ``e_fwd(L) = base(L) + s1 · b(L)``, so the set of
s1 with ``max_m |e_fwd| <= V_L`` is the intersection of one interval per tick:
an exact ``[lo, hi]`` or empty. The lateral error does not depend on s1; its
maxima decide the T_s1 criterion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hrpstop.maps.responses import ResponseTable, StopGeometry

__all__ = ["LeadResponses", "interval_of", "lead_responses"]


@dataclass(frozen=True, eq=False)
class LeadResponses:
    """Ramp responses of one geometry for a set of leads (rows) over the horizon (columns).

    Attributes:
        leads: Landing ticks after the command, (n_L,).
        b: Forward error per metre of s1, (n_L, M + 1).
        fwd: Forward error not scaled by s1 (zero on a straight walk), (n_L, M + 1) or None.
        lat: Lateral error of the stop reference, (n_L, M + 1).
    """

    leads: np.ndarray
    b: np.ndarray
    fwd: np.ndarray | None
    lat: np.ndarray

    def inverse(self, vl: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(1/b, V_L/|b|, b == 0), with 1/b := 0 and V_L/|b| := inf where b == 0."""
        zero = self.b == 0.0
        with np.errstate(divide="ignore"):
            inv = np.where(zero, 0.0, 1.0 / np.where(zero, 1.0, self.b))
            vinv = np.where(zero, np.inf, vl * np.abs(inv))
        return inv, vinv, zero


def lead_responses(
    table: ResponseTable, geometry: StopGeometry, leads: np.ndarray
) -> LeadResponses:
    """Assemble the per-lead responses of ``geometry`` from the step table."""
    leads = np.asarray(leads, dtype=int)
    r1 = table.ramp(leads, 0.0, geometry.double_support)
    if math.isnan(geometry.second_offset):
        r2 = None
    else:
        r2 = table.ramp(leads, geometry.second_offset, geometry.double_support)
    lat = geometry.c1_lat * r1
    fwd = geometry.c1_fwd * r1 if geometry.c1_fwd != 0.0 else None
    if r2 is not None:
        lat = lat + geometry.c2_lat * r2
        if geometry.c2_fwd != 0.0:
            fwd = geometry.c2_fwd * r2 if fwd is None else fwd + geometry.c2_fwd * r2
    return LeadResponses(leads=leads, b=geometry.g * r1, fwd=fwd, lat=lat)


def interval_of(
    base: np.ndarray, inv: np.ndarray, vinv: np.ndarray, zero: np.ndarray, vl: float
) -> tuple[np.ndarray, np.ndarray]:
    """Exact admissible s1 interval per row: ``|base + s1 b| <= vl`` at every tick.

    Args:
        base: Error at s1 = 0, (n_L, M + 1) or (M + 1,).
        inv: 1/b from :meth:`LeadResponses.inverse` for ``vl``, (n_L, M + 1).
        vinv: V_L/|b| from the same call, (n_L, M + 1).
        zero: Where b == 0, (n_L, M + 1).
        vl: Permissible error [m].

    Returns:
        (lo, hi), each (n_L,) [m]; NaN where the set is empty.
    """
    t = base * inv  # base / b
    lo = np.max(-vinv - t, axis=-1)
    hi = np.min(vinv - t, axis=-1)
    # Ticks the step length cannot influence must hold on their own.
    stuck = np.any(zero & (np.abs(base) > vl), axis=-1)
    empty = stuck | (lo > hi)
    return np.where(empty, np.nan, lo), np.where(empty, np.nan, hi)
