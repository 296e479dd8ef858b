"""Footstep plans, their ZMP reference, the phase clock and stop edits."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hrpstop import ConfigError, PlanError
from hrpstop.pattern.gait import FootPose, FootstepPlan, Step, WalkParams, straight_walk
from hrpstop.pattern.reference import ZmpReference


def test_default_walk_matches_the_paper():
    p = WalkParams()
    assert (p.step_length, p.single_support, p.double_support) == (0.2, 0.8, 0.1)
    plan = straight_walk(p)
    assert plan.left_start.y == pytest.approx(0.095) and plan.right_start.y == pytest.approx(-0.095)
    # alternating feet, 0.2 m from the support foot, and a closing step
    feet = [s.foot for s in plan.steps]
    assert all(a != b for a, b in itertools.pairwise(feet))
    for i, step in enumerate(plan.steps[:-1]):
        forward, lateral = plan.support_pose(i).relative(step.target)
        assert forward == pytest.approx(0.2) and abs(lateral) == pytest.approx(0.19)
    assert plan.support_pose(len(plan.steps) - 1).relative(plan.steps[-1].target)[0] == 0.0


def test_reference_is_constant_in_single_support_and_linear_in_double():
    plan = straight_walk()
    ref = plan.zmp_reference()
    s0, s1 = plan.steps[0], plan.steps[1]
    ts = np.linspace(s0.liftoff_time, s0.landing_time, 17)
    np.testing.assert_allclose(ref.sample(ts), np.tile(plan.support_pose(0).xy, (17, 1)))
    mid_ds = 0.5 * (s0.landing_time + s1.liftoff_time)
    np.testing.assert_allclose(
        ref.sample(mid_ds), 0.5 * (plan.support_pose(0).xy + plan.support_pose(1).xy), atol=1e-12
    )
    end = plan.feet_before_step(len(plan.steps))
    np.testing.assert_allclose(
        ref.sample(plan.end_time + 5), 0.5 * (end["left"].xy + end["right"].xy)
    )


def test_phase_clock_measures_time_since_single_support_began():
    plan = straight_walk(WalkParams(n_steps=4))
    phase = plan.phase_at(2.9)
    assert phase.kind == "single" and phase.step_index == 2
    assert phase.tc == pytest.approx(0.2)
    assert phase.support_foot == "left"
    ds = plan.phase_at(plan.steps[1].landing_time + 0.05)
    assert ds.kind == "double" and ds.tc == pytest.approx(0.85) and ds.support_foot is None
    assert plan.phase_at(0.1).kind == "rest"
    assert plan.phase_at(plan.end_time + 1).kind == "rest"
    assert plan.time_at(2, 0.2) == pytest.approx(2.9)


def test_stop_edit_lands_at_s1_then_closes():
    plan = straight_walk(WalkParams(n_steps=4))
    stopped = plan.with_stop(2, s1=0.1, ts1=0.6)
    mod, close = stopped.steps[2], stopped.steps[3]
    support = plan.support_pose(2)
    assert support.relative(mod.target) == pytest.approx((0.1, -0.19))
    assert mod.landing_time == pytest.approx(plan.steps[2].liftoff_time + 0.6)
    assert close.foot == "left" and close.target.x == pytest.approx(mod.target.x)
    assert close.liftoff_time == pytest.approx(mod.landing_time + 0.1)
    assert close.landing_time == pytest.approx(close.liftoff_time + 0.8)
    ref = stopped.zmp_reference()
    # single support continues on the support foot until the modified landing, then
    # the ZMP moves to the new foot, then to between the feet
    np.testing.assert_allclose(ref.sample(mod.landing_time - 1e-3), support.xy, atol=1e-12)
    np.testing.assert_allclose(ref.sample(mod.landing_time + 0.1), mod.target.xy, atol=1e-12)
    np.testing.assert_allclose(ref.sample(stopped.end_time), [mod.target.x, 0.0], atol=1e-12)
    assert len(stopped.steps) == 4


def test_direct_ending_goes_straight_to_the_midpoint():
    plan = straight_walk(WalkParams(n_steps=4))
    stopped = plan.with_stop(2, s1=0.1, ts1=0.8, ending="direct")
    assert len(stopped.steps) == 3
    ref = stopped.zmp_reference()
    land = stopped.steps[-1]
    support = plan.support_pose(2)
    np.testing.assert_allclose(
        ref.sample(land.landing_time + 0.1), 0.5 * (support.xy + land.target.xy), atol=1e-12
    )
    with pytest.raises(ConfigError, match="ending"):
        plan.with_stop(2, 0.1, 0.8, ending="hop")


def test_general_footstep_edit():
    plan = straight_walk(WalkParams(n_steps=4))
    s = plan.steps[3]
    turned = plan.with_steps(
        3, [Step(s.foot, FootPose(0.5, 0.1, 0.3), s.liftoff_time, s.landing_time)]
    )
    assert len(turned.steps) == 4 and turned.steps[3].target.yaw == 0.3
    np.testing.assert_allclose(turned.zmp_reference().sample(0.0), plan.zmp_reference().sample(0.0))


def test_overlapping_or_backwards_times_raise():
    left, right = FootPose(0, 0.095), FootPose(0, -0.095)
    with pytest.raises(PlanError, match="lifts off"):
        FootstepPlan(
            left,
            right,
            (
                Step("right", FootPose(0.2, -0.095), 1.0, 1.8),
                Step("left", FootPose(0.4, 0.095), 1.7, 2.5),
            ),
        )
    with pytest.raises(PlanError, match="land after"):
        Step("right", FootPose(0.2, -0.095), 1.0, 0.9)
    with pytest.raises(PlanError, match="strictly increase"):
        ZmpReference(np.array([0.0, 1.0, 0.5]), np.zeros((3, 2)))
    with pytest.raises(PlanError, match="foot"):
        Step("middle", FootPose(0, 0), 0.0, 1.0)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("single_support", 0.0),
        ("double_support", -0.1),
        ("step_width", float("nan")),
        ("n_steps", -1),
        ("first_swing", "up"),
    ],
)
def test_bad_walk_params(field, value):
    with pytest.raises(ConfigError, match=field):
        WalkParams(**{field: value})


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(1, 6),
    length=st.floats(-0.2, 0.35),
    ss=st.floats(0.3, 1.2),
    ds=st.floats(0.05, 0.4),
    t=st.floats(0.0, 20.0),
)
def test_random_plans_are_consistent(n, length, ss, ds, t):
    plan = straight_walk(
        WalkParams(step_length=length, single_support=ss, double_support=ds, n_steps=n)
    )
    ref = plan.zmp_reference()
    phase = plan.phase_at(t)
    p = ref.sample(t)
    feet = plan.feet_before_step(len(plan.steps))
    # the reference never leaves the hull of the footholds' x range
    xs = [plan.left_start.x, plan.right_start.x] + [s.target.x for s in plan.steps]
    assert min(xs) - 1e-12 <= p[0] <= max(xs) + 1e-12
    if phase.kind == "single":
        np.testing.assert_allclose(p, plan.support_pose(phase.step_index).xy, atol=1e-12)
        assert 0 <= phase.tc < ss + 1e-9
    if phase.kind == "double":
        assert ss - 1e-9 <= phase.tc < ss + ds + 1e-9
    assert plan.end_time == pytest.approx(plan.steps[-1].landing_time + plan.final_transfer)
    assert feet["left"].x == pytest.approx(feet["right"].x)
