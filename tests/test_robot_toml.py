"""Robots from TOML files, the registry's plug-ins, and a URDF loader that survives real files.

The small URDFs are written by the tests: a two-legged robot with a pelvis, a
torso and, per leg, hip pitch, knee and ankle pitch/roll joints.
"""

from __future__ import annotations

import dataclasses
import json
import textwrap
from pathlib import Path

import mujoco
import numpy as np
import pytest

from hrpstop.cli import main
from hrpstop.errors import HrpstopError, RobotError, RobotWarning
from hrpstop.robots import get_robot
from hrpstop.robots.registry import list_robots, register_robot

INERTIAL = '<inertial><mass value="{m}"/><inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>'  # noqa: E501


def _link(name: str, mass: float = 1.0, collision: str = "") -> str:
    return f'<link name="{name}">{INERTIAL.format(m=mass, i=0.01 * mass)}{collision}</link>'


def _joint(name, parent, child, xyz="0 0 0", axis="0 1 0", kind="revolute", origin=True) -> str:
    o = f'<origin xyz="{xyz}" rpy="0 0 0"/>' if origin else ""
    a = f'<axis xyz="{axis}"/>' if kind != "fixed" else ""
    limit = '<limit lower="-2" upper="2" effort="200" velocity="5"/>' if kind == "revolute" else ""
    return (
        f'<joint name="{name}" type="{kind}">{o}<parent link="{parent}"/>'
        f'<child link="{child}"/>{a}{limit}</joint>'
    )


SOLE_SPHERES = "".join(
    f'<collision><origin xyz="{x} {y} -0.05"/><geometry><sphere radius="0.005"/></geometry>'
    "</collision>"
    for x in (-0.04, 0.10)
    for y in (-0.03, 0.03)
)


def biped_urdf(*, pelvis_origin: bool = True, extra: str = "", knee_limit: bool = True) -> str:
    """A 12 kg biped; the torso joint has no <origin> unless ``pelvis_origin``."""
    parts = [_link("pelvis", 4.0), _link("torso", 4.0)]
    parts.append(_joint("torso_joint", "pelvis", "torso", "0 0 0.1", "0 0 1", origin=pelvis_origin))
    for side, y in (("l", 0.08), ("r", -0.08)):
        parts += [
            _link(f"{side}_thigh", 1.0),
            _link(f"{side}_shank", 0.6),
            _link(f"{side}_ankle", 0.2),
            _link(f"{side}_foot", 0.2, SOLE_SPHERES),
            _joint(f"{side}_hip", "pelvis", f"{side}_thigh", f"0 {y} -0.05"),
            _joint(f"{side}_knee", f"{side}_thigh", f"{side}_shank", "0 0 -0.25"),
            _joint(f"{side}_ankle_pitch", f"{side}_shank", f"{side}_ankle", "0 0 -0.25"),
            _joint(f"{side}_ankle_roll", f"{side}_ankle", f"{side}_foot", axis="1 0 0"),
        ]
    xml = f'<?xml version="1.0"?><robot name="biped">{"".join(parts)}{extra}</robot>'
    if not knee_limit:
        xml = xml.replace(
            '<child link="l_shank"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" '
            'effort="200" velocity="5"/>',
            '<child link="l_shank"/><axis xyz="0 1 0"/>',
        )
    return xml


BIPED_TOML = """
name = "{name}"
urdf = "biped.urdf"
base_link = "pelvis"
torso_link = "torso"
ankle_links = ["l_foot", "r_foot"]
head_link = "torso"
head_sphere = [0.0, 0.0, 0.1, 0.05]
base_height = 0.6

[sole]
{sole}

[half_sitting.joints]
l_hip = -0.3
l_knee = 0.6
l_ankle_pitch = -0.3
r_hip = -0.3
r_knee = 0.6
r_ankle_pitch = -0.3

[servo]
scale_by_mass = true

[contact]
friction = [0.8, 0.005, 0.0001]

[fall_links]
pelvis = 0.06
"""


def write_biped(folder: Path, name: str = "biped", sole: str = "infer = true", **urdf) -> Path:
    (folder / "biped.urdf").write_text(biped_urdf(**urdf))
    path = folder / f"{name}.toml"
    path.write_text(BIPED_TOML.format(name=name, sole=sole))
    return path


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HRPSTOP_CACHE_DIR", str(tmp_path / "cache"))


def test_joint_without_origin_takes_the_spec_default(tmp_path):
    """The URDF spec makes <origin> optional (identity); this used to be a TypeError."""
    robot = get_robot(write_biped(tmp_path, pelvis_origin=False))
    model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path))
    np.testing.assert_allclose(model.body("torso").pos, [0.0, 0.0, 0.0])
    assert robot.mass == pytest.approx(12.0)


def test_an_impossible_inertia_is_balanced_with_a_warning_naming_the_link(tmp_path):
    """Romeo's URDF has links whose izz lost a digit (A + B < C): MuJoCo refuses them.

    They are replaced by the mean of their principal moments, as MuJoCo's
    balanceinertia does, and the warning names the link; valid links are untouched.
    """
    path = write_biped(tmp_path)
    urdf = tmp_path / "biped.urdf"
    bad = '<inertia ixx="0.001" iyy="0.001" izz="0.01" ixy="0" ixz="0" iyz="0"/>'
    text = urdf.read_text().replace(
        '<link name="l_thigh"><inertial><mass value="1.0"/><inertia ixx="0.01" iyy="0.01" '
        'izz="0.01" ixy="0" ixz="0" iyz="0"/>',
        f'<link name="l_thigh"><inertial><mass value="1.0"/>{bad}',
    )
    assert bad in text
    urdf.write_text(text)
    with pytest.warns(RobotWarning, match="l_thigh.*triangle inequality.*0.004"):
        robot = get_robot(path)
    model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path))
    np.testing.assert_allclose(model.body("l_thigh").inertia, [0.004] * 3)
    np.testing.assert_allclose(model.body("r_thigh").inertia, [0.01] * 3)


def test_srdf_state_joints_the_urdf_lacks_are_left_out_with_a_warning(tmp_path):
    """Romeo's SRDF names toe and eye joints its small URDF lacks; explicit joints stay strict."""
    path = write_biped(tmp_path)
    (tmp_path / "biped.srdf").write_text(
        '<robot name="biped"><group_state name="half_sitting" group="all">'
        '<joint name="l_knee" value="0.5"/><joint name="r_knee" value="0.5"/>'
        '<joint name="l_toe" value="0.1"/><joint name="eye_yaw" value="0"/>'
        "</group_state></robot>"
    )
    text = path.read_text().replace(
        "[half_sitting.joints]",
        '[half_sitting]\nsrdf_state = "half_sitting"\n[half_sitting.joints]',
    )
    path.write_text('srdf = "biped.srdf"\n' + text)
    with pytest.warns(RobotWarning, match="left out: eye_yaw, l_toe"):
        robot = get_robot(path)
    angles = dict(zip(robot.joint_names, robot.half_sitting, strict=True))
    assert angles["l_knee"] == pytest.approx(0.6)  # the explicit angle wins
    path.write_text(path.read_text().replace("r_knee = 0.6", "r_knee = 0.6\nr_toe = 0.1"))
    with pytest.warns(RobotWarning), pytest.raises(RobotError, match="r_toe"):
        get_robot(path)


def test_sole_inferred_from_collision_spheres_with_offset(tmp_path):
    robot = get_robot(write_biped(tmp_path))
    # Sphere bottoms at x in [-0.04, 0.10], y in [-0.03, 0.03], z = -0.055 below the ankle.
    assert robot.sole.length == pytest.approx(0.14)
    assert robot.sole.width == pytest.approx(0.06)
    assert robot.sole.ankle_to_heel == pytest.approx(0.07)
    assert robot.ankle_height == pytest.approx(0.055)
    model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_kinematics(model, data)
    sole = data.site("left_sole").xpos
    ankle = data.body("l_foot").xpos
    # The sole reference point is the patch centre, 0.03 m in front of the ankle.
    assert sole[0] - ankle[0] == pytest.approx(0.03, abs=1e-9)
    assert sole[2] == pytest.approx(0.0, abs=1e-6)  # on the floor (keyframe written to 6 digits)
    # The F/T site is above the sole point, so the ankle height is the sensor-to-sole distance.
    ft = data.site("left_ankle_ft").xpos
    np.testing.assert_allclose(ft[:2], sole[:2], atol=1e-9)
    # HRP-2's 0.05 m scaled by the half-width, 0.03 m of kairo's 0.069 m (5 mm margin: 0.025)
    assert robot.default_vl == pytest.approx(0.05 * 0.03 / 0.069)


def test_contact_parameters_reach_the_sole_geoms(tmp_path):
    robot = get_robot(write_biped(tmp_path))
    model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path))
    assert model.geom("left_sole_box").friction[0] == pytest.approx(0.8)


def test_leg_joints_come_from_the_structure_not_the_names(tmp_path):
    robot = get_robot(write_biped(tmp_path))
    assert set(robot.leg_joint_names) == {
        f"{s}_{j}" for s in "lr" for j in ("hip", "knee", "ankle_pitch", "ankle_roll")
    }
    assert robot.upper_body_joint_names == ("torso_joint",)
    # kairo: 12 leg joints, whatever their names.
    kairo = get_robot("kairo")
    assert len(kairo.leg_joint_names) == 12
    assert "chest_pitch" in kairo.upper_body_joint_names


def test_servo_gains_scale_with_mass(tmp_path):
    robot = get_robot(write_biped(tmp_path))
    knee = robot.servo_gains[robot.joint_index("l_knee")]
    torso = robot.servo_gains[robot.joint_index("torso_joint")]
    assert knee.kp == pytest.approx(30000.0 * 12.0 / 58.0)
    assert torso.kp == pytest.approx(1500.0 * 12.0 / 58.0)


def test_explicit_sole_and_gait_suggestion(tmp_path):
    sole = "length = 0.16\nwidth = 0.08\nankle_to_heel = 0.06\nankle_height = 0.055"
    robot = get_robot(write_biped(tmp_path, sole=sole))
    assert robot.sole.to_dict() == {"length": 0.16, "width": 0.08, "ankle_to_heel": 0.06}
    assert robot.gait.step_width == pytest.approx(0.16)  # soles below the hips
    assert 0.05 < robot.gait.step_length < 0.2
    assert 0.3 < robot.gait.single_support < 0.9
    assert robot.map_tc_max == robot.gait.single_support


def test_robot_check_cli_reports_engines_and_standing(tmp_path, capsys):
    path = write_biped(tmp_path)
    code = main(["robot", "check", str(path), "--seconds", "0.5", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert report["engines"]["max_frame_error"] < 1e-9
    assert report["engines"]["mass_mujoco"] == pytest.approx(12.0)
    assert report["robot"]["name"] == "biped"
    assert code == (0 if report["ok"] else 1)


@pytest.mark.parametrize(
    ("broken", "match"),
    [
        ({"knee_limit": False}, r"biped\.urdf: revolute joint 'l_knee' has no <limit"),
        (
            {"extra": '<joint name="slider" type="prismatic"><parent link="pelvis"/>'
             '<child link="box"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>'
             + _link("box", 0.5)},
            r"joint 'slider' has type 'prismatic'",
        ),
        ({"extra": _joint("ghost", "pelvis", "nowhere")}, r"refers to link 'nowhere'"),
        ({"extra": _joint("loop", "l_foot", "pelvis")}, r"link 'pelvis' is the child of two|cycle"),
    ],
)  # fmt: skip
def test_broken_urdfs_are_robot_errors_naming_file_and_element(tmp_path, broken, match):
    with pytest.raises(RobotError, match=match):
        get_robot(write_biped(tmp_path, **broken))


def test_broken_urdf_through_the_cli_is_an_error_not_a_traceback(tmp_path, capsys):
    path = write_biped(tmp_path, knee_limit=False)
    assert main(["robot", "info", str(path)]) == 2
    err = capsys.readouterr().err
    assert "hrpstop: error:" in err and "l_knee" in err and "Traceback" not in err


def test_not_xml_and_unknown_keys(tmp_path):
    path = write_biped(tmp_path)
    (tmp_path / "biped.urdf").write_text("<robot name='x'><link name='a'>")
    with pytest.raises(RobotError, match=r"biped\.urdf"):
        get_robot(path)
    bad = tmp_path / "typo.toml"
    bad.write_text("base_lnk = 'x'\n" + BIPED_TOML.format(name="typo", sole="infer = true"))
    with pytest.raises(RobotError, match=r"unknown key\(s\) \['base_lnk'\]"):
        get_robot(bad)
    with pytest.raises(RobotError, match="does not exist"):
        get_robot(tmp_path / "missing.toml")


def test_unknown_link_lists_the_links(tmp_path):
    path = write_biped(tmp_path)
    path.write_text(path.read_text().replace('base_link = "pelvis"', 'base_link = "hips"'))
    with pytest.raises(RobotError, match=r"base link 'hips' is not a link.*pelvis"):
        get_robot(path)


def test_mass_above_the_base_is_reported(tmp_path):
    path = write_biped(tmp_path, extra=_link("world_plate", 3.0)
                       + _joint("plate", "world_plate", "pelvis", kind="fixed"))  # fmt: skip
    with pytest.raises(RobotError, match=r"world_plate.*not below the base link"):
        get_robot(path)


def test_frames_pinocchio_would_move_are_detected(tmp_path):
    """A site on a body welded to a welded body: Pinocchio 4.1 drops the inner offset."""
    import pinocchio

    from hrpstop.robots.consistency import compare_models

    xml = textwrap.dedent("""
        <mujoco><worldbody>
          <body name="a" pos="0 0 1"><freejoint name="root"/>
            <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
            <body name="b" pos="0.1 0.2 0.3"><joint name="j" axis="0 1 0"/>
              <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
              <body name="c" pos="0.05 0.03 -0.2">
                <body name="e" pos="0.1 0 0"><site name="probe" pos="0 0.1 0"/></body>
              </body>
            </body>
          </body>
        </worldbody></mujoco>""")
    path = tmp_path / "welded.xml"
    path.write_text(xml)
    mj = mujoco.MjModel.from_xml_path(str(path))
    pin_model = pinocchio.buildModelFromMJCF(str(path))
    with pytest.raises(RobotError, match=r"site 'probe' is .* mm apart"):
        compare_models(mj, pin_model, mj.qpos0.copy())


def test_loader_attaches_feet_to_a_moving_body(tmp_path):
    """A welded ankle link (URDF fixed joint) must not put the sole site on a welded-welded body."""
    path = write_biped(tmp_path)
    urdf = (tmp_path / "biped.urdf").read_text()
    for side in "lr":  # insert a welded sensor link between the ankle roll link and the foot
        urdf = urdf.replace(
            f'<child link="{side}_foot"/><axis xyz="1 0 0"/>',
            f'<child link="{side}_ft"/><axis xyz="1 0 0"/>',
        )
        urdf = urdf.replace(
            "</robot>",
            _link(f"{side}_ft", 0.1)
            + _joint(f"{side}_ft_fix", f"{side}_ft", f"{side}_foot", "0.01 0 -0.01", kind="fixed")
            + "</robot>",
        )
    (tmp_path / "biped.urdf").write_text(urdf)
    robot = get_robot(path)  # compare_engines passes inside load_robot_file
    model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path))
    assert model.body_dofnum[model.body("left_foot").parentid] > 0  # parent moves


def test_register_robot_and_descriptions_are_accepted(tmp_path, monkeypatch):
    from hrpstop.robots import registry

    # Registered for this test only: other tests list the robots (pytest-xdist runs
    # them in any order in the same worker).
    monkeypatch.setattr(registry, "_FACTORIES", dict(registry._FACTORIES))
    path = write_biped(tmp_path, name="biped_reg")
    register_robot("biped-registered", path)
    assert "biped-registered" in list_robots()
    robot = get_robot("biped-registered")
    assert get_robot(robot) is robot
    with pytest.raises(RobotError, match="already registered"):
        register_robot("biped-registered", path)
    with pytest.raises(RobotError, match="built into hrpstop"):
        register_robot("kairo", path)
    register_robot("biped-registered", lambda: dataclasses.replace(robot, title="T"), replace=True)
    assert get_robot("biped-registered").title == "T"
    with pytest.raises(RobotError, match=r"unknown robot 'nobody'.*kairo"):
        get_robot("nobody")


def test_entry_point_plugins(monkeypatch, tmp_path):
    import importlib.metadata

    from hrpstop.robots import registry

    path = write_biped(tmp_path, name="plugged")
    (tmp_path / "plug_mod.py").write_text(
        f"ROBOT_FILE = {str(path)!r}\n\ndef not_a_robot():\n    return 42\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    group = registry.ENTRY_POINT_GROUP
    entries = [
        importlib.metadata.EntryPoint("plugged", "plug_mod:ROBOT_FILE", group),
        importlib.metadata.EntryPoint("wrong", "plug_mod:not_a_robot", group),
        importlib.metadata.EntryPoint("broken", "no_such_module:f", group),
    ]
    monkeypatch.setattr(registry.importlib.metadata, "entry_points", lambda group: entries)
    monkeypatch.setattr(registry, "_plugins_loaded", False)
    monkeypatch.setattr(registry, "_FACTORIES", dict(registry._FACTORIES))
    registry._named_robot.cache_clear()
    try:
        assert {"plugged", "wrong", "broken"} <= set(registry.list_robots())
        assert registry.get_robot("plugged").name == "plugged"
        with pytest.raises(RobotError, match="returned int, not a RobotDescription"):
            registry.get_robot("wrong")
        with pytest.raises(RobotError, match="cannot load entry point 'no_such_module:f'"):
            registry.get_robot("broken")
    finally:
        registry._named_robot.cache_clear()


def test_shipped_talos_file_matches_the_engines():
    from hrpstop.robots.consistency import compare_engines

    robot = get_robot("talos")
    assert robot.source.endswith("talos.toml")
    assert robot.dof == 30
    assert robot.mass == pytest.approx(90.272182)
    report = compare_engines(robot)
    assert report.max_frame_error < 1e-9 and report.max_com_error < 1e-9


def test_every_error_is_in_the_family(tmp_path):
    path = write_biped(tmp_path, knee_limit=False)
    with pytest.raises(HrpstopError):
        get_robot(path)


def test_example_g1_file_a_real_urdf_with_origin_less_joints():
    """Unitree G1's URDF has a fixed joint without <origin> (pelvis_contour_joint)."""
    from hrpstop.robots.consistency import compare_engines

    robot = get_robot(Path(__file__).resolve().parents[1] / "models" / "g1" / "g1.toml")
    assert robot.dof == 29
    assert robot.mass == pytest.approx(33.34, abs=0.01)
    assert robot.sole.to_dict() == {"length": 0.17, "width": 0.06, "ankle_to_heel": 0.085}
    assert robot.ankle_height == pytest.approx(0.035, abs=1e-6)
    assert robot.default_vl == pytest.approx(0.05 * 0.03 / 0.069)
    assert compare_engines(robot).max_frame_error < 1e-9


def test_example_romeo_file_loads_with_its_two_impossible_inertias_balanced():
    """Romeo's romeo_small.urdf: two links break A + B >= C; MuJoCo refused the model."""
    from hrpstop.robots.consistency import compare_engines

    path = Path(__file__).resolve().parents[1] / "models" / "romeo" / "romeo.toml"
    with pytest.warns(RobotWarning) as caught:
        robot = get_robot(path)
    repaired = sorted(
        name for name in ("RShoulderYawLink", "RElbowYawLink", "LShoulderYawLink")
        if any(repr(name) in str(w.message) for w in caught)
    )  # fmt: skip
    assert repaired == ["RElbowYawLink", "RShoulderYawLink"]  # the left side is valid
    assert robot.mass == pytest.approx(40.529, abs=0.001)
    assert compare_engines(robot).max_frame_error < 1e-9


def test_example_alexander_file_loads_without_any_collision_geometry():
    """IHMC Alexander's lower body: visual meshes only, so the sole is given; the SRDF's
    state names upper-body joints this URDF lacks (left out with a warning)."""
    from hrpstop.robots.consistency import compare_engines

    path = Path(__file__).resolve().parents[1] / "models" / "alexander" / "alexander.toml"
    with pytest.warns(RobotWarning):
        robot = get_robot(path)
    assert robot.mass == pytest.approx(49.08, abs=0.01)
    assert robot.sole.length == pytest.approx(0.20) and robot.sole.width == pytest.approx(0.088)
    assert compare_engines(robot).max_frame_error < 1e-9


def test_mjcf_robot_file_in_hrpstop_conventions(tmp_path):
    """A robot file may name an MJCF that already has hrpstop's sites, sensors and keyframe."""
    kairo_xml = Path(__file__).resolve().parents[1] / "models" / "kairo" / "kairo.xml"
    path = tmp_path / "k2.toml"
    path.write_text(
        f'name = "k2"\nmjcf = "{kairo_xml}"\nbase_link = "waist"\ntorso_link = "chest"\n'
        "[sole]\nlength = 0.2172\nwidth = 0.138\nankle_to_heel = 0.059\n"
        "[gait]\nsingle_support = 0.7\n"
    )
    robot = get_robot(path)
    kairo = get_robot("kairo")
    assert robot.joint_names == kairo.joint_names and robot.mass == kairo.mass
    assert robot.gait.single_support == 0.7 and robot.map_tc_max == 0.7
    assert robot.leg_joint_names == kairo.leg_joint_names


def _icub_like_biped(folder: Path, *, sole_joint: str = "fixed", sole_z: str = "0.055") -> Path:
    """The biped with iCub's conventions: a base link looking backwards (the legs'
    frames turned by π under it), foot links with z down, and separate sole links
    (origin on the sole bottom, x forward, z up) 0.03 m behind the ankle."""
    urdf = biped_urdf()
    for side in ("l", "r"):
        # Foot link z down: the ankle roll's child turned by π about x.
        urdf = urdf.replace(
            f'<joint name="{side}_ankle_roll" type="revolute"><origin xyz="0 0 0" rpy="0 0 0"/>',
            f'<joint name="{side}_ankle_roll" type="revolute">'
            f'<origin xyz="0 0 0" rpy="{np.pi} 0 0"/>',
        )
    urdf = urdf.replace(f"{SOLE_SPHERES}</link>", "</link>")  # mesh-free, sphere-free feet
    sole_parts = "".join(
        _link(f"{side}_sole", 0.0)
        + f'<joint name="{side}_sole_joint" type="{sole_joint}">'
        f'<origin xyz="-0.03 0 {sole_z}" rpy="{np.pi} 0 0"/><parent link="{side}_foot"/>'
        f'<child link="{side}_sole"/>'
        + ('<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/>'
           if sole_joint == "revolute" else "")
        + "</joint>"
        for side in ("l", "r")
    )  # fmt: skip
    # A root link looking backwards: the pelvis (and everything) turned by π under it.
    root = _link("root", 0.5) + _joint("turn", "root", "pelvis", kind="fixed").replace(
        'rpy="0 0 0"', f'rpy="0 0 {np.pi}"'
    )
    urdf = urdf.replace('<robot name="biped">', f'<robot name="biped">{root}{sole_parts}')
    (folder / "biped.urdf").write_text(urdf)
    toml = BIPED_TOML.format(
        name="backwards", sole="length = 0.14\nwidth = 0.06\nankle_to_heel = 0.04"
    )
    toml = toml.replace('base_link = "pelvis"', 'base_link = "root"').replace(
        'ankle_links = ["l_foot", "r_foot"]',
        'ankle_links = ["l_foot", "r_foot"]\nsole_links = ["l_sole", "r_sole"]',
    )
    path = folder / "backwards.toml"
    path.write_text(toml)
    return path


def test_sole_links_and_a_base_link_looking_backwards(tmp_path):
    """iCub's conventions (models/icub): the feet take the sole links' axes and the
    ankle height and offset they imply, and the base is turned to face the soles."""
    robot = get_robot(_icub_like_biped(tmp_path))  # compare_engines passes inside
    assert robot.ankle_height == pytest.approx(0.055)
    model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_kinematics(model, data)
    for site, ankle, y_sign in (
        ("left_sole", "l_foot", 1),
        ("right_sole", "r_foot", -1),
    ):
        sole = data.site(site)
        # The left foot is on the left of a robot facing +x, and its sole frame is flat
        # and points along +x.
        assert y_sign * sole.xpos[1] > 0.05
        np.testing.assert_allclose(sole.xmat.reshape(3, 3), np.eye(3), atol=1e-9)
        # The sole site is the sole link's origin: 0.03 m behind the ankle, on the floor.
        ankle_pos = data.body(ankle).xpos
        assert sole.xpos[0] - ankle_pos[0] == pytest.approx(-0.03, abs=1e-9)
        assert ankle_pos[2] - sole.xpos[2] == pytest.approx(0.055, abs=1e-9)
        assert sole.xpos[2] == pytest.approx(0.0, abs=1e-6)
    # The base body's axes face forward; the URDF's root link is turned by π under it.
    base = data.body("root").xmat.reshape(3, 3)
    np.testing.assert_allclose(base, np.eye(3), atol=1e-9)
    turned = data.body("root_urdf").xmat.reshape(3, 3)
    np.testing.assert_allclose(turned, np.diag([-1.0, -1.0, 1.0]), atol=1e-9)
    # The walking controller's suggestion sees a normal biped: soles 0.16 m apart.
    assert robot.gait.step_width == pytest.approx(0.16)


def test_sole_links_must_be_welded_below_the_ankle(tmp_path):
    with pytest.raises(
        RobotError, match=r"must be welded.*'l_sole_joint' between them is 'revolute'"
    ):
        get_robot(_icub_like_biped(tmp_path, sole_joint="revolute"))
    with pytest.raises(RobotError, match="z must point up from the sole bottom"):
        get_robot(_icub_like_biped(tmp_path, sole_z="-0.055"))


def test_sole_links_imply_the_ankle_height_and_offset(tmp_path):
    path = _icub_like_biped(tmp_path)
    path.write_text(
        path.read_text().replace(
            "ankle_to_heel = 0.04", "ankle_to_heel = 0.04\nankle_height = 0.05"
        )
    )
    with pytest.raises(RobotError, match=r"\['ankle_height'\] come from sole_links"):
        get_robot(path)


def test_a_robot_files_cache_key_is_the_same_in_every_process(tmp_path):
    """The mass that scales the servo gains is summed in a fixed order: a set's order
    changes with PYTHONHASHSEED, and with it the sum's last bit, the gains and the
    converted model's cache key (G1's plain file had two keys over five seeds)."""
    import os
    import subprocess
    import sys

    path = Path(__file__).resolve().parents[1] / "models" / "g1" / "g1_plain.toml"
    code = (
        "import warnings; warnings.simplefilter('ignore')\n"
        "import hrpstop.robots.urdf_config as uc\n"
        "keys = []; f = uc.HumanoidUrdfConfig.fingerprint\n"
        "uc.HumanoidUrdfConfig.fingerprint = lambda self: keys.append(f(self)) or keys[-1]\n"
        "from hrpstop.robots import get_robot\n"
        f"get_robot({str(path)!r}); print(sorted(set(keys)))\n"
    )
    seen = set()
    for seed in range(6):
        env = {**os.environ, "PYTHONHASHSEED": str(seed), "HRPSTOP_CACHE_DIR": str(tmp_path)}
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
        seen.add(out.stdout.strip())
    assert len(seen) == 1, seen
