"""Atomic writes: all or nothing, with a normal file's permissions."""

import os
import stat

import pytest

from hrpstop.atomic import atomic_path, atomic_write_text


def test_a_written_file_gets_the_permissions_of_a_new_file(tmp_path):
    mask = os.umask(0o022)
    try:
        path = tmp_path / "out.txt"
        atomic_write_text(path, "ok")
        assert stat.S_IMODE(path.stat().st_mode) == 0o644  # not mkstemp's 0o600
    finally:
        os.umask(mask)


def test_an_error_leaves_the_good_file_and_no_temporary(tmp_path):
    path = tmp_path / "out.txt"
    atomic_write_text(path, "good")
    with pytest.raises(RuntimeError), atomic_path(path) as tmp:
        tmp.write_text("half")
        raise RuntimeError("stopped half-way")
    assert path.read_text() == "good"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]
