"""Romeo (models/romeo/romeo.toml) in MuJoCo: the stops at the start of a single support.

There the paper's rule takes the longest landing time (T_s1 1.34-1.55 s) with a full
step backwards, and the swing foot hangs behind at lift height for over a second.
Romeo's ankle (-30 deg of dorsiflexion) reaches its limit. Held as hard as a standing
foot, the swing foot then made the whole-body IK raise the body 15 mm and straighten the
standing knee to its limit, and the robot fell backwards. A swing foot now yields to
its own leg's limits (``IkGains.swing_foot_yields``).
"""

from __future__ import annotations

from pathlib import Path

from hrpstop.control.ik_interface import IkGains
from hrpstop.control.walking_config import WalkingConfig
from hrpstop.runs.spec import StopTrigger, TrialSpec
from hrpstop.runs.trial import run_trial

ROMEO_FILE = Path(__file__).resolve().parents[1] / "models" / "romeo" / "romeo.toml"


def _romeo_stop(tc: float, step: int = 4, config: WalkingConfig | None = None) -> dict:
    spec = TrialSpec(
        robot=ROMEO_FILE, method="map3d", trigger=StopTrigger(tc=tc, step=step),
        controller=WalkingConfig() if config is None else config,
    )  # fmt: skip
    result = run_trial(spec).result
    return {**result.to_row(), **result.balance}


def test_romeo_stops_early_in_a_single_support_and_falls_when_the_swing_foot_is_hard():
    summary = _romeo_stop(0.1)
    assert summary["rule"] == "max_ts1" and summary["ts1"] > 1.3  # [s]
    assert not summary["failed"], summary["failure_reason"]
    assert summary["edge_time"] == 0.0 and summary["min_support_margin"] > 0.01  # [m]
    assert summary["swing_yield_time"] > 0.5  # [s], the ankle was at its limit that long
    # Negative control: the swing foot held hard whatever its leg's limits.
    hard = _romeo_stop(0.1, config=WalkingConfig(ik_gains=IkGains(swing_foot_yields=False)))
    assert hard["failed"]
    assert hard["swing_yield_time"] == 0.0
    assert hard["edge_time"] > 0.1  # [s]
