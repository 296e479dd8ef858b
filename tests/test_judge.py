"""The balance judge: rules, contact hysteresis, and a negative control that must fail."""

import dataclasses

import numpy as np
import pytest

from hrpstop import ConfigError
from hrpstop.constants import GRAVITY
from hrpstop.control.contact import ContactHysteresis
from hrpstop.control.walking import SIDES
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.pattern.gait import straight_walk
from hrpstop.robots.registry import get_robot
from hrpstop.runs.judge import BalanceJudge, FailureRules, judge_plan
from hrpstop.runs.loop import Loop, Observer
from hrpstop.runs.session import Session
from hrpstop.runs.walk import walk_params_for
from hrpstop.sim.disturbances import Disturbance


def test_hysteresis_needs_the_on_threshold_to_touch_down_and_the_off_one_to_lift():
    c = ContactHysteresis(on=50.0, off=20.0)
    c.reset(np.array([0.0, 300.0]))
    assert list(c.state) == [False, True]
    assert c.update(np.array([40.0, 30.0])) == (None, None)  # between the thresholds
    assert c.update(np.array([60.0, 10.0])) == ("touchdown", "liftoff")
    assert c.update(np.array([30.0, 45.0])) == (None, None)
    assert c.update(np.array([np.nan, 45.0])) == ("liftoff", None)  # NaN counts as unloaded


def test_rules_are_checked():
    with pytest.raises(ConfigError, match="unloaded_force"):
        FailureRules(unloaded_force=200.0)
    with pytest.raises(ConfigError, match="touchdown_off"):
        FailureRules(touchdown_off=0.5)
    with pytest.raises(ConfigError):
        ContactHysteresis(on=10.0, off=20.0)


def test_negative_control_a_slipping_walk_fails_without_falling():
    # Floor friction 0.08: kairo keeps walking (no fall by FallCriteria), but its
    # loaded feet slide by more than 10 mm; the judge must call that a failure.
    # (Before the floor was given the geom priority, friction < 1 did nothing at all.)
    kairo = get_robot("kairo")
    plan = straight_walk(walk_params_for(kairo, 2))
    out = judge_plan("kairo", plan, disturbance=Disturbance(friction=0.08))
    assert out["failed"]
    assert out["max_slip"] > 0.010
    assert "slipped" in out["failure_reason"]
    assert "fall" not in out["failure_reason"]


def test_negative_control_a_push_that_topples_is_a_failure():
    kairo = get_robot("kairo")
    plan = straight_walk(walk_params_for(kairo, 1))
    out = judge_plan(
        "kairo", plan, disturbance=Disturbance(push=40.0, push_dir=1.5708, push_time=1.1)
    )
    assert out["failed"]
    assert out["max_foot_tilt"] > 2.0


@pytest.fixture(scope="module")
def nominal_walk():
    kairo = get_robot("kairo")
    return judge_plan("kairo", straight_walk(walk_params_for(kairo, 2)))


def test_a_nominal_walk_passes(nominal_walk):
    # The positive control of the two above: the same judge passes a plain walk.
    out = nominal_walk
    assert not out["failed"], out["failure_reason"]
    assert out["max_foot_tilt"] < 1.0
    assert out["rest_checked"] and out["at_rest"]
    assert out["com_estimation_error_max"] < 0.01
    # Every landing of the plan detected once, its signed error listed in the plan's order.
    assert out["touchdowns"] == len(out["touchdown_errors"]) == 3
    assert max(map(abs, out["touchdown_errors"])) == pytest.approx(out["touchdown_error"])
    assert out["airborne_touchdown_spikes"] == 0


def test_a_nominal_walk_keeps_a_margin(nominal_walk):
    assert nominal_walk["min_support_margin"] > 0.010


def test_an_early_touchdown_late_in_the_swing_is_a_support_foot_for_the_stabilizer():
    # The early-contact rule. Its physics negative control (without it the first
    # landing, 40 ms early, was yanked off and the ZMP ran to the heel: 0.23 mm) is
    # gone since the first landing has a height prior and the CoM the momentum
    # feed-forward: a 2-step walk keeps 38 mm with the rule off (docs/balance.md).
    # What stays testable is the rule itself, on the controller.
    kairo = get_robot("kairo")
    plan = straight_walk(walk_params_for(kairo, 2))
    for early, expected in ((True, False), (False, True)):
        c = Session(kairo, plan, WalkingConfig(early_contact=early)).controller
        step = plan.steps[0]
        late = step.liftoff_time + 0.9 * (step.landing_time - step.liftoff_time)
        early_phase = step.liftoff_time + 0.5 * (step.landing_time - step.liftoff_time)
        c.contact.state[SIDES.index(step.foot)] = True  # the F/T sees the foot down
        assert c._swinging(step.foot, late) is expected
        assert c._swinging(step.foot, early_phase) is True  # mid-swing: a spike, not support


def test_a_foot_in_the_air_when_judging_starts_lifted_off_at_its_planned_lift_off():
    # A sweep judges from the stop command. When the command comes a few ticks after a
    # lift-off, that foot's lift-off chatter (Alexander: 20 N, then 88 N) must count as
    # a bounce, not as the step's landing (it gave touchdown_error 1.185 s, not 0.015 s).
    kairo = get_robot("kairo")
    plan = straight_walk(walk_params_for(kairo, 2))
    session = Session(kairo, plan)
    step = plan.steps[0]
    session.advance_to(step.liftoff_time + 0.05)
    judge = BalanceJudge()
    judge.on_start(Loop(session, [judge]))
    k = SIDES.index(step.foot)
    assert not judge.landings.contact.state[k]  # the foot is in the air
    assert judge.landings.off_since[k] == pytest.approx(step.liftoff_time)
    assert judge.landings.off_since[1 - k] == -np.inf  # the standing foot never lifted


def test_single_support_is_each_step_from_its_lift_off_tick_to_before_its_landing_tick():
    # The ZMP error's phase: a tick at a planned lift-off is in, one at a landing is out, at
    # every step (the plan's times are sums of durations; phase_at(t) alone put kairo's
    # lift-off tick in for steps 0-5 and out for 6-10: the negative control).
    from hrpstop.runs.judge import in_single_support

    plan = straight_walk(walk_params_for(get_robot("kairo"), 10))
    dt = 0.005
    raw = []
    for step in plan.steps:
        lift, land = round(step.liftoff_time / dt) * dt, round(step.landing_time / dt) * dt
        assert in_single_support(plan, lift) and not in_single_support(plan, lift - dt)
        assert in_single_support(plan, land - dt) and not in_single_support(plan, land)
        raw.append(plan.phase_at(lift).kind == "single")
    assert len(set(raw)) == 2  # without the nanosecond, in or out by rounding


class _SpikedFeet(Observer):
    """Hands the judge each measurement, with an F/T spike on one foot in a time window."""

    def __init__(self, judge, side, start, end, force):
        self.judge, self.k, self.window, self.force = judge, SIDES.index(side), (start, end), force

    def on_start(self, loop):
        self.judge.on_start(loop)

    def on_tick(self, loop, out, meas):
        if self.window[0] <= out.time < self.window[1]:
            fz = np.array(meas.normal_force, dtype=float)
            fz[self.k] = max(fz[self.k], self.force)
            meas = dataclasses.replace(meas, normal_force=fz)
        self.judge.on_tick(loop, out, meas)


def _judged_with_spike(start, end, rules=None):
    """kairo's 2-step walk, judged with 0.2 W on the second step's foot over [start, end) [s]."""
    kairo = get_robot("kairo")
    plan = straight_walk(walk_params_for(kairo, 2))
    session = Session(kairo, plan)
    step = plan.steps[1]
    judge = BalanceJudge(rules)
    spike = 0.2 * GRAVITY * kairo.mass
    observer = _SpikedFeet(judge, step.foot, start, end, spike)
    Loop(session, [observer]).run(max_ticks=round((step.landing_time + 0.3) / session.dt))
    return judge, step


def test_an_ft_spike_with_the_sole_in_the_air_is_not_the_touchdown():
    # A re-plan can jerk a swinging foot so that its sensor reads 0.1 W of the foot's own
    # inertia (an L-task step-back: 60 N with the sole 18.8 mm up). The judge took that
    # for the landing, ignored the real one, and reported touchdown_error 1.595 s.
    plan = straight_walk(walk_params_for(get_robot("kairo"), 2))
    step = plan.steps[1]
    mid = 0.5 * (step.liftoff_time + step.landing_time)
    judge, _ = _judged_with_spike(mid, mid + 0.02)  # 20 ms in mid-swing
    assert judge.landings.airborne_spikes == 1
    landed = [a for _, a, p in judge.landings.touchdowns if p == step.landing_time]
    assert len(landed) == 1 and abs(landed[0] - step.landing_time) <= 0.03, (
        judge.landings.touchdowns
    )
    # Without the contact check (the F/T alone), the spike is the landing.
    blind, _ = _judged_with_spike(mid, mid + 0.02, FailureRules(touchdown_contact=False))
    assert [a for _, a, p in blind.landings.touchdowns if p == step.landing_time] == [
        pytest.approx(mid)
    ]
    # Negative control: the same 20 ms spike as the foot comes down is the touchdown
    # (the contact check rejects only a foot that touches nothing).
    judge, _ = _judged_with_spike(step.landing_time - 0.01, step.landing_time + 0.01)
    assert judge.landings.airborne_spikes == 0
    assert any(p == step.landing_time for _, _, p in judge.landings.touchdowns)


def test_a_landing_on_a_platform_is_a_touchdown():
    # The contact check asks for a contact with anything not of the robot, not with the
    # floor geom: kairo's 0.3 m steps land on a 5 mm platform (a geom of its own) that
    # starts between its standing toes (x = 0.158 m) and its first landing's heel
    # (0.241 m). A check against the floor geom alone would find no landing. (10 mm
    # topples kairo, whose controller does not know the platform.)
    kairo = get_robot("kairo")
    params = dataclasses.replace(walk_params_for(kairo, 2), step_length=0.3)
    plan = straight_walk(params)
    session = Session(kairo, plan, disturbance=Disturbance(step_height=0.005, step_at=0.2))
    judge = BalanceJudge()
    Loop(session, [judge]).run(max_ticks=round((plan.end_time + 0.3) / session.dt))
    out = judge.summary()
    assert out["touchdowns"] == 3 and out["missed_touchdowns"] == 0, out
    assert out["airborne_touchdown_spikes"] == 0
    # The controller does not know the platform: the first foot meets it 110 ms early,
    # and the next two, raised by what that landing taught, 75 and 35 ms late.
    assert all(abs(e) < 0.2 for e in out["touchdown_errors"]), out["touchdown_errors"]
    assert np.all(_sole_bottoms_z(session, judge) > 0.004)  # both feet stand on the platform


def test_a_step_down_lands_late_on_the_lower_floor():
    # A step down of 3 mm (the robot starts on a platform ending at x = 0.2 m, between its
    # standing toes and its first landing's heel): the first foot keeps descending past its
    # planned landing until its F/T sensor sees the lower floor, and lands 70 ms late; the
    # next two, lowered by what it taught, land early. Without the step (a negative
    # step_height did nothing until 8c40b90) the first landing is 15 ms early and the feet
    # end on the floor plane.
    kairo = get_robot("kairo")
    params = dataclasses.replace(walk_params_for(kairo, 2), step_length=0.3)
    plan = straight_walk(params)
    session = Session(kairo, plan, disturbance=Disturbance(step_height=-0.003, step_at=0.2))
    assert session.sim.measure().in_contact.tolist() == [True, True]  # on the platform
    judge = BalanceJudge()
    Loop(session, [judge]).run(max_ticks=round((plan.end_time + 0.3) / session.dt))
    out = judge.summary()
    assert out["touchdowns"] == 3 and out["missed_touchdowns"] == 0, out
    assert out["touchdown_errors"][0] > 0.04, out["touchdown_errors"]
    assert np.all(_sole_bottoms_z(session, judge) < -0.002)  # both feet on the lower floor
    assert not judge.fell


def _sole_bottoms_z(session, judge):
    """Height of each sole box's bottom face [m] (the soles are flat to within 0.2°)."""
    model, data = session.sim.model, session.sim.data
    return data.geom_xpos[judge._sole_geom][:, 2] - model.geom_size[judge._sole_geom][:, 2]
