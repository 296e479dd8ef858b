"""A Rerun recording of a run, as an observer of the one closed loop."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from hrpstop.runs.loop import Loop, Observer
from hrpstop.viz.recording import TrialRecorder

__all__ = ["RerunObserver"]


class RerunObserver(Observer):
    """Writes ``path``: every tick's bodies, ZMPs, CoMs, polygon and feet targets, and the events.

    The file is written to a temporary name and renamed at the end of the run;
    a run that raises leaves no file (and an earlier good one untouched).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = path
        self.recorder: TrialRecorder | None = None

    def on_start(self, loop: Loop) -> None:
        """Open the recording on the session's scene."""
        self.recorder = TrialRecorder(self.path, loop.session.sim.model)

    def on_tick(self, loop: Loop, out: Any, meas: Any) -> None:
        """Log the tick."""
        assert self.recorder is not None
        feet = np.stack([out.feet[s].pose_xyz_yaw for s in ("left", "right")])
        self.recorder.log_tick(
            out.time,
            loop.session.sim.data,
            meas.zmp_in_world,
            out.pattern.zmp_ref_in_world,
            out.pattern.zmp_in_world,
            meas.com_in_world,
            out.com_target_in_world,
            meas.support_polygon_in_world,
            feet,
        )

    def on_event(self, loop: Loop, time: float, text: str) -> None:
        """Log an annotation."""
        if self.recorder is not None:
            self.recorder.event(time, text)

    def on_command(self, loop: Loop, outcome: Any) -> None:
        """Log the stop: the command, s1 and T_s1, the new landing."""
        import rerun as rr

        assert self.recorder is not None
        rec = self.recorder.rec
        rec.set_time("sim_time", duration=outcome.time)
        rec.log("stop/command", rr.TextLog(outcome.event_text()))
        if outcome.s1 is not None and outcome.ts1 is not None:
            rec.log("stop/s1", rr.Scalars(outcome.s1))
            rec.log("stop/ts1", rr.Scalars(outcome.ts1))
        if outcome.landing is not None:
            rec.log(
                "world/stop/landing",
                rr.Points3D(
                    [[outcome.landing.x, outcome.landing.y, 0.003]],
                    colors=[[200, 0, 200]],
                    radii=0.02,
                ),
            )

    def on_end(self, loop: Loop) -> None:
        """Close and rename the file."""
        if self.recorder is not None:
            self.recorder.close()

    def on_abort(self, loop: Loop) -> None:
        """Drop the half-written file."""
        if self.recorder is not None:
            self.recorder.abort()
