"""Disturbances: parsing, what they change in the simulated robot, and push recovery in MuJoCo."""

import numpy as np
import pytest

from hrpstop import ConfigError
from hrpstop.pattern.gait import straight_walk
from hrpstop.robots.registry import get_robot
from hrpstop.runs.walk import run_plan, walk_params_for
from hrpstop.sim.disturbances import Disturbance, parse_disturbance


@pytest.fixture(scope="module")
def kairo():
    return get_robot("kairo")


def test_parse_round_trip():
    d = parse_disturbance("push=12.5, push_dir=1.57,push_time=0.2,friction=0.6,seed=3")
    assert d.push == 12.5 and d.push_dir == 1.57 and d.friction == 0.6 and d.seed == 3
    assert parse_disturbance("") == Disturbance()


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("push", "key=value"),
        ("shove=3", "unknown disturbance key"),
        ("push=abc", "not a number"),
        ("push=-1", "valid range"),
        ("friction=5", "valid range"),
        ("ft_delay=nan", "finite"),
    ],
)
def test_malformed_specs_raise(text, match):
    with pytest.raises(ConfigError, match=match):
        parse_disturbance(text)


def test_model_error_and_floor_change_the_simulated_scene(kairo):
    from hrpstop.robots.loading import mujoco_model

    nominal = mujoco_model(kairo)
    heavy = Disturbance(mass_error=0.1, friction=0.5).scene_model(kairo)
    assert heavy.body_mass[1:].sum() == pytest.approx(1.1 * nominal.body_mass[1:].sum())
    assert nominal.body_mass[1:].sum() == pytest.approx(kairo.mass)  # the cached model is untouched
    tilted = Disturbance(floor_tilt=0.05).scene_model(kairo)
    assert tilted.ngeom == nominal.ngeom
    stepped = Disturbance(step_height=0.01).scene_model(kairo)
    assert stepped.ngeom == nominal.ngeom + 1


@pytest.mark.parametrize("height", [0.01, -0.01])
def test_the_step_lies_on_the_tilted_floor_and_is_of_its_material(kairo, height):
    import mujoco

    from hrpstop.robots import names
    from hrpstop.sim.disturbances import PLATFORM_GEOM

    tilt = 0.05
    model = Disturbance(floor_tilt=tilt, step_height=height, step_at=0.4, friction=0.5).scene_model(
        kairo
    )
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    floor, platform = model.geom(names.FLOOR_GEOM).id, model.geom(PLATFORM_GEOM).id
    normal = data.geom_xmat[floor].reshape(3, 3)[:, 2]
    np.testing.assert_allclose(normal, [-np.sin(tilt), 0.0, np.cos(tilt)], atol=1e-12)
    np.testing.assert_allclose(data.geom_xmat[platform], data.geom_xmat[floor], atol=1e-12)
    top = data.geom_xpos[platform] + abs(height) / 2 * normal  # the platform's top face
    # Up: the top is `height` over the floor; down: the floor is |height| under the top,
    # and the top passes through the start (the world origin).
    assert (top - data.geom_xpos[floor]) @ normal == pytest.approx(abs(height))
    if height < 0:
        assert top @ normal == pytest.approx(0.0, abs=1e-12)
    # Its edge is step_at ahead along the floor.
    along = np.array([np.cos(tilt), 0.0, np.sin(tilt)])
    edge = (data.geom_xpos[platform] @ along) + (-2.0 if height > 0 else 2.0)
    assert edge == pytest.approx(0.4)
    assert model.geom_friction[platform, 0] == model.geom_friction[floor, 0] == 0.5
    assert model.geom_priority[platform] == model.geom_priority[floor] > 0


def test_a_small_push_is_survived_and_a_large_one_is_not(kairo):
    # On the first-order-hold simulator the walk survives 12 N s even without the state
    # feedback (the earlier negative control, open loop falls at 12 N s, no longer holds);
    # the negative control is now a push the stabilizer cannot take.
    plan = straight_walk(walk_params_for(kairo, 3))
    push = parse_disturbance("push=12,push_time=0.0")
    closed, _ = run_plan(kairo, plan, disturbance=push, push_reference_time=2.0)
    assert not closed["fell"], closed["fall_reason"]
    assert closed["disturbance"]["push"] == 12.0
    large = parse_disturbance("push=40,push_dir=1.5708,push_time=0.0")
    pushed, _ = run_plan(kairo, plan, disturbance=large, push_reference_time=2.0)
    assert pushed["failed"], pushed
    assert pushed["fell"] or pushed["max_foot_tilt"] > 2.0 or pushed["edge_time"] > 0.05


def test_sensor_noise_is_seeded(kairo):
    plan = straight_walk(walk_params_for(kairo, 1))
    d = parse_disturbance("ft_noise=10,ft_delay=0.01,seed=7")
    _, a = run_plan(kairo, plan, disturbance=d, duration=1.0)
    _, b = run_plan(kairo, plan, disturbance=d, duration=1.0)
    assert np.array_equal(np.asarray(a.qpos), np.asarray(b.qpos))


def test_session_snapshot_includes_the_disturbance_state(kairo):
    from hrpstop.runs.session import Session

    plan = straight_walk(walk_params_for(kairo, 2))
    d = parse_disturbance("push=8,push_time=0.3,ft_noise=5,ft_delay=0.01,seed=2")
    s = Session(kairo, plan, disturbance=d, push_reference_time=1.0)
    s.advance_to(1.0)
    snap = s.snapshot()
    first = [s.tick()[1].com_in_world for _ in range(120)]
    s.restore(snap)
    again = [s.tick()[1].com_in_world for _ in range(120)]
    np.testing.assert_array_equal(np.array(first), np.array(again))
    assert s.disturbance.pushed == pytest.approx(8.0)
