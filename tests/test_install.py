"""A wheel, installed without ``-e`` into a fresh venv, runs from another folder.

This is what a new user does: ``pip install hrpstop`` and then run the README's
main commands. The repository's ``models/`` folder is not there, so kairo's
MJCF must come from the package (built into the cache on first use) and TALOS
from its shipped robot file. Slow (a venv and a dependency install), run by CI.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


def _run(args: list[str], cwd: Path, env: dict[str, str], timeout: float) -> str:
    result = subprocess.run(
        args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False
    )
    assert result.returncode == 0, (
        f"{' '.join(map(str, args))} exited {result.returncode}\n"
        f"stdout:\n{result.stdout[-3000:]}\nstderr:\n{result.stderr[-3000:]}"
    )
    return result.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, Path, dict[str, str]]:
    """(venv bin dir, a folder outside the repository, environment) with the wheel installed."""
    root = tmp_path_factory.mktemp("install")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env["HRPSTOP_CACHE_DIR"] = str(root / "cache")  # a cold cache: nothing generated yet
    env.setdefault("MUJOCO_GL", "egl")
    wheels = root / "wheels"
    _run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(REPO)],
        cwd=root, env=env, timeout=600,
    )  # fmt: skip
    (wheel,) = wheels.glob("hrpstop-*.whl")
    venv = root / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], cwd=root, env=env, timeout=300)
    _run([str(venv / "bin" / "pip"), "install", "-q", str(wheel)], cwd=root, env=env, timeout=1800)
    elsewhere = root / "elsewhere"
    elsewhere.mkdir()
    return venv / "bin", elsewhere, env


def test_installed_robot_info_kairo(installed):
    bin_dir, elsewhere, env = installed
    info = json.loads(
        _run([str(bin_dir / "hrpstop"), "robot", "info", "kairo", "--json"], elsewhere, env, 300)
    )
    assert info["name"] == "kairo"
    assert info["dof"] == 28
    assert info["mass"] == pytest.approx(58.0)
    mjcf = Path(info["mjcf_path"])
    assert mjcf.is_relative_to(Path(env["HRPSTOP_CACHE_DIR"])), mjcf  # built, not the repo's
    assert mjcf.read_text() == (REPO / "models" / "kairo" / "kairo.xml").read_text()


def test_installed_package_is_not_the_checkout(installed):
    bin_dir, elsewhere, env = installed
    where = _run(
        [str(bin_dir / "python"), "-c", "import hrpstop; print(hrpstop.__file__)"],
        elsewhere, env, 120,
    ).strip()  # fmt: skip
    assert not Path(where).is_relative_to(REPO), where
    wheel_files = {p.name for p in Path(where).parent.joinpath("robots", "data").iterdir()}
    assert "talos.toml" in wheel_files


def test_installed_robot_info_talos_from_shipped_file(installed):
    bin_dir, elsewhere, env = installed
    info = json.loads(
        _run([str(bin_dir / "hrpstop"), "robot", "info", "talos", "--json"], elsewhere, env, 300)
    )
    assert info["dof"] == 30
    assert info["source"].endswith("robots/data/talos.toml")


def test_installed_short_stop(installed):
    bin_dir, elsewhere, env = installed
    out = _run([str(bin_dir / "hrpstop"), "stop", "--tc", "0.3", "--json"], elsewhere, env, 900)
    result = json.loads(out)
    assert result["commanded"] is True
    assert result["fell"] is False
    assert result["at_rest"] is True
    # The installed copy is this checkout's code (same digest), and not a git checkout.
    from hrpstop.provenance import digest_of

    source = Path(__file__).resolve().parents[1] / "src" / "hrpstop"
    assert result["provenance"]["source"] == digest_of(source)
    assert result["provenance"]["commit"] is None


def test_wheel_contents(tmp_path):
    """The wheel holds the robot data; built without installing anything."""
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(REPO)],
        check=True, capture_output=True, timeout=600,
    )  # fmt: skip
    (wheel,) = tmp_path.glob("hrpstop-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "hrpstop/robots/data/talos.toml" in names
    assert "hrpstop/py.typed" in names
