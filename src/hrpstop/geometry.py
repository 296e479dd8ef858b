"""Plane geometry on plain (x, y) floats: convex hulls, margins, nearest points [m].

These run every control tick on a handful of points (the corners of two soles),
where a NumPy call costs more than its arithmetic, so they work on tuples.
"""

from __future__ import annotations

import math

__all__ = ["convex_hull_vertices", "nearest_point_in_polygon", "polygon_margin"]


def convex_hull_vertices(points: list[list[float]]) -> list[tuple[float, float]]:
    """Convex hull of plain (x, y) pairs, counter-clockwise, no repeated vertex [m].

    Andrew's monotone chain; :func:`hrpstop.sim.sensing.convex_hull` is its array form.
    """
    pts = sorted(set(map(tuple, points)))
    if len(pts) < 3:
        return pts
    lower = _hull_chain(pts)
    upper = _hull_chain(pts[::-1])
    return lower[:-1] + upper[:-1]


def _hull_chain(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """One chain of Andrew's algorithm: keeps only left turns along ``seq``."""
    out: list[tuple[float, float]] = []
    for p in seq:
        px, py = p
        while len(out) >= 2:
            (ax, ay), (bx, by) = out[-2], out[-1]
            if (bx - ax) * (py - ay) - (by - ay) * (px - ax) > 1e-15:
                break
            out.pop()
        out.append(p)
    return out


def polygon_margin(x: float, y: float, vertices: list[list[float]]) -> float:
    """Signed distance of (x, y) to a convex CCW polygon given as (x, y) pairs [m].

    Positive inside (the distance to the nearest edge line), minus the Euclidean
    distance to the polygon outside, -inf for an empty polygon: the arithmetic of
    :func:`hrpstop.sim.sensing.signed_distance_to_polygon`, in the same order.
    """
    if not vertices:
        return -math.inf
    inside = True
    inward_min = math.inf
    dist_min = math.inf
    for (ax, ay), (bx, by) in zip(vertices, vertices[1:] + vertices[:1], strict=True):
        ex, ey = bx - ax, by - ay
        length = math.sqrt(ex * ex + ey * ey)
        if not length > 0:
            length = 1.0
        rx, ry = x - ax, y - ay
        inward = (ex * ry - ey * rx) / length
        inside = inside and inward >= 0
        if inward < inward_min:  # min(inward_min, inward)
            inward_min = inward
        t = (rx * ex + ry * ey) / (length * length)
        if t < 0.0:  # min(max(t, 0.0), 1.0)
            t = 0.0
        elif t > 1.0:
            t = 1.0
        dx, dy = x - (ax + t * ex), y - (ay + t * ey)
        dist = math.sqrt(dx * dx + dy * dy)
        if dist < dist_min:  # min(dist_min, dist)
            dist_min = dist
    return inward_min if inside else -dist_min


def nearest_point_in_polygon(
    x: float, y: float, vertices: list[tuple[float, float]]
) -> tuple[float, float]:
    """The point of a convex counter-clockwise polygon nearest to (x, y) [m].

    (x, y) itself when it is inside or on the boundary; otherwise the nearest
    point of the boundary. An empty polygon gives (x, y).
    """
    if not vertices:
        return x, y
    edges = list(zip(vertices, vertices[1:] + vertices[:1], strict=True))
    if all((bx - ax) * (y - ay) - (by - ay) * (x - ax) >= 0 for (ax, ay), (bx, by) in edges):
        return x, y  # left of every counter-clockwise edge: inside
    best, best_dist = (x, y), math.inf
    for (ax, ay), (bx, by) in edges:
        ex, ey = bx - ax, by - ay
        length2 = ex * ex + ey * ey
        t = ((x - ax) * ex + (y - ay) * ey) / length2 if length2 > 0 else 0.0
        t = min(max(t, 0.0), 1.0)
        px, py = ax + t * ex, ay + t * ey
        dist = (x - px) ** 2 + (y - py) ** 2
        if dist < best_dist:
            best, best_dist = (px, py), dist
    return best
