"""Criteria on the estimated state (``online-estimated``) and the sweep's map-vs-estimate block."""

from types import SimpleNamespace

import numpy as np
import pytest

from hrpstop import ConfigError, MapError
from hrpstop.maps.build import MapBuilder
from hrpstop.maps.cart_state import CartState
from hrpstop.maps.config import GridSpec, MapConfig
from hrpstop.maps.online import OnlineCriteria, decide_stop
from hrpstop.pattern.gait import WalkParams, straight_walk
from hrpstop.pattern.generator import PatternGenerator
from hrpstop.pattern.preview import PreviewGains
from hrpstop.runs.sweep_report import decision_comparison, summarize
from hrpstop.stopping.methods.online_estimated import estimated_cart_state

CFG = MapConfig()
STEP = 3


@pytest.fixture(scope="module")
def gains():
    return PreviewGains.from_params(CFG.controller)


@pytest.fixture(scope="module")
def online():
    return OnlineCriteria(CFG)


@pytest.fixture(scope="module")
def plan():
    return straight_walk(WalkParams(n_steps=8))


def generator_at(gains, plan, tc):
    gen = PatternGenerator(gains, plan.zmp_reference())
    gen.run(round((plan.steps[STEP].liftoff_time + tc) / gains.params.dt))
    return gen


def own_estimate(gen, gains):
    """The estimate that equals the generator's state: its CoM, velocity and cart ZMP."""
    c = gen.controller
    return CartState.from_estimate(c.state[0], c.state[1], c.zmp, gains, c.jerk)


def assert_same_criteria(a, b):
    np.testing.assert_array_equal(a.y_ok, b.y_ok)
    np.testing.assert_allclose(a.y_vmax, b.y_vmax, atol=1e-9)
    np.testing.assert_allclose(a.x_lo, b.x_lo, atol=1e-9, equal_nan=True)
    np.testing.assert_allclose(a.x_hi, b.x_hi, atol=1e-9, equal_nan=True)


@pytest.mark.parametrize("tc", [0.1, 0.3, 0.6])
def test_an_estimate_equal_to_the_generator_state_gives_the_generators_criteria(
    gains, online, plan, tc
):
    gen = generator_at(gains, plan, tc)
    cart = own_estimate(gen, gains)
    c = gen.controller
    # The cart-table relation and the model's step back recover the generator's state.
    np.testing.assert_allclose(cart.state, c.state, atol=1e-9)
    np.testing.assert_allclose(cart.prev_state, c.prev_state, atol=1e-9)
    base = online.admissible_set(gen, plan, STEP, full=True)
    est = online.admissible_set(gen, plan, STEP, full=True, cart=cart)
    assert_same_criteria(base, est)
    a, b = decide_stop(online, gen, plan, STEP), decide_stop(online, gen, plan, STEP, cart=cart)
    assert (a.s1, a.ts1, a.rule) == (b.s1, b.ts1, b.rule)  # the intervals agree to ~1e-15 m


@pytest.mark.parametrize(
    ("what", "delta"),
    [("com", (0.01, 0.0)), ("velocity", (0.05, 0.0)), ("zmp", (-0.01, 0.0)), ("com", (0, 0.01))],
)
def test_a_perturbed_estimate_changes_the_criteria(gains, online, plan, what, delta):
    gen = generator_at(gains, plan, 0.3)
    c = gen.controller
    parts = {"com": c.state[0].copy(), "velocity": c.state[1].copy(), "zmp": c.zmp.copy()}
    parts[what] = parts[what] + np.array(delta)
    cart = CartState.from_estimate(parts["com"], parts["velocity"], parts["zmp"], gains, c.jerk)
    base = online.admissible_set(gen, plan, STEP, full=True)
    est = online.admissible_set(gen, plan, STEP, full=True, cart=cart)
    if delta[0]:
        # More forward CoM, speed or acceleration (ZMP behind the CoM): longer shortest steps.
        both = np.isfinite(base.x_lo) & np.isfinite(est.x_lo)
        assert np.all(est.x_lo[both] > base.x_lo[both] + 1e-4)
    else:
        # A lateral error shows in the y criterion.
        assert np.max(np.abs(est.y_vmax - base.y_vmax)) > 1e-3


def test_the_method_reads_the_controllers_estimator(gains, plan):
    gen = generator_at(gains, plan, 0.3)
    c = gen.controller
    estimator = SimpleNamespace(
        com=np.r_[c.state[0], 0.8], com_velocity=np.r_[c.state[1], 0.0], zmp_in_world=c.zmp
    )
    controller = SimpleNamespace(generator=gen, estimator=estimator)
    cart, facts = estimated_cart_state(controller)
    np.testing.assert_allclose(cart.state, c.state, atol=1e-9)
    assert facts["zmp_measured"] and np.allclose(facts["com_error"], 0.0)
    estimator.com_velocity = np.r_[c.state[1] + np.array([0.02, 0.0]), 0.0]
    estimator.zmp_in_world = np.full(2, np.nan)  # no foot loaded: the generator's acceleration
    cart, facts = estimated_cart_state(controller)
    np.testing.assert_allclose(cart.state[2], c.state[2], atol=1e-9)
    assert not facts["zmp_measured"]
    assert facts["velocity_error"] == pytest.approx([0.02, 0.0])


def test_bad_cart_states_are_refused(gains, plan):
    gen = generator_at(gains, plan, 0.3)
    c = gen.controller
    with pytest.raises(ConfigError, match="measured ZMP"):
        CartState.from_estimate(c.state[0], c.state[1], [np.nan, np.nan], gains, c.jerk)
    with pytest.raises(ConfigError, match=r"state must be finite with shape \(3, 2\)"):
        CartState(np.zeros((2, 2)), np.zeros((3, 2)), np.zeros(2))
    coarse = MapConfig(grid=GridSpec(s1_step=0.01, tc_step=0.1, ts1_step=0.05))
    cmap = MapBuilder(coarse).build()
    with pytest.raises(MapError, match="steady walk"):
        decide_stop(cmap, gen, plan, STEP, cart=own_estimate(gen, gains))


def _row(method, t, s1, ts1, failed=False, margin=0.02, phase="single"):
    return {
        "method": method, "t_cycle": t, "step": 4, "tc": t, "phase": phase, "s1": s1,
        "ts1": ts1, "rule": "min_ts1", "failed": failed, "fell": False,
        "min_support_margin": margin, "com_travel_after_command": 0.1, "edge_time": 0.0,
        "max_foot_tilt": 0.1, "max_slip": 0.0, "at_rest": True, "landing_soon": False,
        "max_zmp_error": 0.03,
    }  # fmt: skip


def test_the_summary_compares_the_map_with_the_estimated_state():
    rows = [
        _row("map3d", 0.1, 0.05, 0.6), _row("online-estimated", 0.1, 0.05, 0.6),  # same
        _row("map3d", 0.2, 0.05, 0.6, failed=True), _row("online-estimated", 0.2, 0.06, 0.6),
        _row("map3d", 0.3, 0.05, 0.6, margin=0.03), _row("online-estimated", 0.3, 0.05, 0.65),
        _row("map3d", 0.85, None, None, phase="double"),
        _row("online-estimated", 0.85, None, None, phase="double"),
    ]  # fmt: skip
    block = summarize(rows, None)["map3d_vs_online_estimated"]
    assert block["single_support_commands"] == 3 and block["decisions_differ"] == 2
    assert block["failures"] == {"map3d": 1, "online-estimated": 0}
    assert block["min_support_margin"] == {"map3d": 0.02, "online-estimated": 0.02}
    assert block["favours"] == {"map3d": 1, "online-estimated": 1, "tie": 0}
    assert [w["t_cycle"] for w in block["where"]] == [0.2, 0.3]
    by = {m: {r["t_cycle"]: r for r in rows if r["method"] == m} for m in ("map3d",)}
    assert decision_comparison(by["map3d"], by["map3d"], "a", "b")["decisions_differ"] == 0
