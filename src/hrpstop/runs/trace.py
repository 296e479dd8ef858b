"""The per-tick record of a run, and the observer that keeps it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hrpstop.control.walking import TickOutput
from hrpstop.robots.measurement import Measurement
from hrpstop.runs.loop import Loop, Observer

__all__ = ["Trace", "TraceObserver"]


@dataclass
class Trace:
    """Per-tick record of a run (lists of arrays, stacked on demand)."""

    time: list[float] = field(default_factory=list)
    zmp_ref: list[np.ndarray] = field(default_factory=list)
    zmp_cart: list[np.ndarray] = field(default_factory=list)
    zmp_measured: list[np.ndarray] = field(default_factory=list)
    com_ref: list[np.ndarray] = field(default_factory=list)
    com_measured: list[np.ndarray] = field(default_factory=list)
    support_margin: list[float] = field(default_factory=list)
    polygons: list[np.ndarray] = field(default_factory=list)
    feet_targets: list[np.ndarray] = field(default_factory=list)  # (2, 4) per tick
    qpos: list[np.ndarray] = field(default_factory=list)
    events: list[tuple[float, str]] = field(default_factory=list)  # (time [s], text)

    def add(self, out: TickOutput, meas: Measurement, qpos: np.ndarray) -> None:
        """Record one tick."""
        self.time.append(out.time)
        self.zmp_ref.append(out.pattern.zmp_ref_in_world)
        self.zmp_cart.append(out.pattern.zmp_in_world)
        self.zmp_measured.append(meas.zmp_in_world)
        self.com_ref.append(out.com_target_in_world)
        self.com_measured.append(meas.com_in_world)
        self.support_margin.append(meas.support_margin)
        self.polygons.append(meas.support_polygon_in_world)
        self.feet_targets.append(np.stack([out.feet[s].pose_xyz_yaw for s in ("left", "right")]))
        self.qpos.append(qpos.copy())

    def arrays(self) -> dict[str, np.ndarray]:
        """The per-tick series as arrays."""
        keys = (
            "time",
            "zmp_ref",
            "zmp_cart",
            "zmp_measured",
            "com_ref",
            "com_measured",
            "support_margin",
            "feet_targets",
            "qpos",
        )
        return {k: np.asarray(getattr(self, k)) for k in keys}


class TraceObserver(Observer):
    """Adds every tick to ``trace``; with ``record=False`` only the ticks after a stop command.

    Attributes:
        trace: The trace being filled.
        command_index: Number of ticks recorded when the stop was commanded (the
            first tick after the command is ``trace.time[command_index]``).
    """

    def __init__(self, trace: Trace | None = None, record: bool = True) -> None:
        self.trace = Trace() if trace is None else trace
        self.recording = record
        self.command_index: int | None = None

    def on_tick(self, loop: Loop, out: TickOutput, meas: Measurement) -> None:
        """Record the tick."""
        if self.recording:
            self.trace.add(out, meas, loop.session.sim.data.qpos)

    def on_command(self, loop: Loop, outcome: Any) -> None:
        """Record from now on."""
        self.command_index = len(self.trace.time)
        self.recording = True

    def on_end(self, loop: Loop) -> None:
        """Keep the run's events with the trace."""
        self.trace.events = list(loop.events)
