"""Map defaults scaled to the robot (V_L, the t_c grid, z_c), and robot files on Dask workers."""

import dataclasses
import os
import shutil
from pathlib import Path

import pytest

from hrpstop.cli import main
from hrpstop.errors import ConfigError, HrpstopError
from hrpstop.maps.build import MapBuilder
from hrpstop.maps.config import GridSpec, MapConfig
from hrpstop.maps.io import load_map
from hrpstop.pattern.ending import StopEnding
from hrpstop.robots.description import SoleGeometry
from hrpstop.robots.registry import get_robot
from hrpstop.runs.spec import TrialSpec
from hrpstop.stopping.mapcache import config_key
from hrpstop.stopping.methods.map3d import map_config

TALOS_FILE = Path(__file__).parents[1] / "src" / "hrpstop" / "robots" / "data" / "talos.toml"
COARSE = GridSpec(s1_step=0.01, tc_step=0.1, ts1_step=0.05)  # a map in well under a second
COARSE_TOML = "[grid]\ns1_step = 0.01\ntc_step = 0.1\nts1_step = 0.05\n"


def test_kairo_keeps_the_papers_vl_and_its_map_config():
    kairo = get_robot("kairo")
    assert kairo.default_vl == 0.05  # exactly, not approximately
    spec = TrialSpec(robot="kairo")
    old = MapConfig(controller=spec.preview, walk=spec.walk, ending=StopEnding.of(None))
    new = spec.map_config()
    assert new == old
    assert config_key(new) == config_key(old)  # the same cache file: no kairo result changes
    assert map_config(spec.method_context()) == old  # what map3d / map2d / online build
    assert new.vl_2d == 0.10  # the previous method's V_L: twice kairo's, the paper's 0.10 m


def test_a_6cm_wide_sole_gets_vl_22mm_and_its_own_cache_file():
    kairo = get_robot("kairo")
    narrow = dataclasses.replace(
        kairo, name="narrow", sole=SoleGeometry(length=0.2172, width=0.06, ankle_to_heel=0.059)
    )
    # HRP-2's share of the half-width (0.05 of 0.069 m), not the 0.054 m to its heel
    assert narrow.default_vl == pytest.approx(0.05 * 0.03 / 0.069, abs=1e-12)
    cfg = TrialSpec(robot=narrow).map_config()
    assert cfg.vl_x == cfg.vl_y == pytest.approx(0.05 * 0.03 / 0.069, abs=1e-12)
    assert config_key(cfg) != config_key(TrialSpec(robot=kairo).map_config())
    assert TrialSpec(robot=narrow).map_config(vl=0.04).vl_x == 0.04  # an explicit V_L wins


def test_the_previous_methods_vl_keeps_the_papers_ratio_unless_a_base_gives_it():
    kairo = get_robot("kairo")
    narrow = dataclasses.replace(
        kairo, name="narrow", sole=SoleGeometry(length=0.2172, width=0.06, ankle_to_heel=0.059)
    )
    spec = TrialSpec(robot=narrow)
    assert spec.map_config().vl_2d == pytest.approx(2 * narrow.default_vl, abs=1e-12)
    assert spec.map_config(vl=0.03).vl_2d == pytest.approx(0.06, abs=1e-12)
    base = MapConfig(grid=COARSE, vl_2d=0.08)
    assert spec.map_config(base=base).vl_2d == 0.08  # a given map config's own wins


def test_a_06s_single_support_gets_a_map_ending_at_06s():
    kairo = get_robot("kairo")
    quick = dataclasses.replace(
        kairo, name="quick", gait=dataclasses.replace(kairo.gait, single_support=0.6)
    )
    assert quick.map_tc_max == 0.6
    spec = TrialSpec(robot=quick)
    with pytest.raises(ConfigError, match="after the end of single support"):
        MapConfig(controller=spec.preview, walk=spec.walk)  # the old way: the paper's grid
    cfg = spec.map_config(base=MapConfig(grid=COARSE))
    assert cfg.grid.tc_max == 0.6 and cfg.grid.ts1_2d == 0.6
    cmap = MapBuilder(cfg).build()
    assert cmap.tc[-1] == pytest.approx(0.6, abs=1e-12)
    assert cmap.tc.size == 7


def test_the_s1_range_and_ts1_span_follow_the_gait_unless_a_base_gives_them():
    """HRP-2's -0.2..0.3 m and 1.6 s are its 0.2 m steps and 0.8 s single support:
    a 0.1 m, 0.4 s gait searches -0.1..0.15 m and 0.8 s (kairo: the first test)."""
    kairo = get_robot("kairo")
    small = dataclasses.replace(
        kairo,
        name="small",
        gait=dataclasses.replace(kairo.gait, step_length=0.1, single_support=0.4),
    )
    grid = TrialSpec(robot=small).map_config().grid
    assert (grid.s1_min, grid.s1_max) == pytest.approx((-0.1, 0.15), abs=1e-12)
    assert grid.ts1_span == pytest.approx(0.8, abs=1e-12)
    assert grid.tc_max == pytest.approx(0.4, abs=1e-12)
    paper = GridSpec()
    assert (paper.s1_min, paper.s1_max, paper.ts1_span) == (-0.2, 0.3, 1.6)
    # A given map config (a --config file) keeps its own ranges.
    base = MapConfig(grid=dataclasses.replace(COARSE, s1_min=-0.3, ts1_span=1.2))
    given = TrialSpec(robot=small).map_config(base=base).grid
    assert (given.s1_min, given.s1_max, given.ts1_span) == (-0.3, 0.3, 1.2)


def test_map_build_for_a_robot_file(tmp_path, capsys):
    from hrpstop.control.walking_config import cart_table_height

    (tmp_path / "coarse.toml").write_text(COARSE_TOML)
    out = tmp_path / "talos.npz"
    argv = ["map", "build", "--robot", str(TALOS_FILE), "--config", str(tmp_path / "coarse.toml")]
    assert main([*argv, "--out", str(out), "--no-progress"]) == 0
    cfg = load_map(out).config
    talos = get_robot(TALOS_FILE)
    assert cfg.controller.com_height == cart_table_height(talos)
    assert abs(cfg.controller.com_height - 0.814) > 0.01  # not the paper's z_c
    assert cfg.walk.step_width == talos.gait.step_width == 0.17
    assert cfg.vl_x == talos.default_vl and cfg.grid.tc_max == talos.map_tc_max
    assert cfg.grid.s1_step == 0.01  # the config file's resolution is kept
    good = out.read_bytes()
    capsys.readouterr()

    # bad input: a clear message, and the good file left as it was
    assert main(["map", "build", "--robot", "nobody", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "unknown robot 'nobody'" in err and "kairo" in err and "talos" in err
    missing = str(tmp_path / "missing.toml")
    assert main(["map", "build", "--robot", missing, "--out", str(out)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main([*argv, "--vl", "-0.01", "--out", str(out)]) == 2
    assert "vl_x" in capsys.readouterr().err
    assert out.read_bytes() == good


def test_robot_files_become_absolute_paths(tmp_path, monkeypatch):
    from hrpstop.robustness.montecarlo import MonteCarloConfig
    from hrpstop.robustness.spec import parse_spec
    from hrpstop.runs.sweep import SweepConfig

    shutil.copy(TALOS_FILE, tmp_path / "talos.toml")
    monkeypatch.chdir(tmp_path)
    here = str(tmp_path / "talos.toml")
    assert TrialSpec(robot="talos.toml").robot == here
    assert SweepConfig(robot="talos.toml").robot == here
    mc = MonteCarloConfig(parse_spec(""), trials=1, methods=("finish-step",), robot="talos.toml")
    assert mc.robot == here
    assert TrialSpec(robot="talos").robot == "talos"  # names stay names
    with pytest.raises(HrpstopError, match="does not exist"):
        MonteCarloConfig(parse_spec(""), trials=1, robot="nothere.toml")


def test_robot_file_on_a_dask_worker_in_another_directory(tmp_path, monkeypatch):
    """The lead runs from the robot file's folder; the worker process runs elsewhere."""
    distributed = pytest.importorskip("distributed")
    import hrpstop
    from hrpstop.robustness.montecarlo import MonteCarloConfig, run_montecarlo
    from hrpstop.robustness.spec import parse_spec

    robot_dir, elsewhere = tmp_path / "robot", tmp_path / "elsewhere"
    robot_dir.mkdir()
    elsewhere.mkdir()
    shutil.copy(TALOS_FILE, robot_dir / "talos.toml")
    src = str(Path(hrpstop.__file__).parents[1])  # the worker imports this hrpstop
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]))
    monkeypatch.chdir(elsewhere)
    with (
        distributed.LocalCluster(
            n_workers=1,
            threads_per_worker=1,
            processes=True,  # a worker process with its own working directory
            host="127.0.0.1",
            protocol="tcp",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        monkeypatch.chdir(robot_dir)
        (worker_cwd,) = client.run(os.getcwd).values()
        (worker_hrpstop,) = client.run(lambda: __import__("hrpstop").__file__).values()
        assert Path(worker_cwd) == elsewhere and worker_hrpstop == hrpstop.__file__
        cfg = MonteCarloConfig(
            parse_spec(""),
            trials=1,
            methods=("finish-step",),
            robot="talos.toml",
            n_steps=2,
            first_step=0,
            tc=0.2,
        )
        result = run_montecarlo(cfg, tmp_path / "out", scheduler=cluster.scheduler_address)
    assert result["complete"] and result["summary"]["run"]["backend"] == "dask"
    (line,) = result["lines"]
    assert line["walk_fell"] is None
    assert line["results"]["finish-step"]["failed"] is not None


def test_the_stabilizers_state_feedback_scales_with_the_sole():
    from hrpstop.control.stabilizer import StabilizerGains, stabilizer_gains_for

    kairo = get_robot("kairo")
    # kairo: the defaults, exactly, but for its own force-difference gain (robots/kairo.py)
    assert stabilizer_gains_for(kairo) == StabilizerGains(force=3.5e-5)
    narrow = dataclasses.replace(
        kairo, name="narrow", sole=SoleGeometry(length=0.2172, width=0.06, ankle_to_heel=0.059)
    )
    assert stabilizer_gains_for(narrow).state_feedback == pytest.approx(0.01 * 0.069 / 0.03)
    wide = dataclasses.replace(kairo, sole=SoleGeometry(0.25, 0.2, 0.1))
    assert stabilizer_gains_for(wide).state_feedback == 0.01  # wider than kairo's: kairo's
    filed = dataclasses.replace(narrow, stabilizer_defaults=(("state_feedback", 0.015),))
    assert stabilizer_gains_for(filed).state_feedback == 0.015  # a robot file's value wins
