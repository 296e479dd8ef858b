"""Push recovery by stepping (control/step_adjustment.py): the rule, then in MuJoCo."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hrpstop.control.step_adjustment import (
    StepAdjustment,
    StepAdjustmentParams,
    recovery_offset,
)
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.errors import ConfigError
from hrpstop.pattern.gait import straight_walk
from hrpstop.robots.registry import get_robot
from hrpstop.runs.walk import walk_params_for

OMEGA = 3.57  # [1/s] kairo's


@pytest.fixture(scope="module")
def kairo_plan():
    return straight_walk(walk_params_for(get_robot("kairo"), 6))


def _adjuster(**kw) -> StepAdjustment:
    """kairo's rule with its reach 20 mm inside the sole: the numbers below are worked
    for that geometry (the default reach, the sole's edges, is tested in MuJoCo)."""
    params = StepAdjustmentParams(**{"reach_margin": 0.02, **kw})
    return StepAdjustment(get_robot("kairo").sole, OMEGA, params)


def _check(adj, plan, t, error_fwd_left, zmp=None):
    """check() in single support of step 3 (left swings, right stands at x = 0.6)."""
    support = plan.support_pose(3)
    zmp = np.array([support.x, support.y]) if zmp is None else zmp
    ref = np.array([0.6, -0.05])
    still = np.zeros(2)  # [m/s]: the DCM is the CoM
    return adj.check(
        plan, t, {"left": True, "right": False}, ref + np.asarray(error_fwd_left), still,
        ref, still, zmp,
    )  # fmt: skip


def test_recovery_offset_is_zero_inside_the_reach_and_grows_beyond_it():
    assert recovery_offset(0.03, 0.05, 0.02, 3.0) == 0.0
    assert recovery_offset(-0.02, 0.05, 0.02, 3.0) == 0.0
    assert recovery_offset(0.07, 0.05, 0.02, 3.0) == pytest.approx(0.05 + 0.02 * 3.0)
    assert recovery_offset(-0.03, 0.05, 0.02, 3.0) == pytest.approx(-0.02 - 0.01 * 3.0)


def test_an_error_within_the_ankles_reach_moves_nothing(kairo_plan):
    adj = _adjuster()
    t = kairo_plan.steps[3].liftoff_time + 0.2
    assert _check(adj, kairo_plan, t, (0.0, 0.0)) is None
    assert _check(adj, kairo_plan, t, (0.5 * adj.front, 0.5 * adj.half)) is None
    assert adj.adjustments == []


def test_a_forward_error_moves_the_step_forward_lands_it_sooner_and_closes(kairo_plan):
    adj = _adjuster()
    step = kairo_plan.steps[3]
    t = step.liftoff_time + 0.24  # 0.56 s before the planned landing
    e = 0.8 * adj.front  # [m] beyond 0.75 of the forward reach (the ZMP at the sole point)
    new = _check(adj, kairo_plan, t, (e, 0.0))
    assert new is not None
    moved = new.steps[3]
    reach = 0.75 * adj.front
    growth = math.exp(OMEGA * 0.3)  # the recovery time: it lands 0.3 s from now
    assert moved.landing_time == pytest.approx(t + 0.3)
    assert moved.target.x - step.target.x == pytest.approx(reach + (e - reach) * growth)
    assert moved.target.y == pytest.approx(step.target.y)
    # Then a stop: the right foot closes alongside at the gait's width, nothing after it.
    assert len(new.steps) == 5
    closing = new.steps[4]
    assert closing.foot == "right"
    assert closing.target.x == pytest.approx(moved.target.x)
    assert moved.target.y - closing.target.y == pytest.approx(step.target.y - (-0.08))
    assert closing.liftoff_time == pytest.approx(moved.landing_time + 0.1)
    assert len(adj.adjustments) == 1
    # 50 ms on, the same error asks for 3 mm less (the landing is 0.25 s off now): under
    # min_change, nothing moves. A larger one moves the step again, from its original
    # target.
    assert _check(adj, new, t + 0.05, (e, 0.0)) is None
    e2 = 0.85 * adj.front
    again = _check(adj, new, t + 0.05, (e2, 0.0))
    assert again.steps[3].target.x - step.target.x == pytest.approx(
        reach + (e2 - reach) * math.exp(OMEGA * 0.25)
    )
    assert _check(adj, again, t + 0.07, (0.9 * adj.front, 0.0)) is None  # 20 ms: too soon
    # A larger error is met as far as the leg reaches: 0.35 m ahead of the standing foot.
    far = _check(_adjuster(), kairo_plan, t, (0.9 * adj.front, 0.0))
    assert far.steps[3].target.x - kairo_plan.support_pose(3).x == pytest.approx(0.35)


def test_a_push_toward_the_standing_foot_keeps_the_target_and_lands_sooner(kairo_plan):
    adj = _adjuster()
    step = kairo_plan.steps[3]
    t = step.liftoff_time + 0.2
    new = _check(adj, kairo_plan, t, (0.0, -0.9 * adj.half))  # to the right: the left
    assert new is not None  # foot cannot cross the right one
    assert new.steps[3].target == step.target
    assert new.steps[3].landing_time == pytest.approx(t + 0.3)


def test_no_move_in_double_support_or_just_before_the_landing(kairo_plan):
    adj = _adjuster()
    big = (0.5, 0.3)
    between = kairo_plan.steps[3].landing_time + 0.05  # double support
    assert _check(adj, kairo_plan, between, big) is None
    late = kairo_plan.steps[3].landing_time - 0.05  # under min_time
    assert _check(adj, kairo_plan, late, big) is None


def test_bad_parameters_are_refused_with_the_valid_values():
    with pytest.raises(ConfigError, match="valid: \\['stop', 'continue'\\]"):
        StepAdjustmentParams(after="jump")
    with pytest.raises(ConfigError, match="min_width"):
        StepAdjustmentParams(min_width=0.5, max_width=0.4)
    with pytest.raises(ConfigError, match="recovery_time"):
        StepAdjustmentParams(min_time=0.5, recovery_time=0.3)
    with pytest.raises(ConfigError, match="needs stabilizer=True"):
        WalkingConfig(step_adjustment=True, stabilizer=False)


def test_a_20_n_s_side_push_is_survived_by_stepping_and_falls_without():
    """kairo, 20 N s to the left at 0.3 of step 3's swing (the left foot swings)."""
    from hrpstop.robustness.push import push_walk

    stepped = push_walk("kairo", 20.0, 90.0, step_adjustment=True)
    assert not stepped["fell"]
    assert stepped["moves"] and stepped["moves"][0]["offset"][1] > 0.02  # [m] wider
    assert stepped["max_foot_tilt"] < 5.0  # [deg]
    # Negative control: the same push, the step as planned.
    planned = push_walk("kairo", 20.0, 90.0, step_adjustment=False)
    assert planned["fell"]
    assert planned["moves"] == []


def test_small_soles_walk_undisturbed_without_a_move():
    """G1's 6 cm soles: the undisturbed DCM error (up to 18 mm sideways) is within three
    quarters of the sole's reach (30 mm), so the option leaves the walk alone. Negative
    control: measured against the stabilizer's box (20 mm inside the edges, 10 mm of
    reach), as until 2026-12-18, the same walk moves a step in its first single support."""
    from pathlib import Path

    from hrpstop.runs.walk import run_walk

    g1 = str(Path(__file__).resolve().parents[1] / "models" / "g1" / "g1.toml")
    summary, _ = run_walk(g1, 2, WalkingConfig(step_adjustment=True))
    assert summary["step_adjustments"] == []
    assert not summary["failed"]
    assert 0.2 < summary["step_adjustment_peak_reach"] < 0.75  # the DCM error is seen
    box = StepAdjustmentParams(reach_margin=0.02)
    moved, _ = run_walk(g1, 2, WalkingConfig(step_adjustment=True, step_adjustment_params=box))
    assert moved["step_adjustments"]
    assert moved["step_adjustment_peak_reach"] > 0.75


def test_a_reach_margin_that_leaves_no_sole_is_refused():
    with pytest.raises(ConfigError, match=r"reach_margin=0\.1 m leaves no sole"):
        StepAdjustment(get_robot("kairo").sole, OMEGA, StepAdjustmentParams(reach_margin=0.1))
    with pytest.raises(ConfigError, match="reach_margin"):
        StepAdjustmentParams(reach_margin=-0.01)


def test_a_stop_row_says_how_often_the_push_recovery_moved_its_steps():
    """G1's map3d stop commanded at the lift-off of step 4: the stop's own DCM error passes
    three quarters of the reach, and the option moves a step (docs/balance.md, "Push
    recovery by stepping"). Its row says so; without the option it says 0."""
    from pathlib import Path

    from hrpstop.runs.spec import StopTrigger, TrialSpec
    from hrpstop.runs.trial import run_trial

    g1 = str(Path(__file__).resolve().parents[1] / "models" / "g1" / "g1.toml")

    def row(on: bool) -> dict:
        spec = TrialSpec(
            robot=g1, n_steps=8, method="map3d", trigger=StopTrigger(tc=0.0, step=4),
            controller=WalkingConfig(step_adjustment=on),
        )  # fmt: skip
        return run_trial(spec, []).result.to_row()

    assert row(True)["steps_moved"] >= 1
    assert row(False)["steps_moved"] == 0
