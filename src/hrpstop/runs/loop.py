"""The one closed loop: tick a session until a condition, with observers.

Every run in hrpstop (a walk, a stop trial, a sweep's or a Monte Carlo's trial)
is this loop. What a run records, draws or judges is an :class:`Observer`:

* :class:`~hrpstop.runs.trace.TraceObserver` keeps the per-tick trace;
* :class:`FallJudge` ends the run when the robot falls;
* :class:`HookObserver` calls a plain function each tick (e.g. a rangefinder);
* :class:`~hrpstop.runs.stop_run.StopCommander` commands the stop when its
  trigger fires and ends the run when the robot rests;
* a Rerun recorder (:class:`hrpstop.viz.recording.RerunObserver`) logs it all.

Each tick the loop calls the observers in order; an observer may end the run
(:meth:`Loop.end`), and then the ones after it do not see that tick. Events
(text annotations with a time) go to every observer.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from hrpstop.control.walking import TickOutput
from hrpstop.robots.measurement import Measurement

if TYPE_CHECKING:
    from hrpstop.runs.session import Session

__all__ = ["FallJudge", "HookObserver", "Loop", "Observer"]


class Observer:
    """Something that watches a run; every method is optional (the defaults do nothing)."""

    def on_start(self, loop: Loop) -> None:
        """Before the first tick."""

    def on_tick(self, loop: Loop, out: TickOutput, meas: Measurement) -> None:
        """After each tick (controller, physics, sensors)."""

    def on_event(self, loop: Loop, time: float, text: str) -> None:
        """An annotation at plan time ``time`` [s]."""

    def on_command(self, loop: Loop, outcome: Any) -> None:
        """A stop was commanded (``outcome``: :class:`hrpstop.stopping.controller.StopOutcome`)."""

    def on_end(self, loop: Loop) -> None:
        """After the last tick (not called when the run raised)."""

    def on_abort(self, loop: Loop) -> None:
        """The run raised; release what was held (e.g. drop a half-written file)."""


class Loop:
    """Ticks ``session`` with ``observers`` until one ends the run or ``max_ticks`` pass.

    Attributes:
        session: The session being run.
        observers: The observers, called in this order.
        events: Every event of the run, ``(time [s], text)``.
        ended: Why the run ended (``"fall"``, ``"rest"``, ``"timeout"``,
            ``"duration"``), None while it runs.
        ticks: Ticks run so far.
    """

    def __init__(self, session: Session, observers: Sequence[Observer]) -> None:
        self.session = session
        self.observers = list(observers)
        self.events: list[tuple[float, str]] = []
        self.ended: str | None = None
        self.ticks = 0

    def event(self, time: float, text: str) -> None:
        """Record an annotation and hand it to every observer."""
        self.events.append((time, text))
        for obs in self.observers:
            obs.on_event(self, time, text)

    def command(self, outcome: Any) -> None:
        """Tell every observer that a stop was commanded."""
        for obs in self.observers:
            obs.on_command(self, outcome)

    def end(self, why: str) -> None:
        """End the run after this tick (the first reason given is kept)."""
        if self.ended is None:
            self.ended = why

    def run(self, max_ticks: int | None = None) -> Loop:
        """Run until an observer ends it, or for at most ``max_ticks`` ticks; return self."""
        try:
            for obs in self.observers:
                obs.on_start(self)
            while self.ended is None:
                if max_ticks is not None and self.ticks >= max_ticks:
                    self.ended = "duration"
                    break
                out, meas = self.session.tick()
                self.ticks += 1
                for obs in self.observers:
                    obs.on_tick(self, out, meas)
                    if self.ended is not None:
                        break
        except BaseException:
            for obs in self.observers:
                obs.on_abort(self)
            raise
        for obs in self.observers:
            obs.on_end(self)
        return self


class FallJudge(Observer):
    """Ends the run when the simulator reports a fall (:class:`hrpstop.sim.failure.FallCriteria`).

    Attributes:
        fell: Whether the robot fell.
        reason: Why.
        time: When, on the plan clock [s].
    """

    def __init__(self) -> None:
        self.fell = False
        self.reason: str | None = None
        self.time: float | None = None

    def on_tick(self, loop: Loop, out: TickOutput, meas: Measurement) -> None:
        """End the run at a fall."""
        if meas.fell:
            self.fell, self.reason, self.time = True, meas.fall_reason, out.time
            loop.event(out.time, f"fall: {meas.fall_reason}")
            loop.end("fall")


class HookObserver(Observer):
    """Calls ``hook(session, out, meas)`` each tick; a string it returns becomes an event."""

    def __init__(self, hook: Callable[[Session, TickOutput, Measurement], str | None]) -> None:
        self.hook = hook

    def on_tick(self, loop: Loop, out: TickOutput, meas: Measurement) -> None:
        """Call the hook."""
        text = self.hook(loop.session, out, meas)
        if text:
            loop.event(out.time, text)
