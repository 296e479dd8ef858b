"""Online criteria: exact on non-steady walks (brute force), equal to the map on the steady one."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hrpstop import MapError, PlanError
from hrpstop.maps.brute import brute_force_cell
from hrpstop.maps.build import MapBuilder
from hrpstop.maps.config import MapConfig
from hrpstop.maps.online import OnlineCriteria, decide_stop
from hrpstop.pattern.gait import FootPose, FootstepPlan, Step, WalkParams, straight_walk
from hrpstop.pattern.generator import PatternGenerator
from hrpstop.pattern.preview import PreviewGains, PreviewParams

CFG = MapConfig()
FIXTURE_OK = [HealthCheck.function_scoped_fixture]


@pytest.fixture(scope="module")
def gains():
    return PreviewGains.from_params(CFG.controller)


@pytest.fixture(scope="module")
def builder():
    return MapBuilder(CFG)


@pytest.fixture(scope="module")
def cmap(builder):
    return builder.build()


@pytest.fixture(scope="module")
def online():
    return OnlineCriteria(CFG)


def generator_at(gains, plan, step_index, tc):
    gen = PatternGenerator(gains, plan.zmp_reference())
    gen.run(round((plan.steps[step_index].liftoff_time + tc) / gains.params.dt))
    return gen


def turning_plan(yaw_step=0.12, n=6, length=0.18, width=0.19):
    left, right = FootPose(0.0, width / 2), FootPose(0.0, -width / 2)
    feet = {"left": left, "right": right}
    t, foot, steps = 0.9, "right", []
    for i in range(n + 1):
        support = feet["left" if foot == "right" else "right"]
        lateral = width if foot == "left" else -width
        yaw = yaw_step if i < n else 0.0
        target = support.offset(length if i < n else 0.0, lateral, yaw)
        steps.append(Step(foot, target, t, t + 0.8))
        feet[foot] = target
        t += 0.9
        foot = "left" if foot == "right" else "right"
    return FootstepPlan(left, right, tuple(steps), start_transfer_time=0.5, final_transfer=0.1)


def modified_plan():
    plan = straight_walk(WalkParams(n_steps=8))
    # step 3 was already shortened and slowed by an earlier modification
    s = plan.steps[3]
    support = plan.support_pose(3)
    short = Step(s.foot, support.offset(0.1, -0.19 if s.foot == "right" else 0.19),
                 s.liftoff_time, s.landing_time + 0.15)  # fmt: skip
    rest = []
    feet = plan.feet_before_step(3)
    feet[s.foot] = short.target
    t = short.landing_time + 0.1
    foot = "left" if s.foot == "right" else "right"
    for i in range(5):
        sup = feet["left" if foot == "right" else "right"]
        target = sup.offset(0.2 if i < 4 else 0.0, 0.19 if foot == "left" else -0.19)
        rest.append(Step(foot, target, t, t + 0.8))
        feet[foot] = target
        t += 0.9
        foot = "left" if foot == "right" else "right"
    return plan.with_steps(3, [short, *rest])


PLANS = {
    "short_narrow": (straight_walk(WalkParams(n_steps=7, step_length=0.15, step_width=0.17)), 3),
    "turning": (turning_plan(), 3),
    "modified": (modified_plan(), 4),
}


def test_matches_the_map_on_the_steady_walk(builder, cmap, online, gains):
    plan, j = builder.walk.plan, builder.walk.command_step
    for tc in (0.0, 0.1, 0.2, 0.245, 0.3, 0.5, 0.8):
        gen = generator_at(gains, plan, j, tc)
        adm = online.admissible_set(gen, plan, j, full=True)
        i = cmap.tc_index(tc)
        np.testing.assert_allclose(adm.y_vmax, cmap.y_vmax[i], atol=1e-12)
        np.testing.assert_array_equal(adm.y_ok, cmap.y_mask[i])
        lo = np.maximum(cmap.x_lo[i], cmap.s1[0])
        hi = np.minimum(cmap.x_hi[i], cmap.s1[-1])
        outside = ~(lo <= hi)  # the whole interval lies beyond the s1 span
        lo[outside] = hi[outside] = np.nan
        np.testing.assert_allclose(adm.x_lo, lo, atol=1e-12)
        np.testing.assert_allclose(adm.x_hi, hi, atol=1e-12)
        d_on = decide_stop(online, gen, plan, j, t_f=cmap.t_f, s1_request=0.15)
        d_map = decide_stop(cmap, gen, plan, j, s1_request=0.15)
        assert d_on.admissible == d_map.admissible
        assert d_on.s1 == d_map.s1 and d_on.s1_nearest == d_map.s1_nearest
        assert d_on.ts1 == pytest.approx(d_map.ts1, abs=1e-9)
        assert d_on.rule == d_map.rule and d_on.source == "online" and d_map.source == "map3d"
        # without a t_f the online rule takes the better of max/min(T_s1): same here
        assert decide_stop(online, gen, plan, j).s1 == d_map.s1


@settings(max_examples=12, deadline=None, suppress_health_check=FIXTURE_OK)
@given(
    which=st.sampled_from(sorted(PLANS)),
    tc_ticks=st.integers(0, 159),
    lead=st.integers(1, 320),
    where=st.floats(0.0, 1.0),
    near=st.sampled_from([None, "lo", "hi"]),
    delta=st.floats(-1e-4, 1e-4),
)
def test_exact_on_non_steady_walks(online, gains, which, tc_ticks, lead, where, near, delta):
    plan, j = PLANS[which]
    tc = tc_ticks * CFG.dt
    gen = generator_at(gains, plan, j, tc)
    adm = online.admissible_set(gen, plan, j, full=True)
    lo, hi = adm.x_lo[lead], adm.x_hi[lead]
    if near is None or math.isnan(lo):
        s1 = -0.2 + 0.5 * where
    else:
        s1 = float((lo if near == "lo" else hi) + delta)
        if abs(delta) < 1e-7 or not -0.2 <= s1 <= 0.3:
            return
    ts1 = float(adm.ts1[lead])
    ref = brute_force_cell(CFG, plan, j, tc, ts1, s1, gains=gains)
    inside = (not math.isnan(lo)) and lo <= s1 <= hi
    assert inside == ref.admissible_x
    assert bool(adm.y_ok[lead]) == ref.admissible_y
    assert adm.y_vmax[lead] == pytest.approx(ref.v_max_y, abs=1e-9)


def test_differs_from_the_map_off_the_steady_walk(cmap, online, gains):
    plan, j = PLANS["short_narrow"]
    gen = generator_at(gains, plan, j, 0.4)
    adm = online.admissible_set(gen, plan, j)
    i = cmap.tc_index(0.4)
    assert np.nanmax(np.abs(adm.y_vmax - cmap.y_vmax[i])) > 1e-3
    d = decide_stop(online, gen, plan, j)
    assert d.admissible
    stop = plan.with_stop(j, d.s1, d.ts1)
    assert stop.steps[j].landing_time == pytest.approx(plan.steps[j].liftoff_time + d.ts1)
    ref = brute_force_cell(CFG, plan, j, 0.4, round(d.ts1 / CFG.dt) * CFG.dt, d.s1, gains=gains)
    assert ref.admissible_x and ref.admissible_y


def test_deciding_twice_gives_the_same_decision(online, gains, builder):
    # The cost is a benchmark figure (hrpstop bench --only maps: online_criteria_ms).
    plan, j = builder.walk.plan, builder.walk.command_step
    gen = generator_at(gains, plan, j, 0.3)
    first = decide_stop(online, gen, plan, j)
    assert decide_stop(online, gen, plan, j).to_dict() == first.to_dict()


def test_bad_calls_are_refused(online, gains, cmap, builder):
    plan, j = builder.walk.plan, builder.walk.command_step
    gen = generator_at(gains, plan, j, 0.85)  # double support
    with pytest.raises(PlanError, match="single support"):
        decide_stop(online, gen, plan, j)
    with pytest.raises(PlanError):
        decide_stop(online, gen, plan, 99)
    other = PreviewGains.from_params(PreviewParams(com_height=0.7))
    gen2 = generator_at(other, plan, j, 0.3)
    with pytest.raises(MapError):
        decide_stop(online, gen2, plan, j)
    with pytest.raises(MapError):
        decide_stop(cmap, gen2, plan, j)


def test_direct_ending_online_is_exact(gains):
    cfg = dataclasses.replace(CFG, ending="direct")
    crit = OnlineCriteria(cfg)
    plan, j = PLANS["turning"]
    gen = generator_at(gains, plan, j, 0.3)
    adm = crit.admissible_set(gen, plan, j, full=True)
    k = int(np.flatnonzero(~np.isnan(adm.x_lo))[len(np.flatnonzero(~np.isnan(adm.x_lo))) // 2])
    s1 = float(adm.x_lo[k] + 2e-5)
    ref = brute_force_cell(cfg, plan, j, 0.3, float(adm.ts1[k]), s1, gains=gains)
    assert ref.admissible_x
    ref = brute_force_cell(cfg, plan, j, 0.3, float(adm.ts1[k]), s1 - 4e-5, gains=gains)
    assert not ref.admissible_x
