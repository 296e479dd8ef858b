"""The stabilizer's loops and the landing compensation act in the right direction and rate."""

import math

import numpy as np
import pinocchio as pin
import pytest

from hrpstop import ConfigError
from hrpstop.control.landing import LandingCompensation
from hrpstop.control.stabilizer import Stabilizer, StabilizerGains, base_roll_pitch
from hrpstop.robots.description import SoleGeometry
from hrpstop.robots.measurement import Measurement

SOLE = SoleGeometry(0.2172, 0.138, 0.059)
FEET = {"left": np.array([0.0, 0.1, 0.0]), "right": np.array([0.0, -0.1, 0.0])}
SWING_RIGHT = {"left": False, "right": True}
DT = 0.005
KP = 30000.0


def _meas(fz=(570.0, 0.0), cop_left=(0.0, 0.1), quat=None) -> Measurement:
    return Measurement(
        time=0.0,
        zmp_in_world=np.array(cop_left),
        foot_zmp_in_world=np.array([cop_left, (np.nan, np.nan)]),
        normal_force=np.array(fz),
        in_contact=np.array([True, True]),
        support_polygon_in_world=np.zeros((4, 2)),
        support_margin=0.05,
        com_in_world=np.array([0.0, 0.1, 0.77]),
        base_position_in_world=np.zeros(3),
        base_tilt=0.0,
        fell=False,
        fall_reason=None,
        base_orientation_in_world=quat,
    )


def _quat_wxyz(roll: float, pitch: float) -> np.ndarray:
    q = pin.Quaternion(pin.rpy.rpyToMatrix(roll, pitch, 0.0))
    return np.array([q.w, q.x, q.y, q.z])


def test_base_roll_pitch_reads_a_rotation_about_each_axis():
    assert base_roll_pitch(_quat_wxyz(0.0, 0.02)) == pytest.approx([0.0, 0.02], abs=1e-9)
    assert base_roll_pitch(_quat_wxyz(-0.03, 0.0)) == pytest.approx([-0.03, 0.0], abs=1e-9)


def test_damping_control_has_the_time_constant_it_is_given():
    # Ideal stiff ankle: a sole tilt becomes ankle torque kp * tilt and moves the CoP
    # by kp * tilt / fz. The CoP error must then decay as exp(-t / cop_time).
    gains = StabilizerGains(cop=1.0, cop_time=0.1, cop_leak=1e3)
    st = Stabilizer(SOLE, 3.5, 58.0, DT, gains, ankle_stiffness=KP)
    fz, cop0 = 570.0, 0.05  # CoP 5 cm in front of the wanted one (the ankle, p_ref)
    err = cop0
    errors = []
    for _ in range(round(0.1 / DT)):
        corr = st.update(
            _meas(cop_left=(err, 0.1)),
            np.array([0.0, 0.1]),
            np.array([0.0, 0.1]),
            np.zeros(2),
            FEET,
            SWING_RIGHT,
        )
        err = cop0 + KP * corr["left"].pitch / fz  # toe up (pitch < 0) moves the CoP back
        errors.append(err)
    assert corr["left"].pitch < 0
    assert errors[-1] / cop0 == pytest.approx(math.exp(-1.0), rel=0.1)
    assert corr["right"].pitch == 0.0  # the swinging foot is left alone


def test_body_inclination_pitches_the_loaded_sole_with_the_waist():
    st = Stabilizer(SOLE, 3.5, 58.0, DT, StabilizerGains(attitude=10.0), ankle_stiffness=KP)
    for _ in range(10):
        corr = st.update(
            _meas(quat=_quat_wxyz(0.0, 0.01)),
            np.array([0.0, 0.1]),
            np.array([0.0, 0.1]),
            np.zeros(2),
            FEET,
            SWING_RIGHT,
        )
    # The waist leans forward: the sole target pitches forward, which on a flat foot
    # rotates the real body back.
    assert corr["left"].pitch > 0
    assert corr["right"].pitch == 0.0


def test_contact_comes_from_the_force_sensor_not_the_contact_list():
    # in_contact says True for both feet, but the left foot carries 5 N: it is not
    # loaded, so its CoP is not controlled.
    st = Stabilizer(SOLE, 3.5, 58.0, DT, StabilizerGains(cop=1.0), ankle_stiffness=KP)
    meas = _meas(fz=(5.0, 565.0), cop_left=(0.1, 0.1))
    for _ in range(5):
        corr = st.update(meas, np.zeros(2), np.zeros(2), np.zeros(2), FEET,
                         {"left": False, "right": False})  # fmt: skip
    assert not st.contact.state[0] and st.contact.state[1]
    assert corr["left"].pitch == 0.0


def test_cop_loop_faster_than_ten_ticks_is_refused():
    with pytest.raises(ConfigError, match="cop_time"):
        StabilizerGains(cop=1.0, cop_time=0.01)


def test_landing_rotates_the_swing_foot_against_the_lean():
    lc = LandingCompensation(DT)
    for _ in range(100):
        lc.observe(np.array([0.0, -0.008]))  # waist leaning back 8 mrad
    pivot = np.array([0.0, -0.1, 0.0])
    pose = np.array([0.2, 0.1, 0.01, 0.0])
    new, roll_pitch = lc.correct("left", 0.9, pose, pivot)
    assert roll_pitch == pytest.approx([0.0, 0.008], abs=1e-4)  # toe down in the IK
    # Rotating by +8 mrad about y around the pivot lowers a point 0.2 m ahead of it.
    assert new[2] == pytest.approx(0.01 - 0.2 * 0.008, abs=1e-4)
    # Standing feet are left alone once the fade-out is over.
    for _ in range(200):
        new, roll_pitch = lc.correct("left", None, pose, pivot)
    assert np.allclose(new, pose, atol=1e-6) and np.all(np.abs(roll_pitch) < 1e-6)
