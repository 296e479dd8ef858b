"""The limit on the cart's ZMP: inside the planned support polygon.

The stabilizer's state feedback pulls the cart-table state toward the measured
CoM (:attr:`~hrpstop.control.stabilizer.StabilizerGains.state_feedback`). The
preview control then asks for the ZMP that brings the cart back to its
reference, and the whole-body IK makes the real CoM follow the cart. When the
measured CoM has drifted far, that ZMP can lie outside the feet: the CoM motion
then asks for a centre of pressure no contact can give, and the real one goes
to the sole's edge. :func:`limit_cart_zmp` moves the cart's new ZMP to the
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

__all__ = ["limit_cart_zmp", "support_vertices"]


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


def limit_cart_zmp(controller: PreviewController, vertices: list[tuple[float, float]]) -> bool:
    """Move the cart's new ZMP into the polygon ``vertices``; True when it was moved.

    ``controller`` must hold the two axes (x, y) and have just been stepped.
    """
    if len(vertices) < 3:
        return False
    zmp_x, zmp_y = (float(v) for v in controller.zmp)
    near = nearest_point_in_polygon(zmp_x, zmp_y, vertices)
    if near == (zmp_x, zmp_y):
        return False
    controller.move_zmp(np.array(near))
    return True
