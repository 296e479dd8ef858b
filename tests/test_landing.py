"""Landing: a foot down early stays down, a touchdown shapes the next swing.

The first landing's prior is read against the standing foot's target
(``TouchdownParams.liftoff_relative``): by hand, and in a MuJoCo walk against the switch.

Each rule against its switch (``TouchdownParams.hold_on_touchdown``,
``TouchdownParams.offset_per_swing``; the force-difference loop's low-pass,
``StabilizerGains.force_filter``, is in ``test_stabilizer.py``), and in MuJoCo the stop
whose landing bounced (docs/balance.md, "The landing change") and the late forced stop
whose re-planned foot met the floor while still carried forward (the hold's gate,
``TouchdownParams.hold_within``).
"""

import numpy as np
import pytest

from hrpstop.control.landing import TouchdownParams, TouchdownTiming
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.runs.walk import run_walk

DT = 0.005


def _held_path(hold: bool, travel: float = 0.0) -> dict[float, float]:
    """Target heights [m] (swing + offset) by time [s] of a swing that touches at 0.75 s.

    ``travel`` [m]: the horizontal distance left to the landing at every tick.
    """
    td = TouchdownTiming(DT, TouchdownParams(hold_on_touchdown=hold))
    t0, t1 = 0.0, 0.8
    path = {}
    for k in range(1, round(t1 / DT) + 4):
        t = round(k * DT, 6)
        tau = min(t / t1, 1.0)
        base = 0.04 * 16 * tau**2 * (1 - tau) ** 2  # a swing's own height, 0 at both ends
        rate = 0.04 * 16 * (2 * tau * (1 - tau) ** 2 - 2 * tau**2 * (1 - tau)) / t1
        dz, _ = td.delta_z("left", t, t0, t1, t >= 0.75, base, rate, travel)
        path[t] = base + dz
    return path


def test_a_foot_down_before_its_planned_landing_is_held_there():
    held = _held_path(True)
    down = [z for t, z in held.items() if 0.75 <= t < 0.8]
    assert max(down) - min(down) < 1e-12  # from the touchdown to the planned landing
    assert down[0] == pytest.approx(held[0.745])  # where the target was
    assert down[0] > 0.0  # above the landing pose: the floor met it early
    # After the planned landing the held height settles toward the pose (no jump).
    assert 0.0 < held[0.8] < down[0] and held[0.8] == pytest.approx(down[0], rel=0.1)
    free = _held_path(False)
    assert free[0.795] < free[0.75] - 1e-4  # without the hold it keeps descending


def test_a_foot_still_carried_toward_its_landing_is_not_held():
    # The gate: down 6 mm short of its landing (hold_within 5 mm) the target goes on as
    # without the hold; 4 mm short it is held.
    assert _held_path(True, travel=0.006) == _held_path(False, travel=0.006)
    near = _held_path(True, travel=0.004)
    assert near == _held_path(True)
    assert near != _held_path(False)


def test_a_swing_re_timed_in_mid_air_takes_a_touchdowns_offset_at_once():
    td = TouchdownTiming(DT, TouchdownParams())
    td.delta_z("left", 0.60, 0.0, 0.8, False)
    td.delta_z("left", 0.605, 0.0, 0.75, False)  # a stop re-times the landing: 0.8 -> 0.75 s
    before, _ = td.delta_z("left", 0.70, 0.0, 0.75, False)
    td.touchdown(0.70, 0.75, 0.002)  # 1 mm more offset learned
    after, _ = td.delta_z("left", 0.705, 0.0, 0.75, False)
    assert after - before > 5e-4  # at once, as with offset_per_swing off
    plain = TouchdownTiming(DT, TouchdownParams())  # the same swing, not re-timed
    a, _ = plain.delta_z("left", 0.70, 0.0, 0.75, False)
    plain.touchdown(0.70, 0.75, 0.002)
    b, _ = plain.delta_z("left", 0.705, 0.0, 0.75, False)
    assert abs(b - a) < 1e-4


def test_a_touchdown_shapes_the_next_swing_not_the_rest_of_its_own():
    steps = {}
    for per_swing in (True, False):
        td = TouchdownTiming(DT, TouchdownParams(offset_per_swing=per_swing))
        before, _ = td.delta_z("left", 0.70, 0.0, 0.8, False)
        td.touchdown(0.70, 0.8, 0.002)  # a touchdown learned 1 mm more offset (adapt 0.5)
        after, _ = td.delta_z("left", 0.705, 0.0, 0.8, False)
        steps[per_swing] = after - before
        assert td.offset == pytest.approx(0.001)
        # The next swing is shaped with it.
        td.delta_z("left", 0.81, 0.0, 0.8, True)
        nxt, _ = td.delta_z("left", 1.6 - 1e-6, 0.9, 1.6, False)
        assert nxt == pytest.approx(0.001, abs=2e-5)
    assert abs(steps[True]) < 1e-4  # the swing's own descent over one tick
    assert steps[False] > steps[True] + 5e-4  # the new offset, at once


def test_a_re_timed_landing_that_bounced_now_keeps_its_margin():
    # kairo's map3d stop at t_c = 0.62 s of step 5: the re-plan lands 0.08 s sooner and
    # steeply, the foot touched 25 ms early and was pushed on into the floor, bounced,
    # and the standing foot's CoP sat 1 mm from its edge. With the landing held where the
    # floor met it and the force loop deaf to the impact it keeps more than 10 mm; with
    # the three switches off it is the old 1.0 mm (the negative control).
    import dataclasses

    from hrpstop.control.stabilizer import stabilizer_gains_for
    from hrpstop.control.walking_config import WalkingConfig
    from hrpstop.robots.registry import get_robot
    from hrpstop.runs.spec import StopTrigger, TrialSpec
    from hrpstop.runs.trial import run_trial

    def row(config: WalkingConfig) -> dict:
        spec = TrialSpec(
            n_steps=8, method="map3d", trigger=StopTrigger(tc=0.62, step=5), controller=config
        )
        return run_trial(spec, []).result.to_row()

    new = row(WalkingConfig())
    assert not new["failed"], new["failure_reason"]
    assert new["min_support_margin"] > 0.010
    old_gains = dataclasses.replace(stabilizer_gains_for(get_robot("kairo")), force_filter=0.0)
    old = row(
        WalkingConfig(
            stabilizer_gains=old_gains,
            touchdown_params=TouchdownParams(hold_on_touchdown=False, offset_per_swing=False),
        )
    )
    assert old["min_support_margin"] < 0.005


def test_a_late_forced_stop_whose_foot_meets_the_floor_short_of_its_target_does_not_fall():
    # kairo's map validation, t_c = 0.74 s of step 4, s1 = 0.293 m, T_s1 = 0.85 s (an
    # admissible cell): the re-planned foot meets the floor while the re-plan still carries
    # it forward. Held there (the gate off: hold_within 1 m) it fell; with the gate and the
    # re-timed swing's offset at once it stands (docs/balance.md, "The landing change").
    from hrpstop.control.walking_config import WalkingConfig
    from hrpstop.robustness.validation.config import Cell, ValidationConfig
    from hrpstop.robustness.validation.trial import run_group

    cell = Cell(0, 0.74, 0.85, 0.2925671186994811, "hi", 0.0, 0.0, 0.0)

    def line(params: TouchdownParams) -> dict:
        cfg = ValidationConfig(tc_values=(0.74,), controller=WalkingConfig(touchdown_params=params))
        return run_group(cfg, [cell])[0]

    new = line(TouchdownParams())
    assert not new["fell"], new["fall_reason"]
    ungated = line(TouchdownParams(hold_within=1.0))
    assert ungated["fell"]


class _Standing:
    """A foot's plan that stands at height 0 and swung over (t0, t1) (or never)."""

    def __init__(self, swing: tuple[float, float] | None) -> None:
        self.swing = swing

    def last_swing(self, t: float) -> tuple[float, float] | None:
        return self.swing

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(4), np.zeros(4)


@pytest.mark.parametrize("relative", [True, False])
def test_the_first_lift_off_is_read_against_the_standing_foots_target(relative):
    # The right foot lifts at 1.0 s; when the F/T sensor sees it free (1.02 s) its target
    # is 0.45 mm up, and the force-difference loop holds the standing foot's 0.43 mm down.
    td = TouchdownTiming(DT, TouchdownParams(liftoff_relative=relative))
    feet = {"left": _Standing(None), "right": _Standing((1.0, 1.8))}
    td.observe(1.02, {"left": None, "right": "liftoff"}, feet, {"left": -4.3e-4, "right": 4.5e-4})
    assert td.offset == pytest.approx(8.8e-4 if relative else 4.5e-4)
    # Only the first lift-off is a prior: after a touchdown a lift-off teaches nothing.
    td.touchdown(1.79, 1.8, 1e-3)
    learned = td.offset
    feet["right"] = _Standing((2.7, 3.5))
    td.observe(2.72, {"left": None, "right": "liftoff"}, feet, {"left": -4e-3, "right": 4e-3})
    assert td.offset == learned


@pytest.fixture(scope="module")
def first_landings():
    """kairo's first touchdown error [s] over 3 steps, with and without the relative prior."""
    out = {}
    for relative in (True, False):
        config = WalkingConfig(touchdown_params=TouchdownParams(liftoff_relative=relative))
        summary, _ = run_walk("kairo", 3, config=config)
        assert not summary["failed"], summary["failure_reason"]
        out[relative] = summary["touchdown_errors"][0]
    return out


def test_the_first_landing_is_on_time_with_the_standing_foots_target_in_its_prior(first_landings):
    # The issue's 10 ms. Negative control: the lifting foot's target alone, the prior of
    # before 2026-12-24 (night), lands 20 ms early.
    assert abs(first_landings[True]) <= 0.010
    assert first_landings[False] <= -0.015
