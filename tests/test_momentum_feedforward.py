"""The angular-momentum feed-forward: its map is the IK's response, and in MuJoCo it helps."""

import numpy as np
import pytest

from hrpstop.control.momentum_feedforward import ik_angular_momentum
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.pattern.gait import straight_walk
from hrpstop.robots import get_robot
from hrpstop.runs.judge import judge_plan
from hrpstop.runs.session import Session
from hrpstop.runs.walk import walk_params_for

FF = WalkingConfig(momentum_feedforward=True)
NO_FF = WalkingConfig(momentum_feedforward=False)


@pytest.fixture(scope="module")
def controller():
    kairo = get_robot("kairo")
    plan = straight_walk(walk_params_for(kairo, 2))
    return Session(kairo, plan, FF).controller


def test_the_map_predicts_the_ik_momentum_of_a_combined_motion(controller):
    # The map is built from unit solves; a combined motion must superpose (the IK is
    # linear in its task velocities away from the joint limits).
    ff, ik = controller.momentum_ff, controller.ik
    com_v, left_v, right_v = np.array([0.2, -0.05, 0]), np.array([-0.2, 0.03, 0]), np.zeros(3)
    standing, dt = controller.standing_targets, controller.dt
    rest = ik_angular_momentum(ik, standing, dt, np.zeros(3), {})
    measured = ik_angular_momentum(ik, standing, dt, com_v, {"left": left_v}) - rest
    predicted = ff.k_map @ np.r_[com_v[:2], left_v[:2], right_v[:2]]
    assert np.linalg.norm(predicted) > 0.5  # [N m s]: a real signal, not zeros
    np.testing.assert_allclose(measured, predicted, atol=0.02 * np.linalg.norm(predicted))


def test_the_map_has_the_physical_signs(controller):
    # A body moving forward over still feet pitches the legs: L_y > 0 per unit CoM
    # x velocity; a foot swung forward under a still CoM: L_y < 0 (kairo: +6.5, -3.3).
    k = controller.momentum_ff.k_map
    assert k[1, 0] > 1.0 and k[1, 2] < -1.0 and k[1, 4] < -1.0
    assert k[0, 1] < -1.0  # and the lateral counterpart: L_x < 0 per unit CoM y velocity


def test_the_ik_posture_is_left_as_it_was(controller):
    q = controller.ik.q.copy()
    ik_angular_momentum(controller.ik, controller.standing_targets, 0.005, np.ones(3), {})
    np.testing.assert_array_equal(controller.ik.q, q)


def test_the_prediction_follows_a_plan_swap():
    # A stop in mid-swing (a shorter step landing sooner) changes the swing foot's
    # deceleration: the predicted δ from the swap on must be the new plan's.
    kairo = get_robot("kairo")
    plan = straight_walk(walk_params_for(kairo, 4))
    controller = Session(kairo, plan, FF).controller
    step = plan.steps[1]
    t_mid = step.liftoff_time + 0.3 * (step.landing_time - step.liftoff_time)
    while controller.generator.time < t_mid:
        controller.tick()
    ff, gen = controller.momentum_ff, controller.generator
    old = ff.window(gen.tick).copy()
    stop = plan.with_stop(1, 0.05, 0.7 * (step.landing_time - step.liftoff_time))
    controller.replace_plan(stop)
    new = ff.window(gen.tick)
    assert ff._start == gen.tick
    assert np.abs(new - old).max() > 2e-3  # [m]
    # And it is what a controller built on the stop plan from the start predicts for
    # the same feet: recomputing now gives the same window.
    ff.plan(gen, controller.feet, stop.end_time)
    np.testing.assert_allclose(ff.window(gen.tick), new)


@pytest.fixture(scope="module")
def walks():
    kairo = get_robot("kairo")
    plan = straight_walk(walk_params_for(kairo, 4))
    return judge_plan("kairo", plan, FF), judge_plan("kairo", plan, NO_FF)


def test_in_mujoco_the_feedforward_brings_the_zmp_to_the_reference(walks):
    # Physics, with its negative control: the same 4-step walk without the
    # feed-forward tracks the reference ZMP worse and keeps less support margin.
    on, off = walks
    assert not on["failed"], on["failure_reason"]
    assert on["zmp_error_rms"] < off["zmp_error_rms"] - 0.004  # [m]
    assert on["min_support_margin"] > off["min_support_margin"]
    assert on["min_support_margin"] > 0.02  # [m]
