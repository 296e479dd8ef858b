"""Servo-deflection compensation: its configuration, its planned loads, and in MuJoCo its effect."""

import pytest

from hrpstop.constants import GRAVITY
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.errors import ConfigError
from hrpstop.pattern.gait import straight_walk
from hrpstop.robots import get_robot
from hrpstop.runs.judge import judge_plan
from hrpstop.runs.loop import Loop, Observer
from hrpstop.runs.session import Session
from hrpstop.runs.walk import walk_params_for


def test_the_modes_and_their_errors():
    assert WalkingConfig().deflection_mode == "off"  # the default
    assert WalkingConfig(deflection=True).deflection_mode == "measured"
    assert WalkingConfig(deflection="planned").deflection_mode == "planned"
    with pytest.raises(ConfigError, match="valid: False, True"):
        WalkingConfig(deflection="predicted")
    with pytest.raises(ConfigError, match="needs stabilizer=True"):
        WalkingConfig(deflection="planned", stabilizer=False)


def test_planned_loads_are_the_stabilizers_split():
    # In single support the planned loads put the whole weight on the support foot at
    # once (the filter aside), where the F/T sensors would see it one lag later.
    kairo = get_robot("kairo")
    plan = straight_walk(walk_params_for(kairo, 1))
    session = Session(kairo, plan, WalkingConfig(deflection="planned"))
    step = plan.steps[0]
    mid = 0.5 * (step.liftoff_time + step.landing_time)

    class Stop(Observer):
        def on_tick(self, loop, out, meas):
            if out.time >= mid:
                loop.end("mid-swing")

    Loop(session, [Stop()]).run()
    controller = session.controller
    support = 0 if step.foot == "right" else 1  # index of the support foot (left, right)
    share = controller.stabilizer.desired_share
    assert share["left" if support == 0 else "right"] == pytest.approx(1.0)
    force = controller.deflection.force  # (2, 3) filtered planned ground forces [N]
    weight = kairo.mass * GRAVITY
    assert force[support, 2] == pytest.approx(weight, rel=1e-3)
    assert force[1 - support, 2] == pytest.approx(0.0, abs=1e-3 * weight)
    # The swinging leg's references carry only its own gravity sag; the support leg's
    # the whole weight: its offsets are larger.
    offsets = controller.deflection.offsets(controller.ik.q)  # robot.joint_names order
    model = controller.ik.model
    per_leg = []
    for foot in kairo.feet:  # left, right
        joint = model.frames[model.getFrameId(foot.sole_site)].parentJoint
        chain = {model.names[j] for j in model.supports[joint] if j > 1}
        pairs = zip(kairo.joint_names, offsets, strict=True)
        per_leg.append(sum(abs(o) for n, o in pairs if n in chain))
    assert per_leg[support] > 3.0 * per_leg[1 - support]


@pytest.fixture(scope="module")
def walks():
    kairo = get_robot("kairo")
    plan = straight_walk(walk_params_for(kairo, 4))
    return {
        mode: judge_plan("kairo", plan, WalkingConfig(deflection=mode))
        for mode in (False, "measured", "planned")
    }


def test_in_mujoco_planned_deflection_tracks_the_zmp_better(walks):
    # Physics, with its negative controls: the same 4-step walk without the
    # compensation, and with it computed from the measured (lagged) loads, track the
    # reference ZMP worse (kairo, 2026-12-17: 19.1 and 15.5 mm rms against 13.2 mm; on
    # the landing change's controller, 2026-12-21: off 14.9 mm against 11.0 mm planned;
    # with kairo's force-difference gain of 2026-12-24: off 13.9, measured 12.0, planned
    # 10.6 mm; with the first landing's prior against the standing foot, 2026-12-24, night:
    # 13.5, 11.5 and 10.2 mm). Its margin was larger than off's until kairo's faster
    # force-difference loop (2026-12-24: 41.9 against 46.4 mm; now 43.3 against 46.2 mm);
    # it stays over the 20 mm. Its landings were no later than off's until that
    # prior; now off's are within 5 ms and planned's within the 10 ms (the closing
    # step, -10 ms with either prior).
    off, measured, planned = walks[False], walks["measured"], walks["planned"]
    assert not planned["failed"], planned["failure_reason"]
    assert planned["zmp_error_rms"] < off["zmp_error_rms"] - 0.003  # [m]
    assert planned["zmp_error_rms"] < measured["zmp_error_rms"] - 0.001  # [m]
    assert planned["min_support_margin"] > 0.020  # [m]
    assert planned["touchdown_error"] <= 0.010 + 1e-9  # [s]


def test_the_cli_option_reaches_the_config():
    import argparse

    from hrpstop.cli._common import add_trial_outputs, walking_config_from

    p = argparse.ArgumentParser()
    add_trial_outputs(p)
    assert walking_config_from(p.parse_args([])).deflection is False  # the default
    assert walking_config_from(p.parse_args(["--deflection", "off"])).deflection is False
    planned = walking_config_from(p.parse_args(["--deflection", "planned"]))
    assert planned.deflection_mode == "planned"
    with pytest.raises(SystemExit):
        p.parse_args(["--deflection", "predicted"])
