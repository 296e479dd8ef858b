"""Criteria maps: the exact fast map against the brute-force simulation, and its setup."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hrpstop import ConfigError
from hrpstop.maps.brute import brute_force_cell
from hrpstop.maps.build import MapBuilder
from hrpstop.maps.config import GridSpec, MapConfig
from hrpstop.maps.responses import response_table
from hrpstop.pattern.gait import WalkParams
from hrpstop.pattern.preview import PreviewGains, PreviewParams, simulate_batch

CFG = MapConfig()
FIXTURE_OK = [HealthCheck.function_scoped_fixture]


@pytest.fixture(scope="module")
def builder() -> MapBuilder:
    return MapBuilder(CFG)


@pytest.fixture(scope="module")
def cmap(builder):
    return builder.build()


def brute(builder, tc, ts1, s1):
    return brute_force_cell(CFG, builder.walk.plan, builder.walk.command_step, tc, ts1, s1)


def grid_cell(cmap, i_tc, j_ts1, i_s1):
    tc = float(cmap.tc[i_tc])
    return tc, float(cmap.ts1_grid(i_tc)[j_ts1]), float(cmap.s1[i_s1])


def test_full_resolution_map_is_the_papers_grid(cmap):
    # Its build time is a benchmark figure (hrpstop bench --only maps), not a test.
    assert cmap.tc.size == 161 and cmap.ts1_offset.size == 321 and cmap.s1.size == 501
    assert cmap.x_lo.shape == (161, 321)


def test_steady_walk_is_periodic(builder):
    assert builder.walk.periodic_error < CFG.periodic_tol
    # the walk continues past the latest command plus one preview horizon
    last = builder.walk.plan.steps[builder.walk.command_step + 2]
    lift = builder.walk.plan.steps[builder.walk.command_step].liftoff_time
    assert last.landing_time >= lift + CFG.grid.tc_max + CFG.controller.preview_time


def test_error_has_settled_at_the_end_of_the_horizon(builder):
    e = builder.errors(0.0, 1.6, 0.3)  # latest landing, longest step: slowest to settle
    assert np.abs(e[-20:]).max() < 1e-6


@settings(max_examples=12, deadline=None, suppress_health_check=FIXTURE_OK)
@given(
    i_tc=st.integers(0, 160),
    j_ts1=st.integers(0, 320),
    i_s1=st.integers(0, 500),
)
def test_fast_equals_brute_force_on_random_cells(builder, cmap, i_tc, j_ts1, i_s1):
    tc, ts1, s1 = grid_cell(cmap, i_tc, j_ts1, i_s1)
    if ts1 <= 0.0:
        assert not cmap.valid[i_tc, j_ts1]
        return
    ref = brute(builder, tc, ts1, s1)
    vx, vy = builder.cell(tc, ts1, s1)
    assert abs(vx - ref.v_max_x) < 1e-9
    assert abs(vy - ref.v_max_y) < 1e-9
    inside = bool(cmap.x_mask(i_tc)[j_ts1, i_s1])
    assert inside == ref.admissible_x
    assert bool(cmap.y_mask[i_tc, j_ts1]) == ref.admissible_y


@settings(max_examples=10, deadline=None, suppress_health_check=FIXTURE_OK)
@given(
    i_tc=st.integers(0, 160),
    j_ts1=st.integers(1, 320),
    upper=st.booleans(),
    delta=st.floats(1e-6, 1e-4),
    outside=st.booleans(),
)
def test_admissibility_matches_brute_force_within_a_tenth_mm_of_a_boundary(
    builder, cmap, i_tc, j_ts1, upper, delta, outside
):
    lo, hi = cmap.x_lo[i_tc, j_ts1], cmap.x_hi[i_tc, j_ts1]
    if math.isnan(lo):
        return
    edge = hi if upper else lo
    sign = (1.0 if upper else -1.0) * (1.0 if outside else -1.0)
    s1 = float(edge + sign * delta)
    tc, ts1, _ = grid_cell(cmap, i_tc, j_ts1, 0)
    ref = brute(builder, tc, ts1, s1)
    inside = lo <= s1 <= hi
    assert inside == (not outside) or (hi - lo < delta)
    assert ref.admissible_x == inside
    # at the boundary itself the error is exactly the permissible one
    assert builder.cell(tc, ts1, float(edge))[0] == pytest.approx(CFG.vl_x, abs=1e-12)


def test_grid_cells_near_a_boundary_agree(builder, cmap):
    # Grid cells (1 mm) nearest to the boundaries of a few rows.
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(40):
        i, j = int(rng.integers(0, 161)), int(rng.integers(1, 321))
        lo = cmap.x_lo[i, j]
        if math.isnan(lo) or lo < cmap.s1[0] or lo > cmap.s1[-1]:
            continue
        k = int(np.argmin(np.abs(cmap.s1 - lo)))
        if abs(cmap.s1[k] - lo) > 1e-4:
            continue
        tc, ts1, s1 = grid_cell(cmap, i, j, k)
        assert bool(cmap.x_mask(i)[j, k]) == brute(builder, tc, ts1, s1).admissible_x
        checked += 1
        if checked == 3:
            break
    assert checked >= 1


def test_landing_at_liftoff_is_not_a_step(cmap):
    assert not cmap.valid[0, 0] and math.isnan(cmap.x_lo[0, 0]) and not cmap.y_mask[0, 0]
    assert cmap.valid[1:, 0].all() and cmap.valid[0, 1:].all()


def test_step_response_beyond_the_preview_is_a_delayed_copy():
    params = PreviewParams()
    table = response_table(params, 900)
    n = table.n_preview
    gains = PreviewGains.from_params(params)
    lead = n + 37
    ref = (np.arange(900 + n + 1) >= lead).astype(float)[None]
    zero = np.zeros((1, 3))
    direct = simulate_batch(gains, ref, 900, zero, zero, np.zeros(1))["error"][0]
    np.testing.assert_allclose(table.step_at(np.array([lead]))[0], direct, atol=1e-13)
    assert not np.allclose(table.step[n - 1], np.r_[0.0, table.step[n, :-1]])


def test_later_commands_need_longer_steps(cmap):
    # Physically: the later the command, the more momentum, the longer the shortest step.
    # (Close to the original landing the boundary wiggles by ~1 mm, so check up to 0.7 s.)
    lo = cmap.lo_const[cmap.tc <= 0.7 + 1e-9]
    assert np.all(np.diff(lo) > 0.0)
    assert cmap.lo_const[-1] - cmap.lo_const[0] > 0.3
    assert cmap.lo_2d[0] < cmap.lo_const[0]  # the looser V_L of the 2-D map admits more


def test_bigger_permissible_error_admits_a_superset():
    grid = GridSpec(tc_step=0.1, ts1_step=0.1, s1_step=0.01)
    tight = MapBuilder(MapConfig(grid=grid, vl_x=0.04)).build()
    loose = MapBuilder(MapConfig(grid=grid, vl_x=0.06)).build()
    both = ~np.isnan(tight.x_lo)
    assert np.all(loose.x_lo[both] <= tight.x_lo[both])
    assert np.all(loose.x_hi[both] >= tight.x_hi[both])
    assert np.isnan(tight.x_lo).sum() >= np.isnan(loose.x_lo).sum()


def test_direct_ending_builds_and_differs():
    grid = GridSpec(tc_step=0.1, ts1_step=0.1, s1_step=0.01)
    close = MapBuilder(MapConfig(grid=grid)).build()
    direct = MapBuilder(MapConfig(grid=grid, ending="direct")).build()
    assert not np.allclose(np.nan_to_num(close.x_lo), np.nan_to_num(direct.x_lo))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"vl_x": float("nan")},
        {"vl_y": -0.01},
        {"ending": "sideways"},
        {"grid": GridSpec(tc_max=0.9)},  # after single support
        {"grid": GridSpec(tc_step=0.0071)},  # not a whole number of ticks
        {"settle_time": -1.0},
        {"walk": WalkParams(single_support=0.8031)},
    ],
)
def test_bad_config_is_refused(kwargs):
    with pytest.raises(ConfigError):
        MapConfig(**kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"s1_min": 0.3, "s1_max": -0.2},
        {"tc_min": 0.5, "tc_max": 0.4},
        {"s1_step": 0.0},
        {"ts1_span": float("inf")},
        {"s1_step": 1e-12},
    ],
)
def test_empty_or_absurd_grid_is_refused(kwargs):
    with pytest.raises(ConfigError):
        GridSpec(**kwargs)


@settings(max_examples=30, deadline=None)
@given(
    vl=st.floats(0.01, 0.2),
    zc=st.floats(0.5, 1.2),
    width=st.floats(0.1, 0.3),
    ending=st.sampled_from(["close", "direct"]),
    tc_max=st.sampled_from([0.4, 0.8]),
)
def test_config_round_trips_through_toml_and_json(vl, zc, width, ending, tc_max):
    cfg = MapConfig(
        controller=PreviewParams(com_height=zc),
        walk=WalkParams(step_width=width),
        grid=GridSpec(tc_max=tc_max),
        vl_x=vl,
        ending=ending,
    )
    assert MapConfig.from_toml(cfg.to_toml()) == cfg
    assert MapConfig.from_json(cfg.to_json()) == cfg


def test_config_refuses_unknown_keys_and_bad_text():
    with pytest.raises(ConfigError, match="unknown key"):
        MapConfig.from_toml("[walk]\nstep_lenght = 0.1\n")
    with pytest.raises(ConfigError):
        MapConfig.from_toml("vl_x = [")
    with pytest.raises(ConfigError):
        MapConfig.from_json("{")
