r"""Landing with the measured waist attitude taken into account.

The IK holds the waist upright in its own model, but the real robot leans over
its support foot by the servo deflections under load (a few mrad on kairo). A
swing foot carried by the leaning body is tilted and lowered with it: it lands
on an edge (heel or outer edge first) and early. :class:`LandingCompensation`
rotates the swing foot's target about the support sole by the opposite of the
measured lean, so that in the real world it lands flat and where planned:

.. math:: p' = o + R(-\delta)(p - o), \qquad R'_{foot} = R(-\delta) R_{foot}

with :math:`o` the support sole's origin and :math:`\delta` the waist's measured
roll and pitch (low-pass filtered). The correction fades in over the first part
of the swing (the foot leaves the floor flat) and, after the landing, fades out
with a time constant as the leg takes the load.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hrpstop.errors import check_positive

__all__ = ["LandingCompensation", "LandingParams"]


@dataclass(frozen=True)
class LandingParams:
    """Parameters of the swing-foot attitude compensation."""

    lean_filter: float = 0.02  # [s] low-pass time constant of the measured lean
    fade_in: float = 0.25  # [1] part of the swing over which the correction fades in
    fade_out: float = 0.1  # [s] time constant of its decay after the landing
    gain: float = 1.0  # [1] fraction of the lean compensated

    def __post_init__(self) -> None:
        for key in ("lean_filter", "fade_in", "fade_out", "gain"):
            check_positive(key, getattr(self, key))


def _rotation(rx: float, ry: float) -> np.ndarray:
    """Rotation of small-angle rotation vector (rx, ry, 0) (Rodrigues)."""
    angle = math.hypot(rx, ry)
    if angle < 1e-12:
        return np.eye(3)
    k = np.array([rx, ry, 0.0]) / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


class LandingCompensation:
    """Per-foot swing compensation of the measured waist lean.

    Args:
        dt: Control period [s].
        params: Parameters.
    """

    def __init__(self, dt: float, params: LandingParams | None = None) -> None:
        self.dt = dt
        self.params = LandingParams() if params is None else params
        self.lean = np.zeros(2)  # filtered (roll, pitch) of the waist [rad]
        self.weight = {"left": 0.0, "right": 0.0}

    def observe(self, lean: np.ndarray) -> None:
        """Low-pass the measured waist (roll, pitch) [rad]."""
        a = min(1.0, self.dt / self.params.lean_filter)
        self.lean = (1 - a) * self.lean + a * np.asarray(lean, dtype=float)

    def correct(
        self, side: str, swing_phase: float | None, pose: np.ndarray, pivot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The compensated target of one foot.

        Args:
            side: ``"left"`` or ``"right"``.
            swing_phase: Progress of the foot's swing in [0, 1]; None when it stands.
            pose: Its (x, y, z, yaw) target [m, rad].
            pivot: The support sole's origin (3,) [m].

        Returns:
            The new (x, y, z, yaw) and the (roll, pitch) to add about the sole's axes [rad].
        """
        p = self.params
        if swing_phase is not None:
            if swing_phase < 0.5 * p.fade_in and self.weight[side] > 0.5:
                self.weight[side] = 0.0  # a new swing starts from a flat foot
            s = min(1.0, swing_phase / p.fade_in)
            # max: a swing re-planned mid-air (a new segment, phase from 0) keeps its weight.
            self.weight[side] = max(self.weight[side], s * s * (3 - 2 * s))
        else:
            self.weight[side] *= math.exp(-self.dt / p.fade_out)
        w = self.weight[side]
        if w < 1e-6:
            return pose, np.zeros(2)
        r = -p.gain * w * self.lean  # world (x, y) rotation vector
        rot = _rotation(float(r[0]), float(r[1]))
        out = pose.copy()
        out[:3] = pivot + rot @ (pose[:3] - pivot)
        c, s_ = math.cos(pose[3]), math.sin(pose[3])
        roll_pitch = np.array([c * r[0] + s_ * r[1], -s_ * r[0] + c * r[1]])  # into the sole
        return out, roll_pitch
