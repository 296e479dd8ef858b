"""MuJoCo and Pinocchio agree on the robots; the qpos/qvel <-> q/v mapping round-trips."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from hrpstop.errors import RobotError
from hrpstop.robots import names
from hrpstop.robots.loading import joint_mapping, mujoco_model, pinocchio_model
from hrpstop.robots.mapping import quat_wxyz_to_rotation, quat_wxyz_to_xyzw, quat_xyzw_to_wxyz
from hrpstop.robots.registry import get_robot, list_robots

ROBOTS = ["kairo", "talos"]
N_RANDOM = 20


class Engines:
    def __init__(self, name: str):
        self.robot = get_robot(name)
        self.mj = mujoco_model(self.robot)
        self.data = mujoco.MjData(self.mj)
        self.pin = pinocchio_model(self.robot)
        self.pdata = self.pin.createData()
        self.mapping = joint_mapping(self.robot)

    def random_state(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        qpos = self.mj.qpos0.copy()
        qpos[0:3] = rng.uniform(-1, 1, 3)
        quat_wxyz = rng.normal(size=4)
        qpos[3:7] = quat_wxyz / np.linalg.norm(quat_wxyz)
        for j, (low, high) in zip(self.robot.joint_names, self.robot.position_limits, strict=True):
            qpos[self.mj.jnt_qposadr[self.mj.joint(j).id]] = rng.uniform(low, high)
        qvel = rng.normal(size=self.mj.nv)
        return qpos, qvel

    def mj_kinematics(self, qpos: np.ndarray) -> mujoco.MjData:
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.mj, self.data)
        mujoco.mj_comPos(self.mj, self.data)
        return self.data


@pytest.fixture(scope="session", params=ROBOTS)
def engines(request: pytest.FixtureRequest) -> Engines:
    return Engines(request.param)


def test_registry_lists_default_first_and_rejects_unknown_names():
    robots = list_robots()
    assert robots[0] == "kairo"
    assert set(ROBOTS) <= set(robots)
    with pytest.raises(RobotError, match="available robots: kairo, talos"):
        get_robot("hrp2")


def test_description_matches_model(engines: Engines):
    robot, mj = engines.robot, engines.mj
    assert robot.dof == mj.nu == mj.nv - 6
    assert 25 < robot.mass < 120
    assert 0.5 < robot.com_height < robot.height
    assert robot.sole.length > robot.sole.width > 0.05
    assert robot.ankle_height > 0.05
    # The base free joint is the first joint; every actuated joint is a hinge.
    assert mj.joint(names.BASE_FREE_JOINT).id == 0
    for joint, hs, (low, high) in zip(
        robot.joint_names, robot.half_sitting, robot.position_limits, strict=True
    ):
        assert low <= hs <= high, joint
    # Sole geom matches the description's sole geometry.
    for foot in robot.feet:
        size = mj.geom(foot.sole_geom).size
        np.testing.assert_allclose(2 * size[:2], [robot.sole.length, robot.sole.width], atol=1e-6)


def test_mass_agrees(engines: Engines):
    pin_mass = sum(engines.pin.inertias[i].mass for i in range(engines.pin.njoints))
    assert pin_mass == pytest.approx(engines.mj.body_subtreemass[0], abs=1e-9)
    assert pin_mass == pytest.approx(engines.robot.mass, abs=1e-9)


def test_com_agrees_in_random_configurations(engines: Engines):
    rng = np.random.default_rng(0)
    for _ in range(N_RANDOM):
        qpos, _ = engines.random_state(rng)
        com_mj = engines.mj_kinematics(qpos).subtree_com[0]
        com_pin = pin.centerOfMass(engines.pin, engines.pdata, engines.mapping.qpos_to_q(qpos))
        np.testing.assert_allclose(com_pin, com_mj, atol=1e-9)


def test_foot_frames_agree_in_random_configurations(engines: Engines):
    rng = np.random.default_rng(1)
    model = engines.pin
    for _ in range(N_RANDOM):
        qpos, _ = engines.random_state(rng)
        data = engines.mj_kinematics(qpos)
        pin.framesForwardKinematics(model, engines.pdata, engines.mapping.qpos_to_q(qpos))
        for foot in names.FEET:
            body = data.body(foot.foot_body)
            placements = {
                foot.foot_body: (body.xpos, body.xmat),
                foot.ankle_ft_site: (data.site(foot.ankle_ft_site).xpos,
                                     data.site(foot.ankle_ft_site).xmat),
                foot.sole_site: (data.site(foot.sole_site).xpos, data.site(foot.sole_site).xmat),
            }  # fmt: skip
            for frame, (pos, xmat) in placements.items():
                placement = engines.pdata.oMf[model.getFrameId(frame)]
                np.testing.assert_allclose(placement.translation, pos, atol=1e-9)
                np.testing.assert_allclose(placement.rotation, xmat.reshape(3, 3), atol=1e-9)


def test_sole_frame_sits_below_the_ankle(engines: Engines):
    data = engines.mj_kinematics(engines.mj.key("half_sitting").qpos)
    for foot in names.FEET:
        ankle, sole = data.site(foot.ankle_ft_site).xpos, data.site(foot.sole_site).xpos
        np.testing.assert_allclose(ankle[:2], sole[:2], atol=1e-9)
        assert ankle[2] - sole[2] == pytest.approx(engines.robot.ankle_height, abs=1e-9)
        assert sole[2] == pytest.approx(0.0, abs=1e-5)
        np.testing.assert_allclose(data.site(foot.sole_site).xmat, np.eye(3).ravel(), atol=1e-5)


def test_quaternion_orders():
    quat_wxyz = np.array([0.9, 0.1, -0.3, 0.2])
    quat_wxyz /= np.linalg.norm(quat_wxyz)
    quat_xyzw = quat_wxyz_to_xyzw(quat_wxyz)
    np.testing.assert_allclose(quat_xyzw, [*quat_wxyz[1:], quat_wxyz[0]])
    np.testing.assert_allclose(quat_xyzw_to_wxyz(quat_xyzw), quat_wxyz)
    rot_mj = np.zeros(9)
    mujoco.mju_quat2Mat(rot_mj, quat_wxyz)
    rot_pin = pin.Quaternion(*quat_wxyz).toRotationMatrix()  # Quaternion(w, x, y, z) constructor
    np.testing.assert_allclose(quat_wxyz_to_rotation(quat_wxyz), rot_mj.reshape(3, 3), atol=1e-12)
    np.testing.assert_allclose(rot_pin, rot_mj.reshape(3, 3), atol=1e-12)


def test_mapping_round_trips(engines: Engines):
    rng = np.random.default_rng(2)
    mapping = engines.mapping
    for _ in range(N_RANDOM):
        qpos, qvel = engines.random_state(rng)
        q = mapping.qpos_to_q(qpos)
        np.testing.assert_allclose(q[3:7], quat_wxyz_to_xyzw(qpos[3:7]))
        np.testing.assert_allclose(mapping.q_to_qpos(q), qpos, atol=1e-15)
        v = mapping.qvel_to_v(qpos, qvel)
        np.testing.assert_allclose(mapping.v_to_qvel(q, v), qvel, atol=1e-12)
    # Batched calls give the same answer as single ones.
    states = [engines.random_state(rng) for _ in range(3)]
    qpos_b = np.array([s[0] for s in states])
    qvel_b = np.array([s[1] for s in states])
    v_b = mapping.qvel_to_v(qpos_b, qvel_b)
    for k in range(3):
        np.testing.assert_allclose(v_b[k], mapping.qvel_to_v(qpos_b[k], qvel_b[k]))


def test_one_state_conversions_equal_the_batched_ones_to_the_bit(engines: Engines):
    """A single state takes a Python-float path (the momentum figures convert every tick's
    state); it must give the batched array code's numbers exactly, so that no reported
    figure depends on which path ran. Quaternions off the unit sphere included."""
    rng = np.random.default_rng(7)
    mapping = engines.mapping
    for k in range(200):
        qpos, qvel = engines.random_state(rng)
        qpos[3:7] *= 1.0 + 0.5 * (k % 3 - 1)  # norms 0.5, 1, 1.5
        qvel *= 10.0 ** rng.uniform(-3, 2)
        batched = mapping.qvel_to_v(qpos[None], qvel[None])[0]
        assert np.array_equal(mapping.qvel_to_v(qpos, qvel), batched)
        assert np.array_equal(mapping.qpos_to_q(qpos), mapping.qpos_to_q(qpos[None])[0])
        assert np.array_equal(
            quat_wxyz_to_rotation(qpos[3:7]), quat_wxyz_to_rotation(qpos[None, 3:7])[0]
        )


def test_velocity_frames_by_finite_differences(engines: Engines):
    """Integrating qvel in MuJoCo and the mapped v in Pinocchio reaches the same pose."""
    rng = np.random.default_rng(3)
    mapping, dt = engines.mapping, 1e-6
    for _ in range(5):
        qpos, qvel = engines.random_state(rng)
        next_qpos = qpos.copy()
        mujoco.mj_integratePos(engines.mj, next_qpos, qvel, dt)
        v_dt = mapping.qvel_to_v(qpos, qvel) * dt
        next_q = pin.integrate(engines.pin, mapping.qpos_to_q(qpos), v_dt)
        np.testing.assert_allclose(mapping.q_to_qpos(next_q), next_qpos, atol=1e-12)


def test_sole_velocity_agrees(engines: Engines):
    rng = np.random.default_rng(4)
    model, pdata, mapping = engines.pin, engines.pdata, engines.mapping
    for _ in range(N_RANDOM):
        qpos, qvel = engines.random_state(rng)
        data = engines.data
        data.qpos[:], data.qvel[:] = qpos, qvel
        mujoco.mj_forward(engines.mj, data)
        q, v = mapping.qpos_to_q(qpos), mapping.qvel_to_v(qpos, qvel)
        pin.forwardKinematics(model, pdata, q, v)
        pin.updateFramePlacements(model, pdata)
        for foot in names.FEET:
            twist_mj = np.zeros(6)  # [angular, linear], world axes at the site
            site = data.site(foot.sole_site).id
            mujoco.mj_objectVelocity(engines.mj, data, mujoco.mjtObj.mjOBJ_SITE, site, twist_mj, 0)
            twist_pin = pin.getFrameVelocity(
                model, pdata, model.getFrameId(foot.sole_site), pin.LOCAL_WORLD_ALIGNED
            )
            np.testing.assert_allclose(twist_pin.angular, twist_mj[:3], atol=1e-9)
            np.testing.assert_allclose(twist_pin.linear, twist_mj[3:], atol=1e-9)


def test_velocity_limits_reach_pinocchio(engines: Engines):
    model = engines.pin
    for joint, limit in zip(engines.robot.joint_names, engines.robot.velocity_limits, strict=True):
        assert model.velocityLimit[model.joints[model.getJointId(joint)].idx_v] == limit
        assert 0 < limit < 20


def test_urdf_conversion_is_cached_by_content(tmp_path):
    from hrpstop.robots.talos import talos_config
    from hrpstop.robots.urdf_loader import convert_urdf

    config = talos_config()
    first = convert_urdf(config, tmp_path)
    stamp = first.stat().st_mtime_ns
    assert convert_urdf(config, tmp_path) == first
    assert first.stat().st_mtime_ns == stamp  # reused, not rewritten
    assert [p.name for p in tmp_path.iterdir()] == [first.name]  # no temporary left behind
    lighter = dataclasses.replace(config, ankle_height=config.ankle_height + 0.001)
    assert convert_urdf(lighter, tmp_path) != first


def test_missing_example_robot_data_is_a_robot_error(monkeypatch, tmp_path):
    from hrpstop.robots import talos

    monkeypatch.setattr(talos, "_ERD_SUBDIR", tmp_path / "nowhere")
    monkeypatch.delenv("EXAMPLE_ROBOT_DATA_DIR", raising=False)
    with pytest.raises(RobotError, match="talos_data was not found"):
        talos.example_robot_data_dir()


@pytest.mark.parametrize("name", ["kairo", "talos"])
def test_every_robot_geom_is_in_a_group_the_viewer_draws(name):
    from hrpstop.robots.loading import mujoco_model
    from hrpstop.robots.registry import get_robot

    model = mujoco_model(get_robot(name))
    robot_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    assert robot_geoms
    assert all(int(model.geom_group[g]) <= 2 for g in robot_geoms)  # MuJoCo draws 0-2 by default
