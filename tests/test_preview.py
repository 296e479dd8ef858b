"""Behaviour of the cart-table preview controller (paper eq. 1)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hrpstop import ConfigError, HrpstopError
from hrpstop.pattern.preview import PreviewController, PreviewGains, PreviewParams, simulate_batch


@pytest.fixture(scope="module")
def gains() -> PreviewGains:
    return PreviewGains.from_params()


def test_closed_loop_is_stable(gains):
    assert gains.spectral_radius < 1.0
    assert np.all(np.abs(np.linalg.eigvals(gains.closed_loop)) < 1.0)


def test_preview_gains_decay_within_horizon(gains):
    f = np.abs(gains.f)
    peak = f.max()
    assert f[-1] < 0.01 * peak
    # and they really decay: the tail is far below the head
    assert f[-20:].max() < 0.05 * f[:20].max()


def test_defaults_match_the_paper(gains):
    p = gains.params
    assert p.dt == 0.005 and p.preview_time == 1.6
    assert gains.f.size == 320


def _summed_form(gains: PreviewGains, refs: np.ndarray, n_ticks: int) -> np.ndarray:
    """Kajita's u = -G_i Σe - G_x x - Σ G_p p_ref, from rest at the origin."""
    A, B, C = gains.A, gains.B, gains.C
    gp = gains.kajita_preview_gain
    x = np.zeros(3)
    sum_e = 0.0
    zmp = [C @ x]
    for k in range(n_ticks):
        sum_e += C @ x - refs[k]
        u = -gains.integral_gain * sum_e - gains.state_gain @ x - gp @ refs[k + 1 : k + 1 + gp.size]
        x = A @ x + B * u
        zmp.append(C @ x)
    return np.array(zmp)


def test_summed_and_incremental_forms_agree_without_swap(gains):
    # Summing eq. (1) from tick 0 reproduces Kajita's form when the system starts
    # at rest and the reference is constant over the first preview window.
    n = gains.f.size
    t = np.arange(1000 + n + 1) * gains.params.dt
    refs = np.where(t > 2.0, 0.1, 0.0) + np.where(t > 2.9, 0.15, 0.0) - np.where(t > 3.6, 0.3, 0.0)
    summed = _summed_form(gains, refs, 1000)
    inc = simulate_batch(gains, refs[None], 1000)["zmp"][0]
    assert np.ptp(inc) > 0.1  # the test reference really moved the ZMP
    np.testing.assert_allclose(inc, summed, atol=1e-9)


def test_summed_form_jumps_when_future_is_swapped_but_incremental_does_not(gains):
    # Swap the whole previewed future by +0.1 m: the summed form's jerk jumps by
    # Σ f_j · 0.1 (tens of thousands of m/s³), eq. (1)'s increment sees no change.
    assert gains.f.sum() * 0.1 > 1000.0
    ctrl = PreviewController(gains, 0.0)
    window = np.zeros((gains.f.size + 1, 1))
    ctrl.step(window[0], window)
    jerk_before = ctrl.jerk.copy()
    shifted = window + 0.1
    shifted[0] = 0.0  # the present is unchanged; only the future moved (a constant shift)
    shifted[1:] = 0.1
    ctrl2 = PreviewController(gains, 0.0)
    ctrl2.step(window[0], window)
    ctrl2.step(shifted[0], shifted)
    ctrl.step(window[0], window)
    # only one increment (0 -> 0.1 at i=1) differs: the jump is f_1 · 0.1, not Σ f · 0.1
    assert abs((ctrl2.jerk - ctrl.jerk)[0] - gains.f[0] * 0.1) < 1e-9
    assert abs(jerk_before[0]) < 1e-12


def test_tick_and_batch_paths_agree(gains):
    n = gains.f.size
    rng = np.random.default_rng(0)
    refs = np.cumsum(rng.normal(0, 0.01, size=(1, 300 + n + 1)), axis=1)
    batch = simulate_batch(gains, refs, 300)
    ctrl = PreviewController(gains, refs[0, 0])
    zmp = [ctrl.zmp[0]]
    for k in range(300):
        ctrl.step(refs[:, k], refs[0, k : k + n + 1, None])
        zmp.append(ctrl.zmp[0])
    np.testing.assert_allclose(batch["zmp"][0], zmp, atol=1e-12)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("com_height", 0.0),
        ("com_height", -0.8),
        ("dt", 0.0),
        ("dt", -0.005),
        ("preview_time", 0.001),
        ("qe", math.nan),
        ("r", math.inf),
        ("gravity", math.nan),
    ],
)
def test_bad_parameters_raise_named_errors(field, value):
    with pytest.raises(ConfigError, match=field):
        PreviewParams(**{field: value})


def test_errors_are_one_family():
    with pytest.raises(HrpstopError):
        PreviewParams(com_height=-1)


@settings(max_examples=25, deadline=None)
@given(
    zc=st.floats(0.3, 1.2),
    step=st.floats(-0.3, 0.3),
)
def test_step_response_settles_on_the_reference(zc, step):
    g = PreviewGains.from_params(PreviewParams(com_height=zc))
    n = g.f.size
    t = np.arange(1000 + n + 1) * g.params.dt
    refs = np.where(t >= 1.0, step, 0.0)[None]
    out = simulate_batch(g, refs, 1000)
    assert abs(out["zmp"][0, -1] - step) < 1e-4
    assert abs(out["state"][0, -1, 0] - step) < 1e-4
