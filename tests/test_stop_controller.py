"""The stop controller: repeated commands, double support, the method registry."""

import pytest

from hrpstop import ConfigError
from hrpstop.runs.spec import TrialSpec
from hrpstop.runs.trial import build_trial
from hrpstop.stopping import StopController, get_method, list_methods
from hrpstop.stopping.injector import command_time
from hrpstop.stopping.methods import StepChoice, StopMethod, register_method


@pytest.fixture(scope="module")
def walking():
    spec = TrialSpec(robot="kairo", n_steps=6, method="map3d")
    session = build_trial(spec).session
    session.advance_to(command_time(spec.plan, session.dt, tc=0.3, step=3))
    return session, spec, session.snapshot()


def test_registry_lists_the_methods_in_order_and_explains_unknown_names():
    assert list_methods()[:6] == (
        "map3d", "map2d", "constant-timing", "online", "online-estimated", "finish-step"
    )  # fmt: skip
    with pytest.raises(
        ConfigError, match=r"unknown stop method='nope'; valid: map3d, map2d, constant-timing"
    ):
        get_method("nope", None)


# The decisions of map2d before issue 15 (constant timing at the 3-D map's V_L = 0.05 m),
# step 3 of kairo's 6-step walk: t_c [s] -> s1 [m] (T_s1 = 0.8 s throughout).
OLD_MAP2D_S1 = {0.1: -0.162, 0.3: 0.029, 0.5: 0.121, 0.7: 0.166}


@pytest.fixture(scope="module")
def early():
    spec = TrialSpec(robot="kairo", n_steps=6, method="map3d")
    session = build_trial(spec).session
    session.advance_to(command_time(spec.plan, session.dt, tc=0.0, step=3))
    return session, spec, session.snapshot()


def _choices(session, spec, snap, name):
    """The method's (choice, grid row) at each t_c of OLD_MAP2D_S1 (nothing installed)."""
    from hrpstop.maps.online import command_phase

    session.restore(snap)
    method = spec.stop_method(name)
    c = session.controller
    out = {}
    for tc in OLD_MAP2D_S1:
        session.advance_to(command_time(spec.plan, session.dt, tc=tc, step=3))
        out[tc] = (method.choose(c, 3), method.map.tc_index(command_phase(c.generator, c.plan, 3)))
    return method, out


def test_constant_timing_reproduces_the_old_map2d(early):
    session, spec, snap = early
    method, choices = _choices(session, spec, snap, "constant-timing")
    for tc, (choice, _) in choices.items():
        assert choice.s1 == pytest.approx(OLD_MAP2D_S1[tc], abs=1e-9), tc
        assert choice.ts1 == pytest.approx(0.8) and choice.rule == "constant_ts1"
        assert choice.details["vl"] == method.map.config.vl_x == 0.05


def test_map2d_is_fig4s_previous_method_at_its_own_vl(early):
    from hrpstop.maps.decision import shortest_on_grid

    session, spec, snap = early
    method, choices = _choices(session, spec, snap, "map2d")
    cmap = method.map
    assert cmap.config.vl_2d == 0.10  # kairo's V_L 0.05 m, doubled as in the paper
    for tc, (choice, i) in choices.items():
        assert choice.details["vl"] == 0.10
        assert choice.ts1 == pytest.approx(0.8)  # T_s1 stays the original landing
        assert choice.s1 == shortest_on_grid(cmap.lo_2d[i], cmap.hi_2d[i], cmap.s1)
        # Fig. 4's looser V_L admits a shorter step than constant timing at V_L = 0.05 m.
        assert choice.s1 < OLD_MAP2D_S1[tc] - 0.03, tc
    assert method.describe()["vl"] == 0.10


def test_registry_is_open_for_one_more_method(walking):
    session, spec, snap = walking

    @register_method("test-half-step")
    class HalfStep(StopMethod):
        def choose(self, controller, step_index, s1_request=None):
            return StepChoice(0.1, 0.8, "half")

    assert "test-half-step" in list_methods()
    session.restore(snap)
    method = get_method("test-half-step", spec.method_context())
    out = StopController(session.controller, method).command()
    assert (out.s1, out.ts1, out.rule) == (0.1, 0.8, "half")


def test_repeated_commands_are_accepted_and_change_nothing(walking):
    session, spec, snap = walking
    session.restore(snap)
    stopper = StopController(session.controller, spec.stop_method("map3d"))
    first = stopper.command()
    assert first.changed and first.phase == "single" and first.s1 is not None
    plan = session.controller.plan
    assert plan is first.plan
    for _ in range(30):
        session.tick()
    again = stopper.command(s1_request=0.15)  # even with another wish
    assert not again.changed and again.rule == "repeated"
    assert session.controller.plan is plan  # the installed stop stays
    assert (again.s1, again.ts1) == (first.s1, first.ts1)
    assert "nothing changed" in again.event_text()
    assert stopper.state == "stopping"


def test_requested_foothold_takes_the_nearest_admissible_step(walking):
    session, spec, snap = walking
    session.restore(snap)
    stopper = StopController(session.controller, spec.stop_method("map3d"))
    out = stopper.command(s1_request=0.1)
    lo, hi = out.details["s1_interval"]
    assert lo <= out.s1 <= hi and out.s1 == pytest.approx(0.1, abs=1e-3)


def test_double_support_stops_in_place_without_a_reference_jump(walking):
    session, spec, snap = walking
    session.restore(snap)
    c = session.controller
    session.advance_to(command_time(c.plan, session.dt, tc=0.82, step=3))
    before = c.generator.window()[0].copy()
    out = StopController(c, spec.stop_method("finish-step")).command()
    assert out.phase == "double" and out.rule == "stop_in_place" and out.s1 is None
    after = c.generator.window()[0]
    assert abs(after - before).max() < 1e-12  # the reference continues from where it was
    feet = c.plan.feet_before_step(len(c.plan.steps))
    rest = 0.5 * (feet["left"].xy + feet["right"].xy)
    assert abs(c.generator.reference.sample(c.generator.time + 1.0) - rest).max() < 1e-12
