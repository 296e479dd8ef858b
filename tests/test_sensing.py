"""Measured ZMP, contact CoP, contact detection and support polygons."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hrpstop.robots import names
from hrpstop.robots.loading import mujoco_model, new_data
from hrpstop.robots.registry import get_robot
from hrpstop.sim.sensing import (
    FeetSensing,
    contact_cop_in_world,
    convex_hull,
    point_margin_in_polygon,
    signed_distance_to_polygon,
    zmp_on_plane,
)

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def test_zmp_of_a_point_force_is_that_point():
    point = np.array([0.03, -0.02, -0.105])  # on the sole plane, 0.105 m below the sensor
    force = np.array([4.0, -3.0, 250.0])
    torque = np.cross(point, force)  # about the sensor origin
    np.testing.assert_allclose(zmp_on_plane(force, torque, point[2]), point[:2], atol=1e-12)
    assert np.all(np.isnan(zmp_on_plane(np.array([0, 0, -1.0]), np.zeros(3))))


def test_convex_hull_drops_inner_points_and_is_ccw():
    rng = np.random.default_rng(0)
    pts = np.vstack([SQUARE, rng.uniform(0.1, 0.9, (20, 2))])
    hull = convex_hull(pts)
    assert len(hull) == 4
    area2 = np.sum(hull[:, 0] * np.roll(hull[:, 1], -1) - np.roll(hull[:, 0], -1) * hull[:, 1])
    assert area2 == pytest.approx(2.0)  # positive: counter-clockwise


@settings(max_examples=200, deadline=None)
@given(st.floats(-1, 2), st.floats(-1, 2))
def test_signed_distance_to_square(x: float, y: float):
    d = float(signed_distance_to_polygon(np.array([x, y]), SQUARE))
    if 0 <= x <= 1 and 0 <= y <= 1:
        assert d == pytest.approx(min(x, 1 - x, y, 1 - y), abs=1e-12)
    else:
        dx, dy = max(-x, 0, x - 1), max(-y, 0, y - 1)
        assert d == pytest.approx(-np.hypot(dx, dy), abs=1e-12)


def test_signed_distance_is_vectorised():
    pts = np.array([[[0.5, 0.5], [2.0, 0.5]], [[0.5, 0.1], [0.5, -1.0]]])
    np.testing.assert_allclose(
        signed_distance_to_polygon(pts, SQUARE), [[0.5, -1.0], [0.1, -1.0]], atol=1e-12
    )


def test_point_margin_equals_the_array_formula_to_the_bit():
    """The per-tick scalar margin is the vectorised one, inside and outside the hull."""
    rng = np.random.default_rng(3)
    for _ in range(500):
        hull = convex_hull(rng.normal(size=(8, 2)) * 0.1)
        point = rng.normal(size=2) * 0.12
        assert point_margin_in_polygon(point, hull) == float(
            signed_distance_to_polygon(point[None], hull)[0]
        )
    assert point_margin_in_polygon(np.zeros(2), np.empty((0, 2))) == -np.inf


@pytest.fixture(scope="module")
def settled():
    """Kairo after 1 s of standing: (model, data, sensing)."""
    robot = get_robot("kairo")
    model = mujoco_model(robot)
    data = new_data(robot)
    for _ in range(1000):
        mujoco.mj_step(model, data)
    return robot, model, data, FeetSensing(model)


def test_ft_sign_and_weight(settled):
    robot, model, data, sensing = settled
    # Raw MuJoCo force sensor: the ankle pushes the foot down, f_z < 0.
    for foot in names.FEET:
        assert data.sensor(foot.force_sensor).data[2] < -100
    meas = sensing.measure(data)
    weight = robot.mass * -model.opt.gravity[2]
    assert meas.force_in_world[:, 2].sum() == pytest.approx(weight, rel=1e-3)
    assert meas.force_in_world[0, 2] == pytest.approx(meas.force_in_world[1, 2], rel=1e-3)


def test_ft_zmp_matches_contact_cop(settled):
    _, model, data, sensing = settled
    meas = sensing.measure(data)
    cop, fz = contact_cop_in_world(model, data, sensing.environment_geoms)
    assert fz > 0
    np.testing.assert_allclose(meas.combined_zmp_in_world, cop, atol=1e-4)
    # The per-foot ZMPs, expressed in each sole frame, lie on the sole.
    for k, foot in enumerate(names.FEET):
        sole_pos = data.site(foot.sole_site).xpos
        np.testing.assert_allclose(meas.zmp_in_world[k], sole_pos[:2] + meas.zmp_in_sole[k],
                                   atol=1e-6)  # fmt: skip


def test_support_polygon_covers_both_soles(settled):
    robot, model, data, sensing = settled
    assert sensing.soles_in_contact(model, data).tolist() == [True, True]
    polygon = sensing.support_polygon_in_world(model, data)
    xs, ys = polygon[:, 0], polygon[:, 1]
    assert xs.max() - xs.min() == pytest.approx(robot.sole.length, abs=1e-3)
    assert ys.max() - ys.min() == pytest.approx(robot.gait.step_width + robot.sole.width, abs=1e-3)
    zmp = sensing.measure(data).combined_zmp_in_world
    assert signed_distance_to_polygon(zmp, polygon) > 0.03


def test_lifted_robot_has_no_support():
    robot = get_robot("kairo")
    model = mujoco_model(robot)
    data = new_data(robot)
    data.qpos[2] += 0.1
    mujoco.mj_forward(model, data)
    sensing = FeetSensing(model)
    assert sensing.soles_in_contact(model, data).tolist() == [False, False]
    assert sensing.support_polygon_in_world(model, data).shape == (0, 2)
    cop, fz = contact_cop_in_world(model, data, sensing.environment_geoms)
    assert fz == 0 and np.all(np.isnan(cop))


def test_imu_at_rest_reads_gravity(settled):
    _, model, data, _ = settled
    accel = data.sensor(names.IMU_ACCELEROMETER).data
    # Proper acceleration: +g upward; the servo sag tilts the waist by a few mrad.
    assert np.linalg.norm(accel) == pytest.approx(-model.opt.gravity[2], abs=0.01)
    assert accel[2] > 0.999 * -model.opt.gravity[2]
    np.testing.assert_allclose(data.sensor(names.IMU_GYRO).data, 0, atol=1e-3)
    quat_wxyz = data.sensor(names.IMU_FRAMEQUAT).data
    assert abs(quat_wxyz[0]) == pytest.approx(1.0, abs=1e-4)


def test_a_robot_standing_on_a_platform_is_in_contact():
    """A step down: the robot stands on a platform, the floor 10 mm below its soles.

    Both soles touch the platform, which is the environment as the floor is: they are in
    contact, the support polygon covers them and the contact CoP matches the F/T ZMP.
    Negative control: counting contacts with the floor geom alone, the feet are in the air.
    """
    from hrpstop.sim.disturbances import PLATFORM_GEOM, Disturbance
    from hrpstop.sim.failure import environment_contact_reason
    from hrpstop.sim.feet_reading import FeetReader

    robot = get_robot("kairo")
    model = Disturbance(step_height=-0.01, step_at=1.0).scene_model(robot)
    data = mujoco.MjData(model)
    start = new_data(robot)  # half-sitting, the servos holding it
    data.qpos[:], data.ctrl[:] = start.qpos, start.ctrl
    for _ in range(1000):
        mujoco.mj_step(model, data)
    sensing = FeetSensing(model)
    env = sensing.environment_geoms
    floor, platform = model.geom(names.FLOOR_GEOM).id, model.geom(PLATFORM_GEOM).id
    assert np.flatnonzero(env).tolist() == sorted([floor, platform])
    assert data.geom_xpos[floor][2] == pytest.approx(-0.01)
    assert sensing.soles_in_contact(model, data).tolist() == [True, True]
    assert FeetReader(model, robot, sensing.environment_geom_ids).read(data).contact == [
        True,
        True,
    ]
    polygon = sensing.support_polygon_in_world(model, data)
    zmp = sensing.measure(data).combined_zmp_in_world
    assert signed_distance_to_polygon(zmp, polygon) > 0.03
    cop, fz = contact_cop_in_world(model, data, env)
    assert fz == pytest.approx(robot.mass * -model.opt.gravity[2], rel=1e-3)
    np.testing.assert_allclose(zmp, cop, atol=1e-4)
    soles = {model.geom(f.sole_geom).id for f in names.FEET}
    assert environment_contact_reason(model, data, sensing.environment_geom_ids, soles) is None
    # The floor alone: nothing touches it.
    floor_only = np.zeros(model.ngeom, dtype=bool)
    floor_only[floor] = True
    assert FeetReader(model, robot, {floor}).read(data).contact == [False, False]
    assert contact_cop_in_world(model, data, floor_only)[1] == 0.0


def test_a_body_geom_on_a_platform_is_a_fall():
    from hrpstop.sim.disturbances import PLATFORM_GEOM, Disturbance
    from hrpstop.sim.failure import environment_pairs_reason

    robot = get_robot("kairo")
    model = Disturbance(step_height=0.01).scene_model(robot)
    platform, floor = model.geom(PLATFORM_GEOM).id, model.geom(names.FLOOR_GEOM).id
    soles = {model.geom(f.sole_geom).id for f in names.FEET}
    body = next(g for g in range(model.ngeom) if g not in soles and model.geom_bodyid[g] > 0)
    env = {platform, floor}
    assert environment_pairs_reason(model, [(platform, body)], env, soles).endswith(
        f"touched {PLATFORM_GEOM}"
    )
    assert environment_pairs_reason(model, [(body, floor)], env, soles).endswith(
        "touched the floor"
    )
    assert environment_pairs_reason(model, [(min(soles), platform)], env, soles) is None
