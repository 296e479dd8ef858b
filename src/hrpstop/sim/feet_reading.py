"""The feet's force/torque sensors, contacts and sole corners, read each tick on plain floats.

:class:`FeetReader` computes what :class:`~hrpstop.sim.sensing.FeetSensing` computes (a
test holds them equal to 1e-12) for :meth:`hrpstop.sim.simulator.Simulator.measure`,
which runs every 5 ms control tick.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from typing import NamedTuple

import mujoco
import numpy as np

from hrpstop.robots.description import RobotDescription
from hrpstop.sim.sensing import MIN_NORMAL_FORCE

__all__ = ["FeetReader", "FeetReading", "foot_zmp_array"]


def _cross(a: list[float], b: list[float]) -> tuple[float, float, float]:
    """The cross product a × b on plain floats (the same sums as the array formula)."""
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


_NAN_XY = (math.nan, math.nan)


def foot_zmp_array(zmp: list[tuple[float, float] | None]) -> np.ndarray:
    """Per-foot ZMPs (None: unloaded) as the (2, 2) array of :class:`Measurement`, NaN unloaded."""
    return np.array([_NAN_XY if z is None else z for z in zmp])


class FeetReading(NamedTuple):
    """One tick's foot quantities (left, right), plain floats in the world frame."""

    force: list[list[float]]  # ground reaction force on each foot [N]
    zmp: list[tuple[float, float] | None]  # each foot's ZMP on its sole plane [m]; None unloaded
    contact: list[bool]  # the sole touches the environment with at least MIN_NORMAL_FORCE
    corners: list[list[list[float]]]  # the sole's 4 bottom corners (x, y), CCW [m]
    contact_pairs: list[tuple[int, int]]  # (geom1, geom2) of every MuJoCo contact


class FeetReader:
    """Reads both feet of ``robot`` from a MuJoCo model's data (left, right).

    Args:
        model: The scene's model.
        robot: The robot description (its feet's sites, bodies, sensors and sole geoms).
        environment: The ids of the geoms not of the robot (the floor, a platform:
            :attr:`~hrpstop.sim.sensing.FeetSensing.environment_geom_ids`).
    """

    def __init__(
        self, model: mujoco.MjModel, robot: RobotDescription, environment: Collection[int]
    ) -> None:
        """Read the ids and constants once (as FeetSensing reads them)."""
        m = self.model = model
        ft = [m.site(f.ankle_ft_site).id for f in robot.feet]
        bodies = [m.body(f.foot_body).id for f in robot.feet]
        sole_geom = np.array([m.geom(f.sole_geom).id for f in robot.feet])
        gravity = float(np.linalg.norm(m.opt.gravity))
        signs = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1]], dtype=float)
        self._tables = {
            "ft_site_list": ft,
            "ft_site_twice": np.array(ft + ft),
            "sole_site_list": [m.site(f.sole_site).id for f in robot.feet],
            "force_adr": [int(m.sensor(f.force_sensor).adr[0]) for f in robot.feet],
            "torque_adr": [int(m.sensor(f.torque_sensor).adr[0]) for f in robot.feet],
            # Per foot, m_foot (-g) [N]: times the site's world z axis, the weight in the site.
            "weight_scale": [mass * (-gravity) for mass in m.body_subtreemass[bodies].tolist()],
            "com_in_sensor": [  # per foot, plain floats (see read)
                (m.body_ipos[b] - m.site_pos[s]).tolist() for b, s in zip(bodies, ft, strict=True)
            ],
            "sole_geom": sole_geom,
            "sole_geom_list": sole_geom.tolist(),
            "corner_local": signs[None] * m.geom_size[sole_geom][:, None, :],  # (2, 4, 3)
            "environment": frozenset(environment),
            "wrench": np.zeros(6),
            "min_normal": MIN_NORMAL_FORCE,
        }

    def read(self, d: mujoco.MjData) -> FeetReading:
        """This tick's foot quantities in plain floats (see :class:`FeetReading`).

        The same quantities as :class:`~hrpstop.sim.sensing.FeetSensing` computes
        (a test holds them equal to 1e-12): the measurement runs every 5 ms tick and
        was half of the closed loop's cost, so the per-element sums and products run
        on Python floats and only the rotations stay array operations.
        """
        f = self._tables
        # Each F/T site's rotation to the world, twice: for the force and for the torque.
        rot = d.site_xmat.take(f["ft_site_twice"], axis=0)  # (4, 9) row-major
        rows = rot.tolist()
        sensed = d.sensordata.tolist()
        force_s, torque_s = [], []  # the ground's wrench on each foot, in its site frame
        for k in range(2):
            scale, r = f["weight_scale"][k], rows[k]
            weight = [scale * r[6], scale * r[7], scale * r[8]]  # the foot's weight, site frame
            fa, ta = f["force_adr"][k], f["torque_adr"][k]
            moment = _cross(f["com_in_sensor"][k], weight)
            force_s.append(
                [-sensed[fa] - weight[0], -sensed[fa + 1] - weight[1], -sensed[fa + 2] - weight[2]]
            )
            torque_s.append(
                [-sensed[ta] - moment[0], -sensed[ta + 1] - moment[1], -sensed[ta + 2] - moment[2]]
            )
        # One rotation of the four vectors (the same products and sums as one per vector).
        in_world = np.einsum("kij,kj->ki", rot.reshape(4, 3, 3), np.array(force_s + torque_s))
        force_w, torque_w = in_world[:2].tolist(), in_world[2:].tolist()  # torque about the site
        site_pos = d.site_xpos.tolist()
        zmp: list[tuple[float, float] | None] = [None, None]
        for k, (force, torque) in enumerate(zip(force_w, torque_w, strict=True)):
            moment = _cross(site_pos[f["ft_site_list"][k]], force)
            tau_x, tau_y = torque[0] + moment[0], torque[1] + moment[1]
            fz = force[2]
            if fz > 0:
                z0 = site_pos[f["sole_site_list"][k]][2]
                zmp[k] = ((z0 * force[0] - tau_y) / fz, (tau_x + z0 * force[1]) / fz)
        normal = [0.0, 0.0]
        pairs: list[tuple[int, int]] = []
        ncon = d.ncon
        if ncon:
            contacts = d.contact
            pairs = list(
                zip(contacts.geom1[:ncon].tolist(), contacts.geom2[:ncon].tolist(), strict=True)
            )
            model, env, wrench, soles = (
                self.model,
                f["environment"],
                f["wrench"],
                f["sole_geom_list"],
            )
            for i, (g1, g2) in enumerate(pairs):
                other = g2 if g1 in env else g1 if g2 in env else None
                if other in soles:
                    mujoco.mj_contactForce(model, d, i, wrench)
                    normal[soles.index(other)] += wrench.item(0)
        min_normal = f["min_normal"]
        sole = f["sole_geom"]
        grot = d.geom_xmat.take(sole, axis=0).reshape(2, 3, 3)
        corners = d.geom_xpos.take(sole, axis=0)[:, None, :2] + np.einsum(
            "kij,knj->kni", grot[:, :2, :], f["corner_local"]
        )
        return FeetReading(force_w, zmp, [n >= min_normal for n in normal], corners.tolist(), pairs)
