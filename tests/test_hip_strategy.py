"""The hip strategy (control/hip_strategy.py): the rule, the IK's request, then in MuJoCo."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import standing_ik

from hrpstop.constants import GRAVITY
from hrpstop.control.hip_strategy import HipStrategy, HipStrategyParams, upper_body_inertia
from hrpstop.control.ik_interface import FootTarget, IkGains, WholeBodyTargets
from hrpstop.control.walking_config import WalkingConfig, half_sitting_configuration
from hrpstop.errors import ConfigError
from hrpstop.robots import loading
from hrpstop.robots.registry import get_robot

DT = 0.005
MASS = 58.0  # [kg]


@pytest.fixture(scope="module")
def kairo():
    return get_robot("kairo")


def _hip(kairo, **kw) -> HipStrategy:
    return HipStrategy(kairo.sole, MASS, (4.0, 3.4), DT, HipStrategyParams(**kw))


FOOT = np.array([0.6, -0.08, 0.0])  # the standing foot (x, y, yaw)


def _at(dx: float, dy: float) -> np.ndarray:
    """A ZMP (dx, dy) [m] from the standing foot's ankle, world frame."""
    return FOOT[:2] + np.array([dx, dy])


def test_the_excess_is_the_zmp_beyond_the_sole_in_world(kairo):
    hip = _hip(kairo)
    half = 0.5 * kairo.sole.width
    np.testing.assert_array_equal(hip.excess(FOOT[:2], FOOT), [0.0, 0.0])
    np.testing.assert_allclose(hip.excess(_at(0.0, -half - 0.01), FOOT), [0.0, -0.01])
    # A foot turned 90 degrees: its width lies along world x.
    turned = np.array([0.0, 0.0, np.pi / 2])
    np.testing.assert_allclose(hip.excess(np.array([half + 0.02, 0.0]), turned), [0.02, 0.0],
                               atol=1e-12)  # fmt: skip


def test_only_an_edge_the_measured_zmp_is_on_counts(kairo):
    """The ankle is saturated on an edge only while the measured ZMP is within 5 mm of it:
    a desired ZMP beyond the outer edge with the CoP 24 mm inside asks nothing."""
    hip = _hip(kairo)
    half = 0.5 * kairo.sole.width
    desired = _at(0.0, -half - 0.01)
    inside = _at(0.0, -half + 0.024)
    on_edge = _at(0.0, -half + 0.002)
    np.testing.assert_array_equal(hip.excess(desired, FOOT, inside), [0.0, 0.0])
    np.testing.assert_allclose(hip.excess(desired, FOOT, on_edge), [0.0, -0.01])
    # The other edge does not count for this one.
    np.testing.assert_array_equal(hip.excess(desired, FOOT, _at(0.0, half - 0.002)), [0.0, 0.0])
    # No measured ZMP (a foot in the air): nothing.
    np.testing.assert_array_equal(hip.excess(desired, FOOT, np.full(2, np.nan)), [0.0, 0.0])


def test_a_zmp_beyond_the_outer_edge_asks_the_momentum_that_moves_the_cmp_out(kairo):
    """e_y < 0 (beyond the right edge): L_x grows (CMP_y = p_y - L̇_x / (m g) moves out);
    e_x > 0 (beyond the toe): L_y grows (CMP_x = p_x + L̇_y / (m g))."""
    hip = _hip(kairo)
    edge = 0.5 * kairo.sole.width
    hip.update(_at(0.0, -edge - 0.01), FOOT)
    assert hip.engaged
    # L̇_x = -m g e_y = 5.7 N m, under the 20 N m bound: one tick of it.
    np.testing.assert_allclose(hip.momentum_in_world, [DT * MASS * GRAVITY * 0.01, 0.0, 0.0])
    hip = _hip(kairo)
    hip.update(_at(kairo.sole.ankle_to_toe + 0.1, 0.0), FOOT)
    np.testing.assert_allclose(hip.momentum_in_world, [0.0, DT * 20.0, 0.0])  # the rate bound
    for _ in range(200):
        hip.update(_at(kairo.sole.ankle_to_toe + 0.1, 0.0), FOOT)
    # The travel bound: L braked back to 0 with the upper body turned 0.1 rad (I_y 3.4).
    assert hip.momentum_in_world[1] == pytest.approx(0.0)
    assert hip.travel[1] == pytest.approx(0.34, abs=0.01)  # [N m s²]
    # A heavy upper body (100 kg m²) meets the momentum bound first [N m s].
    heavy = HipStrategy(kairo.sole, MASS, (100.0, 100.0), DT)
    for _ in range(200):
        heavy.update(_at(kairo.sole.ankle_to_toe + 0.1, 0.0), FOOT)
    assert heavy.momentum_in_world[1] == pytest.approx(3.0)


def test_inside_the_sole_or_in_double_support_nothing_is_asked(kairo):
    hip = _hip(kairo)
    hip.update(_at(0.05, 0.03), FOOT)
    hip.update(_at(0.0, -0.5), None)  # both feet stand
    assert not hip.engaged
    np.testing.assert_array_equal(hip.momentum_in_world, np.zeros(3))


def test_the_travel_bound_brakes_the_momentum_before_it_is_reached(kairo):
    """With the upper body turned 0.09 rad (H = 0.09 I), L = 2 N m s would stop beyond
    0.1 rad: it is braked at the largest rate although the ZMP is still beyond the sole."""
    hip = _hip(kairo)
    hip.momentum_in_world = np.array([2.0, 0.0, 0.0])
    hip.travel = np.array([0.09 * 4.0, 0.0])  # [N m s²], I_x = 4 kg m²
    hip.engaged = True
    hip.update(_at(0.0, -0.2), FOOT)
    assert hip.momentum_in_world[0] == pytest.approx(2.0 - DT * 20.0)
    # Negative control: not turned yet, the same L keeps growing.
    hip.momentum_in_world = np.array([2.0, 0.0, 0.0])
    hip.travel = np.zeros(2)
    hip.update(_at(0.0, -0.2), FOOT)
    assert hip.momentum_in_world[0] > 2.0
    assert hip.travel[0] == pytest.approx(DT * hip.momentum_in_world[0])  # H = ∫ L dt


def test_the_travel_comes_back_slowly_then_it_lets_go(kairo):
    hip = _hip(kairo)
    hip.update(_at(0.0, -0.1), FOOT)
    hip.momentum_in_world = np.zeros(3)
    hip.travel = np.array([0.2, 0.0])  # where the upper body was left [N m s²]
    hip.update(_at(0.0, 0.0), FOOT)
    # Toward L = -H / T_ret, at most 5 N m per second.
    assert hip.momentum_in_world[0] == pytest.approx(-DT * 5.0)
    assert hip.engaged  # until the travel and L are back to nothing
    hip.momentum_in_world = np.zeros(3)
    hip.travel = np.array([0.001, 0.0])  # under 0.005 rad x 4 kg m²
    hip.update(_at(0.0, 0.0), FOOT)
    assert not hip.engaged
    np.testing.assert_array_equal(hip.travel, np.zeros(2))


def test_the_ik_request_only_while_engaged(kairo):
    hip = _hip(kairo)
    feet = {
        s: FootTarget(np.zeros(4), np.zeros(4), swinging=s == "left") for s in ("left", "right")
    }
    targets = WholeBodyTargets(np.zeros(3), np.zeros(3), feet)
    assert hip.ik_targets(targets) is targets
    hip.update(_at(0.0, -0.1), FOOT)
    asked = hip.ik_targets(targets)
    assert asked.angular_momentum_weight == hip.params.weight
    assert asked.waist_weight == hip.params.waist_weight
    np.testing.assert_array_equal(asked.angular_momentum_in_world, hip.momentum_in_world)
    assert not asked.feet["left"].swinging  # the swing leg does not give way for L


def test_the_ik_tracks_an_angular_momentum_asked_for_one_tick(kairo):
    """L free in the gains; the per-tick weight makes the IK realise the reference."""
    ik, targets = standing_ik(kairo, loading.pinocchio_model(kairo), IkGains(), DT)
    l_ref = np.array([1.0, 0.0, 0.0])  # [N m s]
    asked = dataclasses.replace(
        targets, angular_momentum_in_world=l_ref, angular_momentum_weight=300.0, waist_weight=1.0
    )
    q0 = ik.q.copy()
    res = ik.solve(asked, DT)
    ik.update(q0)
    np.testing.assert_allclose((ik.momentum_matrix() @ res.v)[3:], l_ref, atol=0.05)
    # Negative control: the same reference with the gains' weights (L free) is ignored.
    ik.q = q0.copy()
    res = ik.solve(dataclasses.replace(targets, angular_momentum_in_world=l_ref), DT)
    ik.update(q0)
    assert abs((ik.momentum_matrix() @ res.v)[3]) < 0.1


def test_the_upper_body_inertia_is_a_fraction_of_the_whole_robots(kairo):
    import pinocchio as pin

    model = loading.pinocchio_model(kairo)
    q = half_sitting_configuration(kairo, model)
    inertia = upper_body_inertia(model, q, [f.sole_site for f in kairo.feet])
    assert np.all(np.linalg.eigvalsh(inertia) > 0)
    data = model.createData()
    pin.ccrba(model, data, q, np.zeros(model.nv))
    whole = data.Ig.inertia  # the locked robot about its CoM
    assert 0.1 < inertia[0, 0] / whole[0, 0] < 1.0
    assert 0.1 < inertia[1, 1] / whole[1, 1] < 1.0


def test_bad_settings_are_refused_with_the_reason(kairo):
    with pytest.raises(ConfigError, match="needs stabilizer=True"):
        WalkingConfig(hip_strategy=True, stabilizer=False)
    with pytest.raises(ConfigError, match="max_tilt"):
        HipStrategyParams(max_tilt=0.0)
    model = loading.pinocchio_model(kairo)
    q = half_sitting_configuration(kairo, model)
    with pytest.raises(ConfigError, match="valid: the 'qp' IK"):
        HipStrategy.for_robot(kairo, model, q, DT, "pinv")


def test_an_undisturbed_walk_is_unchanged():
    """kairo's desired ZMP stays in its soles: the strategy never engages, the walk is the
    same to the last digit."""
    from hrpstop.runs.walk import run_walk

    off, _ = run_walk("kairo", 4, WalkingConfig())
    on, _ = run_walk("kairo", 4, WalkingConfig(hip_strategy=True))
    for key in ("min_support_margin", "zmp_error_rms", "max_foot_tilt", "touchdown_error"):
        assert on[key] == off[key], key
    assert on["hip_strategy_time"] == 0.0  # reported, never engaged
    assert off["hip_strategy_time"] is None  # off


def test_a_20_n_s_push_toward_the_standing_foot_is_held_by_the_hip_and_falls_without():
    """kairo, no stepping, 20 N s to the right at 0.3 of step 3's swing (the right foot
    stands): the ankle alone lets the DCM over the sole's edge; the hip strategy holds it."""
    from hrpstop.robustness.push import push_walk

    held = push_walk("kairo", 20.0, -90.0, step_adjustment=False, hip_strategy=True)
    assert not held["fell"]
    assert held["max_foot_tilt"] < 5.0  # [deg]
    # Negative control: the same push without it.
    plain = push_walk("kairo", 20.0, -90.0, step_adjustment=False)
    assert plain["fell"]
