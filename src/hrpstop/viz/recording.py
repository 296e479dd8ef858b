"""Rerun recordings of MuJoCo trials.

Entity layout (simulation time on the ``sim_time`` timeline):

* ``world/robot/<body>``: each MuJoCo body's pose (``Transform3D``, quaternion **xyzw**
  converted from MuJoCo's wxyz) with its collision/visual primitives logged once;
* ``world/com/measured``, ``world/com/reference``: CoM points;
* ``world/zmp/measured``, ``world/zmp/reference``, ``world/zmp/predicted`` (cart-table);
* ``world/support_polygon``: the convex hull of the soles in contact;
* ``world/feet/left``, ``world/feet/right``: the feet targets;
* ``plots/zmp_x/*``, ``plots/zmp_y/*``: ZMP series and the polygon's extent along the axis;
* ``events``: text annotations (the stop command, the chosen s1 and T_s1).

The file is written to a temporary name and renamed when closed, so an
interrupted trial never leaves a half-written ``.rrd`` over a good one.
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from hrpstop.robots.mapping import quat_wxyz_to_xyzw

__all__ = ["ENTITIES", "TrialRecorder", "recorded_entities"]

ENTITIES = (
    "world/com/measured",
    "world/com/reference",
    "world/zmp/measured",
    "world/zmp/reference",
    "world/zmp/predicted",
    "world/support_polygon",
    "world/feet/left",
    "world/feet/right",
    "plots/zmp_x/measured",
    "plots/zmp_x/reference",
    "plots/zmp_y/measured",
    "plots/zmp_y/reference",
    "events",
)


# Series colours, shared by the 3-D points and the plots (RGB).
COLOR_MEASURED = (230, 60, 40)
COLOR_REFERENCE = (40, 90, 230)
COLOR_PREDICTED = (240, 170, 30)
COLOR_POLYGON = (110, 110, 110)


def _robot_extent(model: mujoco.MjModel) -> tuple[np.ndarray, float]:
    """Centre of the robot's geoms at its first keyframe (or qpos0) and its height [m]."""
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_kinematics(model, data)
    tops, bottoms, centers = [], [], []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0:
            continue
        rot = data.geom_xmat[g].reshape(3, 3)
        center = data.geom_xpos[g] + rot @ model.geom_aabb[g, :3]
        half_z = np.abs(rot[2]) @ model.geom_aabb[g, 3:]
        tops.append(center[2] + half_z)
        bottoms.append(center[2] - half_z)
        centers.append(center)
    if not centers:
        return np.zeros(3), 1.0
    return np.mean(centers, axis=0), float(max(tops) - min(bottoms))


def _blueprint(model: mujoco.MjModel | None = None) -> rrb.Blueprint:
    """The default layout: the 3-D scene framing the whole robot, ZMP plots, events.

    The 3-D eye looks at the robot from its front-left, far enough that a
    robot of the model's height fills about two thirds of the view, and tracks
    the floating base so a walk stays in the frame.
    """
    eye = None
    if model is not None and model.nbody > 1:
        center, height = _robot_extent(model)
        target = [float(center[0]), float(center[1]), 0.45 * height]
        distance = 1.9 * height
        eye = rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital,
            position=[target[0] + 0.75 * distance, target[1] + 0.55 * distance, 0.9 * height],
            look_target=target,
            eye_up=[0.0, 0.0, 1.0],
            tracking_entity=f"world/robot/{model.body(1).name or 1}",
        )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="robot", origin="world", eye_controls=eye),
            rrb.Vertical(
                rrb.TimeSeriesView(name="ZMP x [m]", origin="plots/zmp_x"),
                rrb.TimeSeriesView(name="ZMP y [m]", origin="plots/zmp_y"),
                rrb.TextLogView(name="events", origin="events"),
                row_shares=[2, 2, 1],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


class TrialRecorder:
    """Logs a trial to ``path`` (an ``.rrd`` file).

    Args:
        path: Destination file.
        model: The MuJoCo scene model (bodies and geoms are logged from it).
        body_every: Log body poses every this many ticks (they dominate the file).
    """

    def __init__(self, path: str | os.PathLike[str], model: mujoco.MjModel, body_every: int = 4):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(f".{self.path.name}.partial")
        self.rec = rr.RecordingStream("hrpstop")
        self.rec.save(self._tmp, default_blueprint=_blueprint(model))
        self.model = model
        self.body_every = body_every
        self._tick = 0
        self._buffer: dict[str, list] = {
            key: []
            for key in (
                "body_time", "body_pos", "body_quat_xyzw", "time", "zmp_measured",
                "zmp_reference", "zmp_predicted", "com_measured", "com_reference", "polygon",
                "feet",
            )
        }  # fmt: skip
        self._bodies = list(range(1, model.nbody))
        self._body_paths = {b: f"world/robot/{model.body(b).name or b}" for b in self._bodies}
        self._log_geoms()
        self._log_series_styles()

    def _log_series_styles(self) -> None:
        """Name and colour each plotted series once (static), so the legend reads."""
        styles = {
            "measured": (COLOR_MEASURED, 2.0),
            "reference": (COLOR_REFERENCE, 2.0),
            "predicted": (COLOR_PREDICTED, 1.5),
            "polygon_min": (COLOR_POLYGON, 1.0),
            "polygon_max": (COLOR_POLYGON, 1.0),
        }
        for axis in ("zmp_x", "zmp_y"):
            for series, (color, width) in styles.items():
                name = series.replace("_", " ")
                self.rec.log(
                    f"plots/{axis}/{series}",
                    rr.SeriesLines(colors=[color], widths=[width], names=[name]),
                    static=True,
                )

    def _log_geoms(self) -> None:
        m = self.model
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            if b == 0:
                continue
            path = f"{self._body_paths[b]}/geom_{g}"
            pos = m.geom_pos[g]
            quat_xyzw = quat_wxyz_to_xyzw(m.geom_quat[g])
            size = m.geom_size[g]
            kind = m.geom_type[g]
            color = (np.clip(m.geom_rgba[g], 0, 1) * 255).astype(np.uint8)
            if kind == mujoco.mjtGeom.mjGEOM_BOX:
                shape = rr.Boxes3D(half_sizes=[size], colors=[color])
            elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
                shape = rr.Capsules3D(
                    lengths=[2 * size[1]],
                    radii=[size[0]],
                    translations=[[0, 0, -size[1]]],
                    colors=[color],
                )
            elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
                shape = rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color])
            elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
                shape = rr.Capsules3D(
                    lengths=[2 * size[1]],
                    radii=[size[0]],
                    translations=[[0, 0, -size[1]]],
                    colors=[color],
                )
            else:
                continue
            self.rec.log(
                path,
                rr.Transform3D(translation=pos, quaternion=rr.Quaternion(xyzw=quat_xyzw)),
                static=True,
            )
            self.rec.log(path, shape, static=True)

    def log_tick(
        self,
        time: float,
        data: mujoco.MjData,
        zmp_measured: np.ndarray,
        zmp_reference: np.ndarray,
        zmp_cart: np.ndarray,
        com_measured: np.ndarray,
        com_reference: np.ndarray,
        polygon: np.ndarray,
        feet_targets: np.ndarray,
    ) -> None:
        """Record one control tick (positions in world [m]); written at :meth:`close`.

        Ticks are buffered and sent as one column per entity when the file is
        closed: a few dozen large chunks load in the web viewer in seconds,
        where tens of thousands of one-row chunks took minutes.
        """
        buf = self._buffer
        if self._tick % self.body_every == 0:
            buf["body_time"].append(time)
            buf["body_pos"].append(np.array(data.xpos[self._bodies]))
            buf["body_quat_xyzw"].append(quat_wxyz_to_xyzw(np.array(data.xquat[self._bodies])))
        self._tick += 1
        buf["time"].append(time)
        buf["zmp_measured"].append(np.asarray(zmp_measured, float)[:2].copy())
        buf["zmp_reference"].append(np.asarray(zmp_reference, float)[:2].copy())
        buf["zmp_predicted"].append(np.asarray(zmp_cart, float)[:2].copy())
        buf["com_measured"].append(np.asarray(com_measured, float)[:3].copy())
        buf["com_reference"].append(np.asarray(com_reference, float)[:3].copy())
        buf["polygon"].append(np.asarray(polygon, float).copy())
        buf["feet"].append(np.asarray(feet_targets, float)[:, :3].copy())

    def _flush_ticks(self) -> None:
        """Send the buffered ticks as columns (one chunk per entity)."""
        buf, rec = self._buffer, self.rec
        if buf["body_time"]:
            index = [rr.TimeColumn("sim_time", duration=np.array(buf["body_time"]))]
            pos = np.stack(buf["body_pos"])  # (n, bodies, 3)
            quat_xyzw = np.stack(buf["body_quat_xyzw"])  # (n, bodies, 4)
            for k, b in enumerate(self._bodies):
                rec.send_columns(
                    self._body_paths[b],
                    indexes=index,
                    columns=rr.Transform3D.columns(
                        translation=pos[:, k], quaternion=quat_xyzw[:, k]
                    ),
                )
        if not buf["time"]:
            return
        times = np.array(buf["time"])
        z0 = 0.002

        def points(path: str, xyz: np.ndarray, keep: np.ndarray, color, radius: float) -> None:
            if not keep.any():
                return
            rec.log(path, rr.Points3D.from_fields(colors=[color], radii=[radius]), static=True)
            rec.send_columns(
                path,
                indexes=[rr.TimeColumn("sim_time", duration=times[keep])],
                columns=rr.Points3D.columns(positions=xyz[keep]),
            )

        def scalars(path: str, values: np.ndarray, keep: np.ndarray) -> None:
            if keep.any():
                rec.send_columns(
                    path,
                    indexes=[rr.TimeColumn("sim_time", duration=times[keep])],
                    columns=rr.Scalars.columns(scalars=values[keep]),
                )

        every = np.ones(len(times), dtype=bool)
        on_floor = lambda xy: np.column_stack([xy, np.full(len(xy), z0)])  # noqa: E731
        series = {
            "measured": np.stack(buf["zmp_measured"]),
            "reference": np.stack(buf["zmp_reference"]),
            "predicted": np.stack(buf["zmp_predicted"]),
        }
        colors = {
            "measured": (COLOR_MEASURED, 0.015),
            "reference": (COLOR_REFERENCE, 0.012),
            "predicted": (COLOR_PREDICTED, 0.009),
        }
        for name, xy in series.items():
            keep = np.all(np.isfinite(xy), axis=1)
            points(f"world/zmp/{name}", on_floor(xy), keep, *colors[name])
            scalars(f"plots/zmp_x/{name}", xy[:, 0], keep)
            scalars(f"plots/zmp_y/{name}", xy[:, 1], keep)
        points("world/com/measured", np.stack(buf["com_measured"]), every, (20, 160, 60), 0.015)
        points("world/com/reference", np.stack(buf["com_reference"]), every, (120, 120, 120), 0.01)
        feet = np.stack(buf["feet"])  # (n, 2, 3)
        for i, side in enumerate(("left", "right")):
            points(f"world/feet/{side}", feet[:, i], every, (90, 90, 90), 0.012)
        polygons = buf["polygon"]
        keep = np.array([p.ndim == 2 and p.shape[0] >= 3 for p in polygons])
        if keep.any():
            rings = [np.vstack([p, p[:1]]) for p, k in zip(polygons, keep, strict=True) if k]
            strips = [on_floor(ring[:, :2]) for ring in rings]
            rec.log(
                "world/support_polygon",
                rr.LineStrips3D.from_fields(colors=[(30, 30, 30)], radii=[0.004]),
                static=True,
            )
            rec.send_columns(
                "world/support_polygon",
                indexes=[rr.TimeColumn("sim_time", duration=times[keep])],
                columns=rr.LineStrips3D.columns(strips=strips).partition([1] * len(strips)),
            )
            bounds = np.array([[r[:, 0].min(), r[:, 0].max(), r[:, 1].min(), r[:, 1].max()]
                               for r in rings])  # fmt: skip
            kept = np.flatnonzero(keep)
            mask = np.zeros(len(times), dtype=bool)
            mask[kept] = True
            full = np.full((len(times), 4), np.nan)
            full[kept] = bounds
            scalars("plots/zmp_x/polygon_min", full[:, 0], mask)
            scalars("plots/zmp_x/polygon_max", full[:, 1], mask)
            scalars("plots/zmp_y/polygon_min", full[:, 2], mask)
            scalars("plots/zmp_y/polygon_max", full[:, 3], mask)

    def event(self, time: float, text: str) -> None:
        """Log a text annotation at ``time`` [s]."""
        self.rec.set_time("sim_time", duration=time)
        self.rec.log("events", rr.TextLog(text))

    def close(self) -> Path:
        """Write the buffered ticks, finish the file and move it into place."""
        self._flush_ticks()
        self.rec.flush()
        self.rec.disconnect()
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Drop the partial file."""
        self.rec.disconnect()
        self._tmp.unlink(missing_ok=True)


def recorded_entities(path: str | os.PathLike[str]) -> set[str]:
    """Entity paths stored in a recording file."""
    from rerun.chunk import RrdReader

    schema = RrdReader(str(path)).store().schema()
    return {p.lstrip("/") for p in schema.entity_paths()}
