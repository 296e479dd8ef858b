"""The stop ending is one value: the map's criteria, the plan edit and the run agree on it."""

import json
import math

import numpy as np
import pytest

from hrpstop import ConfigError
from hrpstop.cli import main
from hrpstop.maps.io import save_map
from hrpstop.maps.responses import StopGeometry
from hrpstop.runs.spec import StopTrigger, TrialSpec
from hrpstop.runs.trial import run_trial


def spec_for(kind, **kw):
    trigger = StopTrigger(tc=0.4, step=3)
    return TrialSpec(robot="kairo", n_steps=6, method="map3d", trigger=trigger, ending=kind, **kw)


@pytest.mark.parametrize("kind", ["close", "direct"])
def test_each_ending_runs_the_reference_its_criteria_assumed(kind):
    done = run_trial(spec_for(kind))
    method, o = done.trial.method, done.run.outcome
    assumed = method.map.config.ending  # what the map's criteria were computed for
    assert assumed.kind == kind and done.result.ending == kind
    assert not done.result.metrics.fell, done.result.metrics.fall_reason
    # The plan installed at the command is the plan edit with that same ending ...
    expected = done.trial.plan.with_stop(o.step_index, o.s1, o.ts1, assumed)
    assert o.plan == expected
    assert len(o.plan.steps) == len(done.trial.plan.steps[: o.step_index]) + (
        2 if kind == "close" else 1
    )
    # ... and the ZMP reference the robot executed after the command is that plan's.
    arr = done.run.trace.arrays()
    after = arr["time"] > o.time + 1e-9
    np.testing.assert_allclose(
        arr["zmp_ref"][after], expected.zmp_reference().sample(arr["time"][after]), atol=1e-9
    )
    # The maps' analytic stop geometry reads the same value (one ramp for "direct").
    geometry = StopGeometry.of(done.trial.plan, o.step_index, assumed)
    assert math.isnan(geometry.second_offset) == (kind == "direct")


def test_a_map_file_of_another_ending_is_refused(tmp_path):
    direct = spec_for("direct").stop_method().map
    path = tmp_path / "direct.npz"
    save_map(direct, path)
    assert spec_for(None, map_path=str(path)).stop_method().ending.kind == "direct"  # the map's
    with pytest.raises(ConfigError, match="built for the ending"):
        spec_for("close", map_path=str(path)).stop_method()


def test_stop_cli_runs_the_direct_ending(capsys):
    code = main(["stop", "--tc", "0.3", "--step", "3", "--steps", "6", "--ending", "direct",
                 "--json"])  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and not out["fell"], out["fall_reason"]
    assert out["ending"] == "direct" and out["method"] == "map3d" and out["phase"] == "single"
    assert out["steps_after_command"] == 1  # the modified step, no closing step


def test_stop_cli_bad_input_is_a_clear_error(capsys):
    assert main(["stop", "--tc", "0.3", "--obstacle-at", "1", "--obstacle-distance", "1"]) == 2
    assert "not both" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["stop", "--tc", "0.3", "--ending", "sideways"])


def test_the_ending_takes_the_robots_gait_timings():
    import dataclasses

    from hrpstop.pattern.ending import StopEnding
    from hrpstop.pattern.gait import WalkParams

    paper = WalkParams()
    assert StopEnding.for_walk(paper) == StopEnding()  # kairo and TALOS: the paper's ending
    quick = dataclasses.replace(paper, single_support=0.5, double_support=0.2)
    ending = StopEnding.of(None, quick)
    assert (ending.kind, ending.double_support, ending.closing_single_support) == (
        "close", 0.2, 0.5,
    )  # fmt: skip
    assert StopEnding.of("direct", quick).double_support == 0.2
    assert StopEnding.of({"kind": "direct"}, quick).double_support == 0.1  # given: as given
    assert StopEnding.of("close") == StopEnding()  # without a walk: the paper's
    spec = TrialSpec(robot="kairo", ending="direct")
    assert spec.ending == StopEnding(kind="direct")
    assert spec.map_config().ending == StopEnding(kind="direct")
