"""iCub from its TOML file (issue 14, item 5): a URDF with iCub's conventions, and a
robot whose torque limits bind.

iCub (example-robot-data's icub_reduced.urdf, 28 kg, soles 0.157 x 0.06 m) has a
base link that looks backwards, foot links with z down and separate sole frames
(``sole_links``), and ankles limited to 24 N m. Measurements and reasons:
models/icub/NOTES.md.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from hrpstop.control.walking_config import WalkingConfig
from hrpstop.robots import get_robot
from hrpstop.robots.consistency import compare_engines
from hrpstop.runs.judge import judge_walk

ICUB_FILE = Path(__file__).resolve().parents[1] / "models" / "icub" / "icub.toml"


@pytest.fixture(scope="module")
def icub():
    return get_robot(ICUB_FILE)


def test_icub_file_converts_faces_forward_and_the_engines_agree(icub):
    assert icub.mass == pytest.approx(28.35, abs=0.01)
    assert icub.dof == 29
    assert icub.ankle_height == pytest.approx(0.0409, abs=1e-4)  # from l_sole, not given
    compare_engines(icub)
    model = mujoco.MjModel.from_xml_path(str(icub.mjcf_path))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_kinematics(model, data)
    left, right = (data.site(f.sole_site) for f in icub.feet)
    assert left.xpos[1] > 0.05 > -0.05 > right.xpos[1]  # left foot on the left of +x
    for sole in (left, right):
        np.testing.assert_allclose(sole.xmat.reshape(3, 3), np.eye(3), atol=1e-3)  # flat
        assert sole.xpos[2] == pytest.approx(0.0, abs=1e-6)
    # The torque limits are the URDF's efforts (the ankle pitch's 24 N m among them).
    ankle = model.actuator("l_ankle_pitch")
    assert ankle.forcerange[1] == pytest.approx(24.0)


def test_ramped_feedforward_keeps_icubs_zmp_off_the_heel():
    """Physics: held over the 5 ms tick, the servos' velocity feed-forward steps by
    kv Δq̇ at every tick and saturates iCub's 24 N m ankles; the body pitches and the
    measured ZMP reaches the heel edge in every single support (negative control).
    Ramped with the references, the same walk keeps a margin."""
    ramped = judge_walk(str(ICUB_FILE), 4)  # the default
    held = judge_walk(str(ICUB_FILE), 4, config=WalkingConfig(ramp_feedforward=False))
    assert not ramped["failed"], ramped["failure_reason"]
    assert ramped["min_support_margin"] > 0.010, ramped["min_support_margin"]
    assert ramped["edge_time"] == 0.0
    assert ramped["zmp_error_rms"] < 0.02, ramped["zmp_error_rms"]
    # Held: on the edge (measured 0.0 mm margin, 35 ms at the edge, ZMP rms 29 mm).
    assert held["min_support_margin"] < 0.002, held["min_support_margin"]
    assert held["zmp_error_rms"] > 0.02, held["zmp_error_rms"]


def _stop_at_single_support_start(map_path=None) -> tuple[object, dict]:
    from hrpstop.runs.spec import StopTrigger, TrialSpec
    from hrpstop.runs.trial import run_trial

    spec = TrialSpec(
        robot=str(ICUB_FILE), n_steps=8, method="map3d", trigger=StopTrigger(tc=0.0, step=4),
        map_path=None if map_path is None else str(map_path),
    )  # fmt: skip
    done = run_trial(spec)
    return done.result, done.result.balance


def test_the_maps_step_range_follows_the_gait_or_icub_fails(tmp_path):
    """Physics: at t_c = 0 the paper's rule takes the longest landing of the map's grid.
    With the grid's s1 range and T_s1 span in iCub's own step length and single support
    (the default) the stop holds; with HRP-2's (-0.2..0.3 m, 1.6 s; negative control) the
    rule steps 0.2 m backwards 1.6 s later and iCub fails by the rule (0.26 s at the edge;
    it fell until the swing foot yielded to its leg's joint limits)."""
    from hrpstop.cli import main

    config = tmp_path / "paper_grid.toml"
    config.write_text("[grid]\ns1_min = -0.2\ns1_max = 0.3\nts1_span = 1.6\n")
    paper_map = tmp_path / "paper.npz"
    assert main(["map", "build", "--robot", str(ICUB_FILE), "--config", str(config),
                 "--out", str(paper_map)]) == 0  # fmt: skip
    scaled, judged = _stop_at_single_support_start()
    assert scaled.s1 == pytest.approx(-0.081, abs=1e-6)  # the scaled range's floor
    assert not judged["failed"], judged["failure_reason"]
    paper, judged_paper = _stop_at_single_support_start(paper_map)
    assert paper.s1 == pytest.approx(-0.2, abs=1e-6) and paper.ts1 == pytest.approx(1.6)
    assert judged_paper["failed"] and judged_paper["edge_time"] > 0.1, judged_paper  # [s]
