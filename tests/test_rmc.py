"""Resolved Momentum Control: momentum, limits, angular-momentum task (issue 13)."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from conftest import standing_ik

from hrpstop.control.ik_interface import FootTarget, IkGains
from hrpstop.control.kinematic_structure import (
    support_chain_joints,
    trunk_joints,
    upper_body_joints,
)
from hrpstop.control.momentum import centroidal_angular_momentum, centroidal_momentum
from hrpstop.control.walking_config import half_sitting_configuration
from hrpstop.control.wholebody import WholeBodyIK
from hrpstop.errors import ConfigError, HrpstopError
from hrpstop.robots import loading
from hrpstop.robots.registry import get_robot

DT = 0.005


@pytest.fixture(scope="module")
def kairo():
    return get_robot("kairo")


@pytest.fixture(scope="module")
def pin_model(kairo):
    return loading.pinocchio_model(kairo)


def _soles(robot):
    return [f.sole_site for f in robot.feet]


def _fd_momentum(model, q, v, eps=1e-6):
    """(P, L) about the CoM from finite differences of every body's placement along v."""
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    before = [pin.SE3(m) for m in data.oMi]
    com = pin.centerOfMass(model, data, q)
    q2 = pin.integrate(model, q, eps * v)
    pin.forwardKinematics(model, data, q2)
    after = [pin.SE3(m) for m in data.oMi]
    p_tot, l_tot = np.zeros(3), np.zeros(3)
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        m0, m1 = before[j], after[j]
        c0 = m0.act(inertia.lever)  # body CoM in world
        c1 = m1.act(inertia.lever)
        c_dot = (c1 - c0) / eps
        omega = m0.rotation @ pin.log3(m0.rotation.T @ m1.rotation) / eps  # world
        inertia_world = m0.rotation @ inertia.inertia @ m0.rotation.T
        p_tot += inertia.mass * c_dot
        l_tot += inertia_world @ omega + inertia.mass * np.cross(c0 - com, c_dot)
    return np.concatenate([p_tot, l_tot])


def test_centroidal_momentum_matches_finite_differences(kairo, pin_model):
    rng = np.random.default_rng(3)
    q = pin.integrate(
        pin_model, half_sitting_configuration(kairo, pin_model), rng.normal(0, 0.2, pin_model.nv)
    )
    v = rng.normal(0, 1.0, pin_model.nv)
    fd = _fd_momentum(pin_model, q, v)
    h = centroidal_momentum(pin_model, pin_model.createData(), q, v)
    np.testing.assert_allclose(h, fd, atol=1e-4 * max(1.0, np.abs(fd).max()))
    np.testing.assert_allclose(
        centroidal_angular_momentum(pin_model, pin_model.createData(), q, v), fd[3:], atol=1e-4
    )
    # The IK's own A_G gives the same momentum (same layout: base twist in the base frame).
    ik = WholeBodyIK(kairo, pin_model, q)
    ik.update()
    np.testing.assert_allclose(ik.momentum_matrix() @ v, fd, atol=1e-4 * np.abs(fd).max())
    # Negative control: the base velocity taken in the world frame (MuJoCo's layout)
    # is a different motion, and the check sees it.
    v_world = v.copy()
    v_world[:3] = pin.Quaternion(q[3:7]).toRotationMatrix().T @ v[:3]
    assert np.abs(ik.momentum_matrix() @ v_world - fd).max() > 1e-2


def test_ik_solution_realises_the_momentum_reference(kairo, pin_model):
    """The solved v's momentum (by finite differences) is the selected reference."""
    ik, targets = standing_ik(
        kairo,
        pin_model,
        IkGains(
            free_angular_momentum=False, angular_momentum_weight=30.0, linear_momentum_weight=100.0
        ),
    )
    com_rate = np.array([0.1, -0.05, 0.0])
    l_ref = np.array([0.3, -0.2, 0.1])
    moving = dataclasses.replace(
        targets, com_velocity_in_world=com_rate, angular_momentum_in_world=l_ref
    )
    q0 = ik.q.copy()
    res = ik.solve(moving, DT)
    fd = _fd_momentum(pin_model, q0, res.v)
    com_err_rate = ik.gains.com * 0.0  # the standing CoM error is ~0 after converge
    np.testing.assert_allclose(fd[:3] / ik.mass, com_rate + com_err_rate, atol=2e-3)
    np.testing.assert_allclose(fd[3:], l_ref, atol=0.05)
    assert res.foot_task_residual < 1e-7


def test_upper_body_comes_from_the_tree_not_the_names(kairo, pin_model):
    upper = upper_body_joints(pin_model, _soles(kairo))
    legs = {pin_model.names[j] for j in support_chain_joints(pin_model, _soles(kairo))}
    assert len(legs) == 12 and not legs & set(upper)
    assert set(upper) | legs == set(kairo.joint_names)
    assert set(trunk_joints(pin_model, _soles(kairo))) == {"chest_yaw", "chest_pitch"}
    # Rename every joint: the structure still finds the same joints by position.
    renamed = pin.Model(pin_model)
    for j in range(2, renamed.njoints):
        renamed.names[j] = f"j{j}"
    by_id = [f"j{pin_model.getJointId(n)}" for n in upper]
    assert list(upper_body_joints(renamed, _soles(kairo))) == by_id


def test_talos_upper_body(pin_model):
    talos = get_robot("talos")
    model = loading.pinocchio_model(talos)
    upper = upper_body_joints(model, _soles(talos))
    assert len(upper) == 18 and all(n.startswith(("torso", "head", "arm")) for n in upper)


def _knee_limited(robot, upper_knee):
    limits = [
        (lo, upper_knee) if "knee" in name else (lo, hi)
        for name, (lo, hi) in zip(robot.joint_names, robot.position_limits, strict=True)
    ]
    return dataclasses.replace(robot, position_limits=tuple(limits))


def test_a_target_beyond_a_joint_limit_is_met_as_closely_as_the_limit_allows(kairo, pin_model):
    knee = kairo.joint_names.index("left_knee")
    knee_limit = kairo.half_sitting[knee] + 0.15  # [rad], tighter than the real 2.6 rad
    robot = _knee_limited(kairo, knee_limit)
    gains = IkGains(limit_margin=0.0)
    # Free reference: lower the CoM slowly with the real limits; read the CoM height
    # at which the knee reaches knee_limit (the lowest the tight limit allows).
    ik_free, targets = standing_ik(kairo, pin_model, gains)
    z0 = targets.com_in_world[2]
    zs, knees = [], []
    for z in np.linspace(z0, z0 - 0.15, 600):
        ik_free.solve(
            dataclasses.replace(targets, com_in_world=np.array([*targets.com_in_world[:2], z])), DT
        )
        ik_free.update()
        zs.append(ik_free.com()[2])
        knees.append(ik_free.joint_angles()[knee])
    assert max(knees) > knee_limit + 0.1  # the deep target needs far more knee than allowed
    z_lowest = float(np.interp(knee_limit, knees, zs))
    # Limited IK, deep target in one go.
    ik, _ = standing_ik(robot, pin_model, gains)
    deep = dataclasses.replace(
        targets, com_in_world=np.array([*targets.com_in_world[:2], z0 - 0.15])
    )
    feet0 = {s: ik.foot_pose(s).translation.copy() for s in ("left", "right")}
    worst_residual = 0.0
    for _ in range(400):
        res = ik.solve(deep, DT)
        worst_residual = max(worst_residual, res.foot_task_residual)
        lo, hi = np.asarray(robot.position_limits).T
        assert np.all(res.joint_angles >= lo - 1e-9) and np.all(res.joint_angles <= hi + 1e-9)
        assert np.all(np.abs(res.joint_velocities) <= np.asarray(robot.velocity_limits) + 1e-9)
    ik.update()
    assert "left_knee" in res.limited_joints
    assert ik.joint_angles()[knee] == pytest.approx(knee_limit, abs=1e-3)
    # As low as the limit allows (within 2 mm; leaning the chest can buy a little more).
    assert ik.com()[2] < z_lowest + 2e-3
    assert ik.com()[2] > z0 - 0.15 + 0.02  # and it did not reach the forbidden target
    # The feet held throughout.
    assert worst_residual < 1e-7
    for s in ("left", "right"):
        # The 0.1 mm target; what is left (≈10 µm) is the first-order step's
        # curvature error, which the foot feedback corrects.
        np.testing.assert_allclose(ik.foot_pose(s).translation, feet0[s], atol=1e-4)
    # Negative control: the old pseudo-inverse clips the knee after integration and
    # lets the feet move.
    old, _ = standing_ik(robot, pin_model, IkGains(solver="pinv", free_angular_momentum=True))
    residuals = [old.solve(deep, DT).foot_task_residual for _ in range(400)]
    old.update()
    drift = max(np.linalg.norm(old.foot_pose(s).translation - feet0[s]) for s in ("left", "right"))
    assert max(residuals) > 1e-4 or drift > 1e-3


def test_unreachable_feet_are_relaxed_and_reported(kairo, pin_model):
    ik, targets = standing_ik(kairo, pin_model)
    far = dict(targets.feet)
    pose = far["right"].pose_xyz_yaw.copy()
    pose[0] += 1.5  # [m], beyond the leg's reach
    far["right"] = FootTarget(pose, np.zeros(4))
    relaxed = False
    for _ in range(200):
        res = ik.solve(dataclasses.replace(targets, feet=far), DT)
        relaxed |= res.feet_relaxed
        lo, hi = np.asarray(kairo.position_limits).T
        assert np.all(res.joint_angles >= lo - 1e-9) and np.all(res.joint_angles <= hi + 1e-9)
    assert relaxed and res.foot_task_residual > 1e-4


def _lift_behind(robot, model, swinging):
    """Stand on the left foot and lift the right 0.12 m back and 0.06 m up over 1 s.

    Returns (base height change [m], largest upper-body joint move from half-sitting
    [rad], largest reported foot-task residual [m], left sole drift [m]).
    """
    ik, targets = standing_ik(robot, model, IkGains(limit_margin=0.0))
    z0 = ik.q[2]
    left0 = ik.foot_pose("left").translation.copy()
    start = targets.feet["right"].pose_xyz_yaw.copy()
    worst = 0.0
    for k in range(300):
        s = min(k / 200, 1.0)
        pose = start + np.array([-0.12 * s, 0.0, 0.06 * s, 0.0])
        rate = np.array([-0.12, 0.0, 0.06, 0.0]) / (200 * DT) if k < 200 else np.zeros(4)
        feet = {"left": targets.feet["left"], "right": FootTarget(pose, rate, swinging=swinging)}
        res = ik.solve(dataclasses.replace(targets, feet=feet), DT)
        worst = max(worst, res.foot_task_residual)
        lo, hi = np.asarray(robot.position_limits).T
        assert np.all(res.joint_angles >= lo - 1e-9) and np.all(res.joint_angles <= hi + 1e-9)
    ik.update()
    upper = [robot.joint_names.index(n) for n in ik.upper_body]
    hs = np.asarray(robot.half_sitting)
    move = float(np.max(np.abs(ik.joint_angles()[upper] - hs[upper])))
    drift = float(np.linalg.norm(ik.foot_pose("left").translation - left0))
    return float(ik.q[2] - z0), move, worst, drift


def test_a_swing_foot_yields_to_its_own_legs_limit_and_the_body_stays(kairo, pin_model):
    # The free lift: kairo's ankle has the range for it; the foot is met exactly.
    dz_free, move_free, res_free, _ = _lift_behind(kairo, pin_model, swinging=True)
    assert res_free < 1e-7
    # The right ankle pitch held to ±0.05 rad about half-sitting: the lift cannot be
    # met with the sole flat. A swinging foot yields: the body moves as in the free
    # lift, the standing foot holds, and the swing foot's error is reported.
    ankle = kairo.joint_names.index("right_ankle_pitch")
    hs = kairo.half_sitting[ankle]
    limits = list(kairo.position_limits)
    limits[ankle] = (hs - 0.05, hs + 0.05)
    tight = dataclasses.replace(kairo, position_limits=tuple(limits))
    dz, move, residual, drift = _lift_behind(tight, pin_model, swinging=True)
    assert abs(dz - dz_free) < 0.01  # [m]
    assert move < move_free + 0.05  # [rad]
    assert drift < 1e-4  # [m]
    assert residual > 1e-3  # [m], the swing foot gave way, and says so
    # Negative control: the same foot held as hard as a standing one raises the
    # body and swings the upper body to keep it exact.
    dz_hard, move_hard, residual_hard, _ = _lift_behind(tight, pin_model, swinging=False)
    assert residual_hard < 1e-6
    assert dz_hard - dz_free > 0.02 or move_hard > move_free + 0.5


def _swing_angular_momentum(robot, model, gains):
    """RMS |L| [N m s] while the right foot swings forward and back, standing on the left."""
    ik, targets = standing_ik(robot, model, gains)
    start = targets.feet["right"].pose_xyz_yaw.copy()
    ls = []
    for k in range(400):
        t = k * DT
        w = 2 * np.pi  # [rad/s], one swing cycle per second
        pose = start + np.array([0.15 * np.sin(w * t), 0.0, 0.04 * (1 - np.cos(w * t)), 0.0])
        rate = np.array([0.15 * w * np.cos(w * t), 0.0, 0.04 * w * np.sin(w * t), 0.0])
        feet = {"left": targets.feet["left"], "right": FootTarget(pose, rate)}
        res = ik.solve(dataclasses.replace(targets, feet=feet), DT)
        assert res.foot_task_residual < 1e-7
        ls.append(ik.data.Ag[3:] @ res.v)
    return float(np.sqrt(np.mean(np.sum(np.square(ls), axis=1))))


def test_angular_momentum_task_reduces_the_swing_leg_momentum(kairo, pin_model):
    on = IkGains(
        free_angular_momentum=False,
        angular_momentum_weight=30.0,
        linear_momentum_weight=100.0,
        waist_weight=100.0,
    )
    free = dataclasses.replace(on, free_angular_momentum=True)
    no_l_rows = dataclasses.replace(on, momentum_selection=(1, 1, 1, 0, 0, 0))
    l_on = _swing_angular_momentum(kairo, pin_model, on)
    l_free = _swing_angular_momentum(kairo, pin_model, free)
    l_unselected = _swing_angular_momentum(kairo, pin_model, no_l_rows)
    assert l_free > 0.3  # the swinging leg has real angular momentum to remove
    assert l_on < 0.5 * l_free
    assert l_unselected == pytest.approx(l_free, rel=1e-6)  # S drops the L rows too


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"momentum_selection": (1, 1, 1)}, "3 entries; valid: 6"),
        ({"momentum_selection": (1, 1, 1, -1, 0, 0)}, ">= 0"),
        ({"solver": "lstsq"}, "valid: ['qp', 'pinv']"),
        ({"qp_backend": "cvxopt"}, "valid:"),
        ({"angular_momentum_weight": -1.0}, ">= 0"),
        ({"limit_gain": 0.0}, "> 0"),
    ],
)
def test_bad_gains_are_refused(kwargs, words):
    with pytest.raises(ConfigError) as info:
        IkGains(**kwargs)
    assert isinstance(info.value, HrpstopError)
    assert words in str(info.value)


@pytest.mark.parametrize("backend", ["daqp", "proxsuite"])
def test_ik_survives_deepcopy_and_pickle(kairo, pin_model, backend):
    """Controller snapshots deep-copy the IK (sweeps restart trials from them)."""
    import copy
    import pickle

    ik, targets = standing_ik(kairo, pin_model, IkGains(qp_backend=backend))
    twin = copy.deepcopy(ik)
    pickle.dumps(ik._qp)
    moving = dataclasses.replace(targets, com_velocity_in_world=np.array([0.1, 0.0, 0.0]))
    np.testing.assert_allclose(twin.solve(moving, DT).v, ik.solve(moving, DT).v, atol=1e-6)
