"""The command-line surfaces: every --help is quick, JSON outputs parse."""

import json
import subprocess
import sys

import pytest

from hrpstop.cli import build_parser, main


def _commands() -> list[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sorted(sub.choices)


def test_star_import_works():
    namespace: dict = {}
    exec("from hrpstop import *", namespace)
    assert "HrpstopError" in namespace


@pytest.mark.parametrize("command", _commands())
def test_every_command_has_help(command, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([command, "--help"])
    assert exit_info.value.code == 0
    assert command in capsys.readouterr().out


def test_gains_json(capsys):
    assert main(["gains", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {
        "integral_gain",
        "state_gain",
        "preview_gain",
        "closed_loop_spectral_radius",
    }
    assert len(out["state_gain"]) == 3 and len(out["preview_gain"]) == 320
    assert 0 < out["closed_loop_spectral_radius"] < 1
    # Kajita's convention: G_p(j) = -f_j is negative for the first previews
    assert out["preview_gain"][0] < 0


@pytest.mark.parametrize(
    "argv",
    [
        ["walk"],
        ["stop"],
        ["sweep"],
        ["map", "validate", "--out", "unused"],
    ],
)
def test_free_angular_momentum_is_the_no_form_of_the_l_task_switch(argv):
    """The issue's ``--free-angular-momentum`` turns the L task off, as ``--no-...`` does."""
    from hrpstop.cli._common import ik_gains_from

    parser = build_parser()
    assert parser.parse_args(argv).angular_momentum_task is None  # the robot's own
    free = parser.parse_args([*argv, "--free-angular-momentum"])
    assert free.angular_momentum_task is False
    assert ik_gains_from(free).free_angular_momentum is True
    on = parser.parse_args([*argv, "--angular-momentum-task"])
    assert ik_gains_from(on).free_angular_momentum is False


def test_bad_parameter_is_a_clear_error(capsys):
    assert main(["gains", "--zc", "-1", "--json"]) == 2
    assert "com_height" in capsys.readouterr().err


def test_console_script_runs():
    proc = subprocess.run(
        [sys.executable, "-m", "hrpstop.cli", "gains", "--dt", "0.01", "--json"],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    assert len(json.loads(proc.stdout)["preview_gain"]) == 160


def test_demo_writes_plot_and_summary(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["identical_before_command"] is True
    assert out["max_zmp_error_x_after_command"] > out["max_zmp_error_x_after_command_unmodified"]
    png = tmp_path / "stop_demo.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bench_preview(capsys):
    assert main(["bench", "--quick", "--only", "preview", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["preview_tick_us"] > 0


def test_walk_plot_writes_the_zmp_figure_and_refuses_another_suffix(tmp_path, capsys):
    png = tmp_path / "walk.png"
    assert main(["walk", "--steps", "1", "--plot", str(png), "--json"]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = json.loads(capsys.readouterr().out)
    assert out["plot"] == str(png)
    from hrpstop.provenance import source_digest

    assert out["provenance"]["source"] == source_digest()  # which code walked
    from hrpstop.robots.loading import robot_digest
    from hrpstop.robots.registry import get_robot

    assert out["robot_digest"] == robot_digest(get_robot("kairo"))  # ... which robot
    assert main(["walk", "--steps", "1", "--plot", str(tmp_path / "walk.pdf")]) == 2
    assert "must end in .png" in capsys.readouterr().err
    assert not (tmp_path / "walk.pdf").exists()
