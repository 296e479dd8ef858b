"""Which code produced a result: the source digest, the commit, and the study keys."""

import json
import shutil

import pytest

from hrpstop import provenance as prov
from hrpstop.robustness import config as mc_config
from hrpstop.robustness.montecarlo import MonteCarloConfig, OutputFolderError, run_montecarlo
from hrpstop.robustness.spec import parse_spec


def _package_copy(tmp_path):
    root = tmp_path / "hrpstop"
    shutil.copytree(prov._PACKAGE, root, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def test_the_digest_follows_every_byte_and_name_of_the_package_not_its_caches(tmp_path):
    root = _package_copy(tmp_path)
    base = prov.digest_of(root)
    assert base == prov.source_digest()  # the copy is the code this process runs
    (root / "__pycache__").mkdir(exist_ok=True)
    (root / "__pycache__" / "x.cpython-311.pyc").write_bytes(b"\x00bytecode")
    (root / "stray.pyc").write_bytes(b"\x00")
    assert prov.digest_of(root) == base  # bytecode is not source
    module = root / "control" / "stabilizer.py"
    text = module.read_text()
    module.write_text(text.replace("dcm: float = 2.0", "dcm: float = 2.5", 1))
    assert prov.digest_of(root) != base  # a changed default, no new config field
    module.write_text(text)
    assert prov.digest_of(root) == base
    module.rename(root / "control" / "stabilizer2.py")
    assert prov.digest_of(root) != base  # the same bytes under another name


def test_a_package_outside_a_checkout_has_no_commit(tmp_path, monkeypatch):
    monkeypatch.setattr(prov, "_PACKAGE", _package_copy(tmp_path))
    prov.source_commit.cache_clear()
    try:
        assert prov.source_commit() is None
    finally:
        prov.source_commit.cache_clear()


def test_the_report_sentence_says_whether_the_data_came_from_this_code():
    here = prov.provenance()
    assert "came from this code" in prov.source_note(here, "the trials")
    other = dict(here, source="0123456789abcdef", commit="abc")
    note = prov.source_note(other, "the trials")
    assert "other code" in note and "0123456789abcdef" in note and prov.source_digest() in note
    assert "not recorded" in prov.source_note(None)
    assert "not recorded" in prov.source_note({"source": None, "commit": None})


def test_a_study_folder_cannot_be_resumed_by_other_code(tmp_path, monkeypatch):
    """The controller's repr is in the key, but a code change without a new field was not:
    the source digest is, so such a folder is refused instead of mixing two codes."""
    cfg = MonteCarloConfig(parse_spec("push=1"), 1, seed=3, methods=("finish-step",),
                           n_steps=4, first_step=1)  # fmt: skip
    run_montecarlo(cfg, tmp_path, workers=1, max_new_trials=0)
    head = json.loads((tmp_path / "params.json").read_text())
    assert head["params"]["source"] == prov.source_digest()
    key = cfg.key()
    monkeypatch.setattr(prov, "source_digest", lambda: "0123456789abcdef")
    mc_config._key.cache_clear()
    try:
        assert cfg.key() != key
        with pytest.raises(OutputFolderError, match=r"other parameters.*source"):
            run_montecarlo(cfg, tmp_path, workers=1, max_new_trials=0)
    finally:
        mc_config._key.cache_clear()
    runs = [json.loads(t) for t in (tmp_path / "runs.jsonl").read_text().splitlines()]
    assert runs[0]["commit"] == prov.source_commit()


def test_an_edited_robot_file_is_another_robot_and_another_study(tmp_path):
    """The study key held the robot's name only: an edited robot file resumed the old
    trials. The robot digest (its compiled scene and description) is in the key now."""
    from pathlib import Path

    from hrpstop.robots.loading import robot_digest
    from hrpstop.robots.registry import get_robot

    original = Path(__file__).resolve().parents[1] / "models" / "g1" / "g1.toml"
    here, edited = tmp_path / "a" / "g1.toml", tmp_path / "b" / "g1.toml"
    for path in (here, edited):
        path.parent.mkdir()
    text = original.read_text()
    here.write_text(text)
    assert "left_elbow_joint = 0.6" in text
    edited.write_text(text.replace("left_elbow_joint = 0.6", "left_elbow_joint = 0.5"))
    # The same file elsewhere is the same robot (no machine paths in the digest) ...
    assert robot_digest(get_robot(str(here))) == robot_digest(get_robot(str(original)))
    # ... and one changed joint angle of its half-sitting posture is another one.
    assert robot_digest(get_robot(str(edited))) != robot_digest(get_robot(str(here)))
    keys = [
        MonteCarloConfig(parse_spec("push=1"), 1, robot=str(p), n_steps=4, first_step=1).key()
        for p in (here, edited)
    ]
    assert keys[0] != keys[1]


def test_the_command_line_says_which_code_it_is(capsys):
    from hrpstop.cli import main

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("hrpstop 0.1.0 (source ") and prov.source_digest() in out
