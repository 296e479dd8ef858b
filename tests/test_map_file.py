"""Map files: round trip, parameter checks, damaged and foreign files, atomic writes, CLI."""

import dataclasses
import json
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hrpstop import MapError
from hrpstop.maps.build import CriteriaMap, build_map
from hrpstop.maps.config import GridSpec, MapConfig
from hrpstop.maps.io import load_map, save_map
from hrpstop.pattern.gait import WalkParams
from hrpstop.pattern.preview import PreviewParams

COARSE = MapConfig(grid=GridSpec(tc_step=0.1, ts1_step=0.05, s1_step=0.01))
TMP_OK = [HealthCheck.function_scoped_fixture]


@pytest.fixture(scope="module")
def cmap() -> CriteriaMap:
    return build_map(COARSE)


@pytest.fixture(scope="module")
def good_bytes(cmap, tmp_path_factory) -> bytes:
    path = tmp_path_factory.mktemp("map") / "good.npz"
    save_map(cmap, path)
    return path.read_bytes()


def test_round_trip_keeps_every_array_and_parameter(cmap, tmp_path):
    path = save_map(cmap, tmp_path / "m.npz")
    back = load_map(path, controller=COARSE.controller, walk=COARSE.walk, config=COARSE)
    assert back.config == COARSE
    for name in CriteriaMap.ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(cmap, name))
    assert back.t_f == cmap.t_f
    assert back.info["command_step"] == cmap.info["command_step"]


def test_other_parameters_are_named(cmap, tmp_path):
    path = save_map(cmap, tmp_path / "m.npz")
    with pytest.raises(MapError, match="com_height"):
        load_map(path, controller=PreviewParams(com_height=0.7))
    with pytest.raises(MapError, match=r"step_width.*step_length|step_length.*step_width"):
        load_map(path, walk=WalkParams(step_length=0.15, step_width=0.16))
    load_map(path, walk=dataclasses.replace(COARSE.walk, n_steps=17))  # n_steps does not matter
    with pytest.raises(MapError, match="vl_x"):
        load_map(path, config=dataclasses.replace(COARSE, vl_x=0.04))


@pytest.mark.parametrize("keep", [0, 10, 100, 1000, -200, -1])
def test_truncated_file_is_a_map_error(good_bytes, tmp_path, keep):
    path = tmp_path / "cut.npz"
    path.write_bytes(good_bytes[:keep])
    with pytest.raises(MapError):
        load_map(path)


@settings(max_examples=40, deadline=None, suppress_health_check=TMP_OK)
@given(pos=st.integers(0, 10**9), value=st.integers(0, 255))
def test_any_corrupted_byte_is_detected(good_bytes, tmp_path, pos, value):
    data = bytearray(good_bytes)
    pos %= len(data)
    if data[pos] == value:
        value = (value + 1) % 256
    data[pos] = value
    path = tmp_path / "bad.npz"
    path.write_bytes(bytes(data))
    try:
        back = load_map(path)
    except MapError:
        return
    # A flip the zip container tolerates (e.g. in an unused header field) must
    # leave the contents exactly intact, since the hash covers them.
    good = tmp_path / "good.npz"
    good.write_bytes(good_bytes)
    ref = load_map(good)
    for name in CriteriaMap.ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(ref, name))


def test_foreign_files_are_refused(tmp_path):
    other = tmp_path / "other.npz"
    np.savez(other, a=np.arange(3))
    with pytest.raises(MapError, match="not an hrpstop criteria map"):
        load_map(other)
    npy = tmp_path / "a.npy"
    np.save(npy, np.arange(3))
    with pytest.raises(MapError):
        load_map(npy)
    text = tmp_path / "t.npz"
    text.write_text("hello")
    with pytest.raises(MapError):
        load_map(text)
    with pytest.raises(MapError, match="does not exist"):
        load_map(tmp_path / "missing.npz")
    wrong = tmp_path / "wrong.npz"
    meta = json.dumps({"format": "hrpstop-criteria-map", "format_version": 99}).encode()
    np.savez(wrong, metadata=np.frombuffer(meta, dtype=np.uint8))
    with pytest.raises(MapError, match="version 99"):
        load_map(wrong)


def test_pickled_entries_are_never_loaded(tmp_path):
    path = tmp_path / "pickle.npz"
    np.savez(path, metadata=np.array([{"format": "hrpstop-criteria-map"}], dtype=object))
    with pytest.raises(MapError):
        load_map(path)


def test_a_failed_write_keeps_the_old_file(cmap, tmp_path, monkeypatch):
    path = save_map(cmap, tmp_path / "m.npz")
    before = path.read_bytes()

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", boom)
    with pytest.raises(OSError):
        save_map(cmap, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.npz"]
    assert zipfile.is_zipfile(path)


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "hrpstop", *args], capture_output=True, text=True, timeout=120
    )


def test_cli_build_query_plot(tmp_path):
    cfg_path = tmp_path / "map.toml"
    cfg_path.write_text(COARSE.to_toml())
    out = tmp_path / "m.npz"
    r = run_cli("map", "build", "--out", str(out), "--config", str(cfg_path), "--vl", "0.05")
    assert r.returncode == 0, r.stderr
    assert "map t_c" in r.stderr  # the progress bar goes to stderr
    q = run_cli("map", "query", str(out), "--tc", "0.5", "--json")
    assert q.returncode == 0, q.stderr
    res = json.loads(q.stdout)
    assert set(res) >= {"tc", "t_f", "ts1_range_y", "min_step", "s1_interval"}
    lo, hi = res["s1_interval"]
    assert lo <= res["min_step"]["s1"] <= hi
    assert res["ts1_range_y"][0] <= res["min_step"]["ts1"] <= res["ts1_range_y"][1]
    q2 = run_cli("map", "query", str(out), "--tc", "0.5", "--ts1", "0.8", "--json")
    assert json.loads(q2.stdout)["ts1"] == pytest.approx(0.8)
    bad = run_cli("map", "query", str(out), "--tc", "0.95", "--json")
    assert bad.returncode == 2 and "outside the map" in bad.stderr
    p = run_cli("map", "plot", str(out), "--out", str(tmp_path / "fig"))
    assert p.returncode == 0, p.stderr
    pngs = sorted(f.name for f in (tmp_path / "fig").glob("*.png"))
    assert {"fig4_criteria_2d.png", "fig7_criteria_y.png", "fig8_min_step.png"} <= set(pngs)
    assert all((tmp_path / "fig" / n).read_bytes()[:4] == b"\x89PNG" for n in pngs)


def test_cli_bad_parameters_leave_the_old_map(tmp_path, good_bytes):
    out = tmp_path / "m.npz"
    out.write_bytes(good_bytes)
    r = run_cli("map", "build", "--out", str(out), "--vl", "nan")
    assert r.returncode == 2 and "vl_x" in r.stderr
    assert out.read_bytes() == good_bytes
