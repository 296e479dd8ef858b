"""The tick-by-tick pattern generator and reference swaps."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hrpstop import PlanError
from hrpstop.pattern.gait import WalkParams, straight_walk
from hrpstop.pattern.generator import PatternGenerator
from hrpstop.pattern.preview import PreviewGains, simulate_batch


@pytest.fixture(scope="module")
def gains() -> PreviewGains:
    return PreviewGains.from_params()


def test_straight_walk_ends_at_rest_over_the_final_support(gains):
    plan = straight_walk(WalkParams(n_steps=6))
    gen = PatternGenerator(gains, plan.zmp_reference())
    out = gen.run(int((plan.end_time + 3.0) / gains.params.dt))
    end = plan.feet_before_step(len(plan.steps))
    mid = 0.5 * (end["left"].xy + end["right"].xy)
    np.testing.assert_allclose(out["com"][-1], mid, atol=1e-5)
    assert np.abs(out["com_velocity"][-1]).max() < 1e-4
    err = np.abs(out["zmp"] - out["zmp_ref"])
    assert err.max() < 0.03  # bounded tracking error on the default gait
    assert err[-100:].max() < 1e-5


def test_paper_fig3_stop_changes_only_the_future(gains):
    plan = straight_walk(WalkParams(n_steps=4))
    dt = gains.params.dt
    k_cmd = round(2.9 / dt)
    n = 1600
    phase = plan.phase_at(2.9)
    assert phase.kind == "single" and phase.step_index == 2
    stopped = plan.with_stop(2, s1=0.1, ts1=0.8)
    base = PatternGenerator(gains, plan.zmp_reference()).run(n)
    gen = PatternGenerator(gains, plan.zmp_reference())
    head = gen.run(k_cmd)
    gen.replace_reference(stopped.zmp_reference())
    tail = gen.run(n - k_cmd)
    zmp = np.concatenate([head["zmp"], tail["zmp"]])
    ref = np.concatenate([head["zmp_ref"], tail["zmp_ref"]])
    com = np.concatenate([head["com"], tail["com"]])
    np.testing.assert_array_equal(com[:k_cmd], base["com"][:k_cmd])
    err_mod = np.abs(zmp[k_cmd:, 0] - ref[k_cmd:, 0]).max()
    err_base = np.abs(base["zmp"][k_cmd:, 0] - base["zmp_ref"][k_cmd:, 0]).max()
    assert err_mod > 2 * err_base
    assert com[-1, 0] == pytest.approx(0.5, abs=1e-3)  # stopped at the shortened step


def test_swap_equals_a_batch_run_resumed_on_the_spliced_reference(gains):
    # Until tick k the preview reads the old plan, from k on the spliced one: a
    # batch run of the old reference for k ticks, resumed from its state on the
    # spliced reference, must give the ticked trajectory exactly.
    plan = straight_walk(WalkParams(n_steps=4))
    stopped = plan.with_stop(2, s1=-0.05, ts1=0.5)
    dt, n = gains.params.dt, gains.f.size
    k = 567
    gen = PatternGenerator(gains, plan.zmp_reference())
    head = gen.run(k)
    gen.replace_reference(stopped.zmp_reference())
    tail = gen.run(900)
    ticked = np.concatenate([head["zmp"], tail["zmp"]])
    old = plan.zmp_reference().sample_ticks(0, k + n + 1, dt).T
    first = simulate_batch(gains, old, k)
    spliced = plan.zmp_reference().spliced(k * dt, stopped.zmp_reference())
    new = spliced.sample_ticks(k, 900 + n + 1, dt).T
    second = simulate_batch(
        gains,
        new,
        900,
        initial_state=first["state"][:, -1],
        initial_prev_state=first["state"][:, -2],
        initial_jerk=first["jerk"][:, -1],
    )
    batch = np.concatenate([first["zmp"][:, 1:], second["zmp"][:, 1:]], axis=1).T
    np.testing.assert_allclose(ticked, batch, atol=1e-12)
    assert np.abs(ticked[k:, 0] - head["zmp"][-1, 0]).max() > 0.05  # the swap did something


def test_predict_matches_what_then_happens(gains):
    plan = straight_walk(WalkParams(n_steps=3))
    gen = PatternGenerator(gains, plan.zmp_reference())
    gen.run(300)
    predicted = gen.predict(200)
    actual = gen.run(200)["zmp"]
    np.testing.assert_allclose(predicted, actual, atol=1e-12)


def test_swap_into_the_past_raises(gains):
    plan = straight_walk()
    gen = PatternGenerator(gains, plan.zmp_reference())
    gen.run(10)
    with pytest.raises(PlanError, match="tick 5"):
        gen.replace_reference(plan.zmp_reference(), at_tick=5)


@settings(max_examples=15, deadline=None)
@given(
    k=st.integers(1, 900),
    s1=st.floats(-0.2, 0.3),
    ts1=st.floats(0.05, 1.6),
)
def test_swaps_never_change_the_past(gains, k, s1, ts1):
    plan = straight_walk(WalkParams(n_steps=3))
    stopped = plan.with_stop(1, s1=s1, ts1=ts1)
    a = PatternGenerator(gains, plan.zmp_reference())
    b = PatternGenerator(gains, plan.zmp_reference())
    ra = a.run(k)
    rb = b.run(k)
    b.replace_reference(stopped.zmp_reference())
    np.testing.assert_array_equal(ra["com"], rb["com"])
    assert np.array_equal(a.controller.state, b.controller.state)
