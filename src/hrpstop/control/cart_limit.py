"""The limit on the cart's ZMP: inside the planned support polygon.

The stabilizer's state feedback pulls the cart-table state toward the measured
CoM (:attr:`~hrpstop.control.stabilizer.StabilizerGains.state_feedback`). The
preview control then asks for the ZMP that brings the cart back to its
reference, and the whole-body IK makes the real CoM follow the cart. When the
measured CoM has drifted far, that ZMP can lie outside the feet: the CoM motion
then asks for a centre of pressure no contact can give, and the real one goes
to the sole's edge. :class:`CartZmpLimit` moves the cart's new ZMP to the
nearest point of the planned support polygon, ``margin`` inside its edges, by
changing the last jerk (:meth:`~hrpstop.pattern.preview.PreviewController.move_zmp`).

A ZMP inside the polygon is left alone, so a cart that never asks for the
impossible is not changed to the bit.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from hrpstop.geometry import convex_hull_vertices, nearest_point_in_polygon
from hrpstop.pattern.preview import PreviewController
from hrpstop.robots.description import SoleGeometry

__all__ = ["CartZmpLimit", "support_vertices"]


def support_vertices(
    sole: SoleGeometry, poses_xy_yaw: Iterable[tuple[float, float, float]], margin: float
) -> list[tuple[float, float]]:
    """The support polygon: the convex hull of the soles at ``poses_xy_yaw``.

    Each pose is (x [m], y [m], yaw [rad]) of a sole frame in the world; each sole
    is shrunk by ``margin`` [m] before the hull. World frame, counter-clockwise.
    """
    back, front = -sole.ankle_to_heel + margin, sole.ankle_to_toe - margin
    half = 0.5 * sole.width - margin
    corners = []
    for x, y, yaw in poses_xy_yaw:
        c, s = math.cos(yaw), math.sin(yaw)
        for u, v in ((back, -half), (front, -half), (front, half), (back, half)):
            corners.append([x + c * u - s * v, y + s * u + c * v])
    return convex_hull_vertices(corners)


class CartZmpLimit:
    """Keeps the cart's new ZMP in the support polygon of the standing soles.

    The polygon is :func:`support_vertices` of ``sole`` at the standing feet's
    poses with ``margin`` [m]. A ZMP inside one of the soles is inside the hull,
    so the hull is needed only for a ZMP outside all of them; it is kept until
    the standing poses change (it runs every tick).
    """

    def __init__(self, sole: SoleGeometry, margin: float) -> None:
        self.sole = sole
        self.margin = margin
        self._hull: tuple[tuple[tuple[float, float, float], ...], list] = ((), [])

    def apply(
        self,
        controller: PreviewController,
        zmp_in_world: np.ndarray,
        poses_xy_yaw: list[tuple[float, float, float]],
    ) -> bool:
        """Move ``controller``'s new ZMP into the polygon; True when it was moved.

        ``controller`` must hold the two axes (x, y) and have just been stepped;
        ``zmp_in_world`` is its ZMP (x, y) [m] (the pattern sample's); ``poses_xy_yaw``
        are the standing soles' (x [m], y [m], yaw [rad]).
        """
        if not poses_xy_yaw:
            return False
        zmp_x, zmp_y = float(zmp_in_world[0]), float(zmp_in_world[1])
        sole, margin = self.sole, self.margin
        back, front = -sole.ankle_to_heel + margin, sole.ankle_to_toe - margin
        half = 0.5 * sole.width - margin
        for x, y, yaw in poses_xy_yaw:
            c, s = math.cos(yaw), math.sin(yaw)
            dx, dy = zmp_x - x, zmp_y - y
            u, v = c * dx + s * dy, -s * dx + c * dy  # in the sole frame
            if back <= u <= front and -half <= v <= half:
                return False
        key = tuple(poses_xy_yaw)
        if self._hull[0] != key:
            self._hull = (key, support_vertices(sole, poses_xy_yaw, margin))
        near = nearest_point_in_polygon(zmp_x, zmp_y, self._hull[1])
        if near == (zmp_x, zmp_y):
            return False  # between the soles, inside their hull
        controller.move_zmp(np.array(near))
        return True
