r"""Feed-forward of the whole body's angular momentum into the CoM (a real-time dynamics filter).

The cart-table model takes the robot for a point mass: its ZMP is
:math:`p = c - \frac{z_c}{g}\ddot c`. The multibody ZMP of the same motion also
feels the rate of the centroidal angular momentum :math:`\dot L`,

.. math::

    p_x = c_x - \frac{z_c}{g}\ddot c_x - \frac{\dot L_y}{M g}, \qquad
    p_y = c_y - \frac{z_c}{g}\ddot c_y + \frac{\dot L_x}{M g},

and a walking robot's :math:`\dot L` is large: the swing leg accelerates and
brakes, and the legs pitch as the body passes over the support foot. On kairo's
10-step walk the whole-body IK's own motion puts its multibody ZMP 20 mm rms from
the reference in single support (6.7 mm without the :math:`\dot L` terms), and the
stabilizer then has to fight the DCM error this makes.

Kajita et al. (2003) correct this offline with a second preview controller (the
"dynamics filter"): the multibody ZMP error of the planned motion is fed to a
second cart-table whose CoM offset is added to the first. Here the error is
*predicted*, so the filter runs in real time and follows a reference swap:

* the whole-body IK, linearised at the standing posture, maps the horizontal
  velocities of the CoM and of the two feet to :math:`L` (:func:`angular_momentum_map`,
  six unit solves of the IK itself, both feet held as in walking). Vertical
  velocities are left out: the CoM height is constant, and the swing foot's lift
  does not linearise at the standing posture (there its column of :math:`L_y` is
  +5.8 N m s per m/s on kairo, while a fit over a 10-step walk gives -2.4; the
  horizontal columns agree with the fit within 6 %). Over kairo's 10-step walk the
  map explains the IK's :math:`L_y` with R² = 0.94 and :math:`L_x` with 0.995;
* over the preview window, :math:`\dot L` follows from the pattern generator's
  predicted CoM acceleration and the planned feet accelerations (the swing
  trajectories), recomputed whenever the plan changes (:meth:`MomentumFeedforward.plan`);
* a second preview controller with the same gains tracks
  :math:`\delta = (\dot L_y, -\dot L_x) / (M g)`; its CoM offset
  :math:`\Delta c` (and velocity) is added to the CoM the IK is asked for and to the
  DCM reference of the stabilizer. The first stage, the maps and the stop
  criteria still describe the plain cart-table, as in the paper.

The second stage ignores that :math:`\Delta c` itself changes :math:`\dot L` (a
second-order term: the offset is a few centimetres).
"""

from __future__ import annotations

import numpy as np

from hrpstop.constants import GRAVITY
from hrpstop.control.ik_interface import FootTarget, WholeBodyTargets
from hrpstop.control.swing import FootTrajectory
from hrpstop.control.wholebody import WholeBodyIK
from hrpstop.pattern.generator import PatternGenerator
from hrpstop.pattern.preview import PreviewController, PreviewGains

__all__ = ["MomentumFeedforward", "angular_momentum_map", "ik_angular_momentum"]

SIDES = ("left", "right")


def ik_angular_momentum(
    ik: WholeBodyIK,
    standing: WholeBodyTargets,
    dt: float,
    com_velocity: np.ndarray,
    feet_rates: dict[str, np.ndarray],
) -> np.ndarray:
    """L [N m s] of one IK solve from the IK's current posture, the configuration kept.

    ``standing`` gives the CoM and the feet poses (the feet held there); the CoM
    moves at ``com_velocity`` (3,) [m/s] and each foot in ``feet_rates`` at its
    linear velocity (3,) [m/s].
    """
    q0 = ik.q.copy()
    feet = {
        s: FootTarget(t.pose_xyz_yaw, np.r_[feet_rates.get(s, np.zeros(3)), 0.0])
        for s, t in standing.feet.items()
    }
    targets = WholeBodyTargets(standing.com_in_world, com_velocity, feet, standing.waist_yaw)
    result = ik.solve(targets, dt)  # computes the kinematics at q0, then integrates
    momentum = ik.data.Ag[3:] @ result.v
    ik.q = q0
    ik.update()
    return momentum


def angular_momentum_map(ik: WholeBodyIK, standing: WholeBodyTargets, dt: float) -> np.ndarray:
    r"""The IK's centroidal angular momentum per unit task velocity, at its current posture.

    Each column is :math:`L` [N m s] of one IK solve (:func:`ik_angular_momentum`)
    for a unit velocity [m/s] of one input, minus the solve at rest: the CoM's
    (x, y), then the left foot's and the right foot's (x, y) velocity, both feet
    held in the IK as when walking. The IK's configuration is left as it was.

    Returns:
        (3, 6) matrix K with
        :math:`L \approx K\,[\dot c_{xy}; \dot x_{left,xy}; \dot x_{right,xy}]`.
    """
    zero = np.zeros(3)
    base = ik_angular_momentum(ik, standing, dt, zero, {})
    columns = [ik_angular_momentum(ik, standing, dt, np.eye(3)[a], {}) - base for a in range(2)]
    for side in SIDES:
        for a in range(2):
            columns.append(ik_angular_momentum(ik, standing, dt, zero, {side: np.eye(3)[a]}) - base)
    return np.stack(columns, axis=1)


class MomentumFeedforward:
    """The second, angular-momentum stage of the CoM, ticked with the pattern generator.

    Args:
        k_map: :func:`angular_momentum_map` of the robot (3, 6).
        mass: Robot mass [kg].
        gains: Preview gains (those of the pattern generator).
    """

    def __init__(self, k_map: np.ndarray, mass: float, gains: PreviewGains) -> None:
        self.k_map = np.asarray(k_map, dtype=float)
        self.weight = mass * GRAVITY
        self.gains = gains
        self.dt = gains.params.dt
        self.n_preview = gains.f.size
        self.controller = PreviewController(gains, np.zeros(2))
        self._start = 0  # tick of self._delta[0]
        self._delta = np.zeros((1, 2))  # predicted ZMP offset δ per tick [m]

    def plan(
        self, generator: PatternGenerator, feet: dict[str, FootTrajectory], horizon_end: float
    ) -> None:
        """Predict δ from the current tick to ``horizon_end`` [s] plus the preview window.

        Called when the plan is installed or replaced: the feet trajectories and the
        pattern generator's future are those of the new plan.
        """
        k = generator.tick
        n = max(int(np.ceil(horizon_end / self.dt)) - k, 0) + self.n_preview + 2
        predicted = generator.predict_state(n)  # ticks k+1 .. k+n
        com_acc = np.vstack([generator.controller.state[2], predicted[:, 2, :]])  # k .. k+n
        times = (k - 1 + np.arange(n + 3)) * self.dt  # ticks k-1 .. k+n+1
        rates = {s: np.array([feet[s].sample(float(t))[1][:2] for t in times]) for s in SIDES}
        acc = {s: (r[2:] - r[:-2]) / (2 * self.dt) for s, r in rates.items()}  # ticks k .. k+n
        inputs = np.concatenate([com_acc, acc["left"], acc["right"]], axis=1)  # (n+1, 6)
        l_dot = inputs @ self.k_map.T  # (n+1, 3) [N m]
        self._start = k
        self._delta = np.c_[l_dot[:, 1], -l_dot[:, 0]] / self.weight

    def window(self, tick: int) -> np.ndarray:
        """δ at ticks ``tick`` .. ``tick`` + N, (N+1, 2) [m]; 0 outside the prediction."""
        idx = tick - self._start + np.arange(self.n_preview + 1)
        out = np.zeros((idx.size, 2))
        ok = (idx >= 0) & (idx < self._delta.shape[0])
        out[ok] = self._delta[idx[ok]]
        return out

    def step(self, tick: int) -> tuple[np.ndarray, np.ndarray]:
        """Advance the second stage to ``tick``; return its CoM offset [m] and velocity [m/s]."""
        start = tick - self._start
        if 0 <= start and start + self.n_preview + 1 <= self._delta.shape[0]:
            window = self._delta[start : start + self.n_preview + 1]  # inside the prediction
        else:
            window = self.window(tick)
        state = self.controller.step(window[0], window)
        return state[0].copy(), state[1].copy()
