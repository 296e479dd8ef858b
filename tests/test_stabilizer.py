"""The stabilizer's loops move the feet in the right direction."""

import numpy as np
import pytest

from hrpstop import ConfigError
from hrpstop.control.stabilizer import Stabilizer, StabilizerGains
from hrpstop.robots.description import SoleGeometry
from hrpstop.robots.measurement import Measurement


def _meas(
    fz_left: float, fz_right: float, cop_left=(0.0, 0.1), cop_right=(0.0, -0.1)
) -> Measurement:
    return Measurement(
        time=0.0,
        zmp_in_world=np.zeros(2),
        foot_zmp_in_world=np.array([cop_left, cop_right]),
        normal_force=np.array([fz_left, fz_right]),
        in_contact=np.array([True, True]),
        support_polygon_in_world=np.zeros((4, 2)),
        support_margin=0.05,
        com_in_world=np.array([0.0, 0.0, 0.77]),
        base_position_in_world=np.zeros(3),
        base_tilt=0.0,
        fell=False,
        fall_reason=None,
    )


FEET = {"left": np.array([0.0, 0.1, 0.0]), "right": np.array([0.0, -0.1, 0.0])}
SOLE = SoleGeometry(0.2172, 0.138, 0.059)


def test_force_split_lowers_the_foot_that_should_carry_more():
    st = Stabilizer(SOLE, omega=3.5, mass=58.0, dt=0.005)
    # Reference ZMP on the left foot, but the right foot carries everything.
    for _ in range(20):
        corr = st.update(
            _meas(50.0, 520.0),
            np.array([0.0, 0.1]),
            np.zeros(2),
            np.zeros(2),
            FEET,
            {"left": False, "right": False},
        )
    assert corr["left"].dz < 0 < corr["right"].dz
    # Balanced load at the midpoint: the offset leaks back towards zero.
    before = abs(st.dz)
    for _ in range(200):
        st.update(
            _meas(285.0, 285.0),
            np.zeros(2),
            np.zeros(2),
            np.zeros(2),
            FEET,
            {"left": False, "right": False},
        )
    assert abs(st.dz) < 0.2 * before


def test_ankle_loop_lifts_the_toe_when_the_cop_is_at_the_toe():
    st = Stabilizer(SOLE, omega=3.5, mass=58.0, dt=0.005, gains=StabilizerGains(cop=5.0))
    meas = _meas(570.0, 0.0, cop_left=(0.12, 0.1))
    meas = Measurement(**{**meas.__dict__, "in_contact": np.array([True, False])})
    corr = st.update(
        meas, np.array([0.0, 0.1]), np.zeros(2), np.zeros(2), FEET, {"left": False, "right": True}
    )
    assert corr["left"].pitch < 0  # toe up
    assert corr["right"].pitch == 0.0


def test_a_landed_foot_keeps_its_preload_share():
    # Desired ZMP on the left sole, both feet on the floor: the right foot still gets
    # min_share of the load, and with min_share = 0 it gets none.
    for share, expected in ((0.05, 0.05), (0.0, 0.0)):
        st = Stabilizer(SOLE, 3.5, 58.0, 0.005, StabilizerGains(dcm=0.0, min_share=share))
        st.update(
            _meas(500.0, 70.0), np.array([0.0, 0.1]), np.zeros(2), np.zeros(2), FEET,
            {"left": False, "right": False},
        )  # fmt: skip
        seg = st.desired_cop["right"] - st.desired_cop["left"]
        alpha = float(np.dot(st.desired_zmp - st.desired_cop["left"], seg) / np.dot(seg, seg))
        assert alpha == pytest.approx(expected, abs=1e-12)


def test_bad_gains():
    with pytest.raises(ConfigError, match="min_share"):
        StabilizerGains(min_share=0.5)
    with pytest.raises(ConfigError, match="cop"):
        StabilizerGains(cop=-1.0)
    with pytest.raises(ConfigError, match="max_dz"):
        StabilizerGains(max_dz=0.0)


def _dz_after_a_pulse(force_filter: float) -> float:
    """Force-difference height offset [m] after 20 even ticks and one 1000 N tick."""
    st = Stabilizer(SOLE, 3.5, 58.0, 0.005, StabilizerGains(cop=0.0, force_filter=force_filter))
    zero = np.zeros(2)
    both_down = {"left": False, "right": False}
    for fz in [(285.0, 285.0)] * 20 + [(1000.0, 285.0)]:
        st.update(_meas(*fz), zero, zero, zero, FEET, both_down)
    return st.dz


def test_the_force_difference_loop_does_not_answer_an_impact_pulse():
    # The wanted split is even (p_d between the feet). One control period of 1000 N on
    # the left foot (a landing's impact) moves the raw loop's feet by 0.07 mm; through
    # the 20 ms low-pass, by a fifth of that (docs/balance.md, "The landing change").
    raw = _dz_after_a_pulse(0.0)
    filtered = _dz_after_a_pulse(0.02)
    assert raw > 5e-5  # the left foot is raised against the pulse
    assert 0.0 < filtered < 0.25 * raw


def test_a_negative_force_filter_is_refused():
    with pytest.raises(ConfigError, match="force_filter"):
        StabilizerGains(force_filter=-0.01)


def _lifting_foot_share(force_gain: float) -> float:
    """kairo's lifting foot's share of the weight (F/T) at its second planned lift-off."""
    import dataclasses

    from hrpstop.constants import GRAVITY
    from hrpstop.control.stabilizer import stabilizer_gains_for
    from hrpstop.control.walking_config import WalkingConfig
    from hrpstop.pattern.gait import straight_walk
    from hrpstop.robots.registry import get_robot
    from hrpstop.runs.loop import Observer
    from hrpstop.runs.walk import run_walk, walk_params_for

    robot = get_robot("kairo")
    step = straight_walk(walk_params_for(robot, 2)).steps[1]
    gains = dataclasses.replace(stabilizer_gains_for(robot), force=force_gain)
    seen = {}

    class AtLiftoff(Observer):
        def on_tick(self, loop, out, meas):
            if abs(out.time - step.liftoff_time) < 1e-6:
                seen["fz"] = float(meas.normal_force[0 if step.foot == "left" else 1])

    run_walk(robot, 2, WalkingConfig(stabilizer_gains=gains), observers=[AtLiftoff()])
    return seen["fz"] / (robot.mass * GRAVITY)


def test_kairos_force_difference_gain_unloads_the_lifting_foot_sooner():
    # In MuJoCo: kairo's gain (3.5e-5 m/(N s), a 0.13 s loop) leaves the lifting foot about
    # 27 % of the weight at its planned lift-off; the package's 2e-5 (0.23 s, longer than
    # the 0.1 s double support) leaves about 33 % (docs/balance.md).
    assert _lifting_foot_share(3.5e-5) < 0.30 < _lifting_foot_share(2e-5)
