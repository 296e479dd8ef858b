"""A late lift-off is a support foot: the mirror of the early-touchdown rule.

At a planned lift-off after kairo's 0.1 s double support the lifting foot still carries
part of the weight. While its F/T sensor sees it on the floor in the first part of its
swing, the stabilizer keeps it in the force distribution and the force-difference loop
(``WalkingConfig.late_liftoff``, ``--late-liftoff``), instead of leaving that load
unregulated. An option, off by default (docs/balance.md).
"""

import pytest

from hrpstop import ConfigError
from hrpstop.control.walking import SIDES
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.pattern.gait import straight_walk
from hrpstop.robots.registry import get_robot
from hrpstop.runs.loop import Observer
from hrpstop.runs.session import Session
from hrpstop.runs.walk import run_walk, walk_params_for


def test_the_rule_keeps_a_foot_the_sensor_sees_early_in_its_swing_as_support():
    kairo = get_robot("kairo")
    plan = straight_walk(walk_params_for(kairo, 2))
    step = plan.steps[0]
    span = step.landing_time - step.liftoff_time

    def at(phase):
        return step.liftoff_time + phase * span

    for late, expected in ((True, False), (False, True)):
        c = Session(kairo, plan, WalkingConfig(late_liftoff=late)).controller
        k = SIDES.index(step.foot)
        c.contact.state[k] = True  # the F/T still sees the foot down
        assert c._swinging(step.foot, at(0.1)) is expected
        assert c._swinging(step.foot, at(0.5)) is True  # mid-swing: a spike, not support
        c.contact.state[k] = False  # the sensor sees it leave: it swings
        assert c._swinging(step.foot, at(0.1)) is True


def test_the_parts_of_the_swing_are_checked():
    with pytest.raises(ConfigError, match="late_liftoff_phase"):
        WalkingConfig(late_liftoff_phase=0.9)  # past the early-touchdown part
    with pytest.raises(ConfigError, match="valid: 0 <= late_liftoff_phase"):
        WalkingConfig(late_liftoff_phase=-0.1)
    with pytest.raises(ConfigError, match="early_contact_phase"):
        WalkingConfig(early_contact_phase=1.5)


class _LateLiftoffTicks(Observer):
    """Counts the ticks in which a foot the plan swings is a support foot in its first half."""

    def __init__(self):
        self.ticks = 0

    def on_tick(self, loop, out, meas):
        c = loop.session.controller
        for side in SIDES:
            phase = c._swing_phase(side, out.time)
            if c.feet[side].is_swinging(out.time) and not out.feet[side].swinging:
                self.ticks += phase is not None and phase < 0.5


def test_in_mujoco_the_rule_acts_after_the_lift_offs_and_lowers_the_zmp_error():
    # kairo's 3-step walk (2026-12-24): 11.85 mm rms with the rule, 13.30 mm without
    # (docs/balance.md, "A late lift-off is a support foot"). The negative control is
    # the same walk with the rule off: it never holds a foot, and its error is larger.
    results = {}
    for late in (True, False):
        ticks = _LateLiftoffTicks()
        summary, _ = run_walk(
            "kairo", 3, config=WalkingConfig(late_liftoff=late), observers=[ticks]
        )
        assert not summary["failed"], summary["failure_reason"]
        results[late] = (summary["zmp_error_rms"], ticks.ticks)
    (rms_on, ticks_on), (rms_off, ticks_off) = results[True], results[False]
    assert ticks_on > 0 and ticks_off == 0
    assert rms_on < rms_off - 0.001, (rms_on, rms_off)  # [m]


def test_the_cli_switch_reaches_the_config_and_is_off_by_default():
    import argparse

    from hrpstop.cli._common import add_trial_outputs, walking_config_from

    p = argparse.ArgumentParser()
    add_trial_outputs(p)
    assert walking_config_from(p.parse_args([])).late_liftoff is False
    assert WalkingConfig().late_liftoff is False
    assert walking_config_from(p.parse_args(["--late-liftoff"])).late_liftoff is True
    assert walking_config_from(p.parse_args(["--no-late-liftoff"])).late_liftoff is False
