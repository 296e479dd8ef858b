"""Swing feet, whole-body IK and walking in MuJoCo."""

import numpy as np
import pinocchio as pin
import pytest

from hrpstop.control.swing import FootTrajectory
from hrpstop.control.walking import WalkingController
from hrpstop.control.walking_config import WalkingConfig, half_sitting_configuration
from hrpstop.control.wholebody import WholeBodyIK
from hrpstop.pattern.gait import WalkParams, straight_walk
from hrpstop.robots import loading
from hrpstop.robots.registry import get_robot
from hrpstop.runs.walk import run_plan, walk_params_for
from hrpstop.viz.rerun_observer import RerunObserver


@pytest.fixture(scope="module")
def kairo():
    return get_robot("kairo")


@pytest.fixture(scope="module")
def pin_model(kairo):
    return loading.pinocchio_model(kairo)


def test_nominal_swing_starts_and_lands_at_rest():
    traj = FootTrajectory(np.array([0.0, 0.1, 0.0, 0.0]))
    traj.add_swing(1.0, 1.8, np.array([0.4, 0.1, 0.0, 0.2]), height=0.05)
    for t in (1.0, 1.8):
        _, rate = traj.sample(t)
        np.testing.assert_allclose(rate, 0.0, atol=1e-12)
    mid, _ = traj.sample(1.4)
    assert mid[2] == pytest.approx(0.05) and mid[0] == pytest.approx(0.2)
    end, _ = traj.sample(5.0)
    np.testing.assert_allclose(end, [0.4, 0.1, 0.0, 0.2])


def test_replan_keeps_position_and_velocity_continuous():
    traj = FootTrajectory(np.array([0.0, -0.1, 0.0, 0.0]))
    traj.add_swing(0.0, 0.8, np.array([0.4, -0.1, 0.0, 0.0]), height=0.04)
    before_p, before_v = traj.sample(0.3)
    traj.replan(0.3, 0.6, np.array([0.25, -0.1, 0.0, 0.0]))
    after_p, after_v = traj.sample(0.3 + 1e-9)
    np.testing.assert_allclose(after_p, before_p, atol=1e-7)
    np.testing.assert_allclose(after_v, before_v, atol=1e-6)
    land, rate = traj.sample(0.6)
    np.testing.assert_allclose(land, [0.25, -0.1, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(rate, 0.0, atol=1e-12)
    assert np.all(np.array([traj.sample(t)[0][2] for t in np.linspace(0.3, 0.6, 40)]) >= 0.0)


def test_ik_jacobians_match_finite_differences(kairo, pin_model):
    rng = np.random.default_rng(3)
    ik = WholeBodyIK(kairo, pin_model, half_sitting_configuration(kairo, pin_model))
    q0 = pin.integrate(pin_model, ik.q, rng.normal(0, 0.1, pin_model.nv))
    ik.update(q0)
    j_com, j_foot = ik.com_jacobian(), ik.foot_jacobian("left")
    c0, f0 = ik.com(), ik.foot_pose("left").translation.copy()
    eps = 1e-6
    for i in rng.choice(pin_model.nv, 8, replace=False):
        dv = np.zeros(pin_model.nv)
        dv[i] = eps
        ik.update(pin.integrate(pin_model, q0, dv))
        np.testing.assert_allclose((ik.com() - c0) / eps, j_com[:, i], atol=1e-5)
        np.testing.assert_allclose(
            (ik.foot_pose("left").translation - f0) / eps, j_foot[:3, i], atol=1e-5
        )


def test_ik_tracks_the_pattern_kinematically(kairo, pin_model):
    plan = straight_walk(walk_params_for(kairo, 3))
    wc = WalkingController(kairo, pin_model, plan)
    worst = 0.0
    for _ in range(int(plan.end_time / wc.dt)):
        out = wc.tick()
        wc.ik.update()
        worst = max(worst, np.linalg.norm(wc.ik.com() - out.com_target_in_world))
        for side in ("left", "right"):
            err = wc.ik.foot_pose(side).translation - out.feet[side].pose_xyz_yaw[:3]
            worst = max(worst, np.linalg.norm(err))
    assert worst < 0.01


def test_short_walk_in_mujoco_does_not_fall_and_keeps_the_zmp_inside(kairo):
    plan = straight_walk(walk_params_for(kairo, 3))
    summary, trace = run_plan(kairo, plan)
    assert summary["stabilizer"]
    assert not summary["fell"], summary["fall_reason"]
    end = plan.feet_before_step(len(plan.steps))
    assert summary["distance"] == pytest.approx(0.6, abs=0.02)
    com = trace.arrays()["com_measured"][-1]
    assert abs(com[0] - end["left"].x) < 0.02
    assert summary["min_support_margin"] > 0.0


def test_open_loop_walk_does_not_fall(kairo):
    # Without the stabilizer the robot still walks, but the measured ZMP touches the
    # sole edge at lift-off (about -0.2 mm); the bound fails if it really leaves it.
    plan = straight_walk(walk_params_for(kairo, 3))
    summary, _ = run_plan(kairo, plan, WalkingConfig(stabilizer=False))
    assert not summary["stabilizer"]
    assert not summary["fell"], summary["fall_reason"]
    assert summary["min_support_margin"] > -0.002


def test_a_walk_that_cannot_work_falls(kairo):
    # Same controller, an impossible gait: 0.5 m steps in 0.3 s. The fall detector must fire.
    params = WalkParams(
        step_length=0.5,
        single_support=0.3,
        double_support=0.05,
        step_width=kairo.gait.step_width,
        n_steps=4,
    )
    summary, _ = run_plan(kairo, straight_walk(params))
    assert summary["fell"]


def test_walk_is_deterministic(kairo):
    plan = straight_walk(walk_params_for(kairo, 1))
    _, a = run_plan(kairo, plan, duration=1.5)
    _, b = run_plan(kairo, plan, duration=1.5)
    assert np.array_equal(np.asarray(a.qpos), np.asarray(b.qpos))


def test_recording_holds_the_trial_entities(kairo, tmp_path):
    from hrpstop.viz.recording import recorded_entities

    path = tmp_path / "walk.rrd"
    run_plan(
        kairo,
        straight_walk(walk_params_for(kairo, 1)),
        duration=1.0,
        observers=[RerunObserver(str(path))],
    )
    entities = recorded_entities(path)
    for name in (
        "world/zmp/measured",
        "world/zmp/reference",
        "world/zmp/predicted",
        "world/support_polygon",
        "world/com/measured",
        "world/feet/left",
        "plots/zmp_x/measured",
        "world/robot/waist",
    ):
        assert name in entities
    assert not list(tmp_path.glob(".*partial"))


def test_replan_speed_ratio_flags_a_late_short_step(kairo, pin_model):
    plan = straight_walk(walk_params_for(kairo, 5))
    wc = WalkingController(kairo, pin_model, plan)
    t_cmd = plan.time_at(3, 0.7)  # 0.1 s before the planned landing
    while wc.generator.time < t_cmd:
        wc.tick()
    same = wc.replan_speed_ratio(plan.with_stop(3, 0.2, 0.8))
    back = wc.replan_speed_ratio(plan.with_stop(3, -0.1, 0.75))
    assert same < 1.0 < back
    # early in the swing the same back step is within the limits
    wc2 = WalkingController(kairo, pin_model, plan)
    while wc2.generator.time < plan.time_at(3, 0.1):
        wc2.tick()
    assert wc2.replan_speed_ratio(plan.with_stop(3, -0.1, 0.9)) < 1.0


def test_fast_measurement_equals_the_sensing_module(kairo, pin_model):
    from hrpstop.sim.sensing import convex_hull
    from hrpstop.sim.simulator import Simulator

    plan = straight_walk(walk_params_for(kairo, 2))
    wc = WalkingController(kairo, pin_model, plan)
    sim = Simulator(kairo)
    sim.reset(wc.initial_q)
    seen_single = seen_double = False
    for _ in range(int(plan.end_time / wc.dt)):
        out = wc.tick()
        sim.step(out.ik.joint_angles, out.ik.joint_velocities)
        fast, ref = sim._feet_fast(), sim._reference_feet()
        for a, b in zip(fast, ref, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-12, equal_nan=True)
        contact = fast[2]
        seen_single |= contact.sum() == 1
        seen_double |= contact.all()
        if contact.any():
            poly = sim.measure().support_polygon_in_world
            expected = convex_hull(fast[3][contact].reshape(-1, 2))
            np.testing.assert_allclose(np.sort(poly, axis=0), np.sort(expected, axis=0), atol=1e-12)
    assert seen_single and seen_double


def test_replan_right_after_liftoff_still_lifts_the_foot():
    traj = FootTrajectory(np.array([0.0, -0.1, 0.0, 0.0]))
    traj.add_swing(0.0, 0.8, np.array([0.4, -0.1, 0.0, 0.0]), height=0.04)
    p0, v0 = traj.sample(0.02)
    traj.replan(0.02, 1.2, np.array([-0.2, -0.1, 0.0, 0.0]), lift_height=0.04)
    p1, v1 = traj.sample(0.02 + 1e-9)
    np.testing.assert_allclose(p1, p0, atol=1e-7)
    np.testing.assert_allclose(v1, v0, atol=1e-5)
    peak = max(traj.sample(t)[0][2] for t in np.linspace(0.02, 1.2, 200))
    assert 0.03 < peak < 0.06


def test_a_stored_config_repr_matches_its_config_across_added_fields():
    """The report's "made with another controller" check (experiments/map_validation.py):
    a field added later with its default does not make an older file's controller
    another one; any field that differs does."""
    from hrpstop.control.walking_config import WalkingConfig, config_matches

    old = (
        "WalkingConfig(lift_height=0.04, preview=None, stabilizer=True, stabilizer_gains=None, "
        "landing=True, touchdown_timing=True, ik_gains=None, com_source='estimate', "
        "anchor_on_plan=True, deflection=False, early_contact=True, early_contact_phase=0.8, "
        "momentum_feedforward=True, ramp_feedforward=True)"
    )  # written before step_adjustment existed
    # step_adjustment came later, off; its default is on since: the old file is the
    # controller without it.
    assert config_matches(old, WalkingConfig(step_adjustment=False))
    assert not config_matches(old, WalkingConfig())
    assert not config_matches(old.replace("ramp_feedforward=True", "ramp_feedforward=False"),
                              WalkingConfig(step_adjustment=False))  # fmt: skip
    assert config_matches(
        repr(WalkingConfig(deflection="planned")), WalkingConfig(deflection="planned")
    )
    assert not config_matches("WalkingConfig(no_such_field=1)", WalkingConfig())
