r"""Centroidal momentum with Pinocchio: :math:`h_G = A_G(q)\,v = (P, L)` about the CoM.

:math:`A_G` (Orin and Goswami's centroidal momentum matrix, ``pin.computeCentroidalMap``)
maps the generalized velocity (Pinocchio's free-flyer layout: base twist in the
base frame, then the joint rates) to the total linear momentum :math:`P = M\dot c`
[kg m/s] and the angular momentum :math:`L` about the CoM [N m s], both in the
world frame.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = ["centroidal_angular_momentum", "centroidal_momentum"]


def centroidal_momentum(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """The centroidal momentum (P, L) (6,) [kg m/s, N m s] about the CoM, world-aligned."""
    h = pin.computeCentroidalMomentum(model, data, np.asarray(q, float), np.asarray(v, float))
    return np.concatenate([h.linear, h.angular])


def centroidal_angular_momentum(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """The angular momentum L (3,) [N m s] about the CoM, in the world frame.

    Args:
        model: The Pinocchio model (free-flyer root).
        data: Its data (overwritten).
        q: Configuration (nq,), base quaternion xyzw.
        v: Velocity (nv,), base twist in the base frame (map MuJoCo's qvel with
            :meth:`hrpstop.robots.mapping.JointMapping.qvel_to_v`).
    """
    h = pin.computeCentroidalMomentum(model, data, np.asarray(q, float), np.asarray(v, float))
    return h.angular.copy()
