"""Measured ZMP, contact CoP, feet in contact and the support polygon.

Conventions:

* MuJoCo's ``force``/``torque`` sensors at the ``<side>_ankle_ft`` sites give
  the wrench that the **parent** link (the ankle-roll link) exerts on the foot,
  in the site frame. Standing still, a foot carrying W newtons reads
  ``f_z ≈ -(W - m_foot g)``. :meth:`FeetSensing.ground_wrenches_in_sensor` turns
  it into the **ground reaction on the foot** (positive ``f_z`` when loaded)
  by flipping the sign and removing the weight of the foot mass below the
  sensor (its inertial forces are neglected).
* A ZMP is the point of a horizontal plane where the horizontal moment of a
  wrench vanishes: for a wrench (f, τ) about the frame origin and the plane
  z = z0, ``p_x = (z0 f_x - τ_y) / f_z`` and ``p_y = (τ_x + z0 f_y) / f_z``
  (Kajita's formula with z0 = -ankle height for a foot sensor).
* Polygons are counter-clockwise arrays of (x, y) vertices in the world [m].
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from hrpstop.errors import RobotError
from hrpstop.geometry import convex_hull_vertices, polygon_margin
from hrpstop.robots import names
from hrpstop.sim.environment import environment_geoms

__all__ = [
    "FeetSensing",
    "FootMeasurement",
    "contact_cop_in_world",
    "convex_hull",
    "convex_hull_vertices",
    "point_margin_in_polygon",
    "polygon_margin",
    "signed_distance_to_polygon",
    "support_polygon_in_world",
    "zmp_on_plane",
]

MIN_NORMAL_FORCE = 1.0  # [N] below this a sole is not "in contact"


def zmp_on_plane(force: np.ndarray, torque: np.ndarray, plane_z: float = 0.0) -> np.ndarray:
    """ZMP of wrenches on the plane z = ``plane_z`` of their frame.

    Args:
        force: forces (..., 3) [N].
        torque: torques about the frame origin (..., 3) [N m].
        plane_z: height of the plane in the same frame [m].

    Returns:
        ZMP (..., 2) [m]; NaN where the vertical force is not positive.
    """
    force = np.asarray(force, dtype=float)
    torque = np.asarray(torque, dtype=float)
    fz = force[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        px = (plane_z * force[..., 0] - torque[..., 1]) / fz
        py = (torque[..., 0] + plane_z * force[..., 1]) / fz
    zmp = np.stack([px, py], axis=-1)
    return np.where((fz > 0)[..., None], zmp, np.nan)


@dataclass(frozen=True)
class FootMeasurement:
    """What the ankle F/T sensors say about both feet (left first).

    Attributes:
        force_in_world: ground reaction force on each foot (2, 3) [N].
        torque_in_world: its moment about each F/T sensor origin, world axes (2, 3) [N m].
        zmp_in_world: each foot's ZMP on its own sole plane (2, 2) [m]; NaN if unloaded.
        zmp_in_sole: each foot's ZMP in its sole frame (2, 2) [m]; NaN if unloaded.
        combined_zmp_in_world: ZMP of both feet on the plane z = ``plane_z`` (2,) [m].
    """

    force_in_world: np.ndarray  # (2, 3)
    torque_in_world: np.ndarray  # (2, 3)
    zmp_in_world: np.ndarray  # (2, 2)
    zmp_in_sole: np.ndarray  # (2, 2)
    combined_zmp_in_world: np.ndarray  # (2,)


class FeetSensing:
    """Reads the ankle F/T sensors and the sole geoms of a compiled model.

    Build once per model (:meth:`from_model`), then call the methods on each
    ``MjData`` state; sensor data must be current (after ``mj_forward`` or
    ``mj_step``).
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        """Look up the sensors, sites, bodies and geoms named in :mod:`hrpstop.robots.names`."""
        try:
            self._force_adr = [model.sensor(f.force_sensor).adr[0] for f in names.FEET]
            self._torque_adr = [model.sensor(f.torque_sensor).adr[0] for f in names.FEET]
            self._ft_site = [model.site(f.ankle_ft_site).id for f in names.FEET]
            self._sole_site = [model.site(f.sole_site).id for f in names.FEET]
            foot_bodies = [model.body(f.foot_body).id for f in names.FEET]
            self._sole_geom = np.array([model.geom(f.sole_geom).id for f in names.FEET])
        except KeyError as error:
            raise RobotError(
                f"the model lacks a sensor, site, body or geom of hrpstop.robots.names: {error}"
            ) from None
        self._environment = environment_geoms(model, foot_bodies[0])
        self._environment_ids = frozenset(np.flatnonzero(self._environment).tolist())
        # Mass of each foot below its sensor and its CoM in the sensor frame; the F/T
        # site sits on the foot body with the foot body's axes, so both frames agree
        # up to the site offset.
        self._foot_mass = np.array([model.body_subtreemass[b] for b in foot_bodies])
        self._foot_com_in_sensor = np.array(
            [
                model.body_ipos[b] - model.site_pos[s]
                for b, s in zip(foot_bodies, self._ft_site, strict=True)
            ]
        )
        self._gravity_in_world = np.array(model.opt.gravity)
        self._sole_half_size = np.array([model.geom_size[g] for g in self._sole_geom])  # (2, 3)
        self.ankle_height = np.array(
            [model.site_pos[ft][2] - model.site_pos[so][2] for ft, so in
             zip(self._ft_site, self._sole_site, strict=True)]
        )  # fmt: skip  # [m] per foot

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> FeetSensing:
        """Same as the constructor; reads as a factory at call sites."""
        return cls(model)

    @property
    def environment_geoms(self) -> np.ndarray:
        """(ngeom,) bool: the geoms not of the robot (:mod:`hrpstop.sim.environment`)."""
        return self._environment

    @property
    def environment_geom_ids(self) -> frozenset[int]:
        """The same geoms' ids, for the per-contact loops on plain ints."""
        return self._environment_ids

    def ground_wrenches_in_sensor(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Ground reaction on each foot at its F/T site, in the site frame.

        Returns:
            force (2, 3) [N] and torque about the site origin (2, 3) [N m].
        """
        sensed_force = np.array([data.sensordata[a : a + 3] for a in self._force_adr])
        sensed_torque = np.array([data.sensordata[a : a + 3] for a in self._torque_adr])
        rot_site_to_world = data.site_xmat[self._ft_site].reshape(2, 3, 3)
        gravity_in_site = np.einsum("kji,j->ki", rot_site_to_world, self._gravity_in_world)
        weight = self._foot_mass[:, None] * gravity_in_site  # (2, 3) foot weight, site frame
        # Static balance of the foot: sensed + ground + weight = 0 (forces and moments).
        force = -sensed_force - weight
        torque = -sensed_torque - np.cross(self._foot_com_in_sensor, weight)
        return force, torque

    def measure(self, data: mujoco.MjData, plane_z: float = 0.0) -> FootMeasurement:
        """ZMP of each foot and of both feet from the F/T sensors.

        Args:
            data: current state with sensor data.
            plane_z: floor height for the combined ZMP [m].
        """
        force_s, torque_s = self.ground_wrenches_in_sensor(data)
        rot = data.site_xmat[self._ft_site].reshape(2, 3, 3)
        pos = data.site_xpos[self._ft_site]  # (2, 3)
        zmp_in_sole = np.stack(
            [zmp_on_plane(force_s[k], torque_s[k], -self.ankle_height[k]) for k in range(2)]
        )
        force_w = np.einsum("kij,kj->ki", rot, force_s)
        torque_w = np.einsum("kij,kj->ki", rot, torque_s)  # about each sensor origin
        torque_about_origin = torque_w + np.cross(pos, force_w)
        sole_z = data.site_xpos[self._sole_site][:, 2]
        zmp_w = np.stack(
            [zmp_on_plane(force_w[k], torque_about_origin[k], sole_z[k]) for k in range(2)]
        )
        combined = zmp_on_plane(force_w.sum(0), torque_about_origin.sum(0), plane_z)
        return FootMeasurement(force_w, torque_w, zmp_w, zmp_in_sole, combined)

    def sole_corners_in_world(self, data: mujoco.MjData) -> np.ndarray:
        """The four bottom corners of each sole box, (x, y) in the world (2, 4, 2) [m]."""
        signs = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1]], dtype=float)
        local = signs[None, :, :] * self._sole_half_size[:, None, :]  # (2, 4, 3)
        rot = data.geom_xmat[self._sole_geom].reshape(2, 3, 3)
        world = data.geom_xpos[self._sole_geom][:, None, :] + np.einsum("kij,knj->kni", rot, local)
        return world[..., :2]

    def soles_in_contact(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Whether each sole touches the environment with at least 1 N, (2,) bool (left, right).

        The environment is the floor and any other geom not of the robot (a platform).
        """
        normal = np.zeros(2)
        wrench = np.zeros(6)
        ncon = data.ncon
        geom1, geom2 = data.contact.geom1[:ncon], data.contact.geom2[:ncon]
        env1, env2 = self._environment[geom1], self._environment[geom2]
        for k in range(2):
            sole = self._sole_geom[k]
            for i in np.flatnonzero(((geom1 == sole) & env2) | ((geom2 == sole) & env1)):
                mujoco.mj_contactForce(model, data, int(i), wrench)
                normal[k] += wrench[0]
        return normal >= MIN_NORMAL_FORCE

    def support_polygon_in_world(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Convex hull of the soles in contact, (m, 2) counter-clockwise; (0, 2) if airborne."""
        in_contact = self.soles_in_contact(model, data)
        corners = self.sole_corners_in_world(data)[in_contact]
        return convex_hull(corners.reshape(-1, 2))


def contact_cop_in_world(
    model: mujoco.MjModel, data: mujoco.MjData, environment: np.ndarray, plane_z: float = 0.0
) -> tuple[np.ndarray, float]:
    """CoP of every robot-environment contact force (from ``mj_contactForce``), for checking.

    Args:
        model: the compiled scene.
        data: current state (after ``mj_forward`` or ``mj_step``).
        environment: (ngeom,) bool, the geoms not of the robot
            (:attr:`FeetSensing.environment_geoms`): the floor, a platform.
        plane_z: height of the plane the CoP is taken on [m].

    Returns:
        CoP (2,) [m] (NaN if nothing touches the environment) and the total vertical force [N].
    """
    contacts = data.contact
    ncon = data.ncon
    env1, env2 = environment[contacts.geom1[:ncon]], environment[contacts.geom2[:ncon]]
    rows = np.flatnonzero(env1 != env2)  # one side the robot's, the other the environment's
    wrench = np.zeros(6)
    local = np.zeros((len(rows), 3))  # force in each contact frame (normal, tangent, tangent)
    for n, i in enumerate(rows):
        mujoco.mj_contactForce(model, data, int(i), wrench)
        local[n] = wrench[:3]
    # The contact frame's rows are its axes in the world; the force acts on geom2
    # from geom1, so flip it where the robot is geom1.
    frames = contacts.frame[rows].reshape(-1, 3, 3)
    force = np.einsum("nji,nj->ni", frames, local)
    force *= np.where(env2[rows], -1.0, 1.0)[:, None]
    force_total = force.sum(axis=0)
    torque_total = np.cross(contacts.pos[rows], force).sum(axis=0)  # about the world origin
    return zmp_on_plane(force_total, torque_total, plane_z), float(force_total[2])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points (n, 2), counter-clockwise, no repeated vertex (Andrew's chain).

    On tuples of floats (:func:`convex_hull_vertices`): it runs every tick on the 8
    corners of two soles.
    """
    vertices = convex_hull_vertices(np.asarray(points, dtype=float).reshape(-1, 2).tolist())
    return np.array(vertices, dtype=float).reshape(-1, 2)


def signed_distance_to_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Signed distance of points (..., 2) to a convex CCW polygon (m, 2): positive inside [m].

    Inside, it is the distance to the nearest edge line (the margin); outside,
    minus the Euclidean distance to the polygon. An empty polygon gives -inf.
    """
    points = np.asarray(points, dtype=float)
    polygon = np.asarray(polygon, dtype=float)
    if len(polygon) == 0:
        return np.full(points.shape[:-1], -np.inf)
    a = polygon  # (m, 2) edge starts
    b = np.roll(polygon, -1, axis=0)  # edge ends
    edge = b - a
    length = np.linalg.norm(edge, axis=1)
    length = np.where(length > 0, length, 1.0)
    rel = points[..., None, :] - a  # (..., m, 2)
    # Left of a CCW edge is inside.
    inward = (edge[:, 0] * rel[..., 1] - edge[:, 1] * rel[..., 0]) / length  # (..., m)
    t = np.clip(np.einsum("...mi,mi->...m", rel, edge) / length**2, 0.0, 1.0)
    nearest = a + t[..., None] * edge
    dist = np.linalg.norm(points[..., None, :] - nearest, axis=-1).min(axis=-1)
    inside = np.all(inward >= 0, axis=-1)
    return np.where(inside, inward.min(axis=-1), -dist)


def point_margin_in_polygon(point: np.ndarray, polygon: np.ndarray) -> float:
    """:func:`signed_distance_to_polygon` of one point (2,), in plain floats [m].

    The same arithmetic in the same order (the results are equal to the bit); it
    runs every control tick, where a dozen small array calls cost more than the sums.
    """
    return polygon_margin(
        float(point[0]), float(point[1]), np.asarray(polygon, dtype=float).tolist()
    )


def support_polygon_in_world(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Convex hull of the soles in contact (m, 2), counter-clockwise (one-off convenience)."""
    return FeetSensing(model).support_polygon_in_world(model, data)
