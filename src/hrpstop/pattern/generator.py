"""The real-time pattern generator: preview control on both horizontal axes.

It ticks every ``dt`` and reads the previewed ZMP reference from a sampled
buffer. :meth:`PatternGenerator.replace_reference` swaps the future at any tick
without touching the controller state, which is what makes the emergent stop
possible (paper Sec. II-A).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hrpstop.errors import PlanError
from hrpstop.pattern.preview import PreviewController, PreviewGains, simulate_batch
from hrpstop.pattern.reference import ZmpReference

__all__ = ["PatternGenerator", "PatternSample"]


@dataclass(frozen=True)
class PatternSample:
    """Output of one tick, at time ``time`` [s]."""

    time: float  # [s]
    com_in_world: np.ndarray  # (x, y) [m]
    com_velocity_in_world: np.ndarray  # [m/s]
    com_acceleration_in_world: np.ndarray  # [m/s²]
    zmp_in_world: np.ndarray  # cart-table ZMP (x, y) [m]
    zmp_ref_in_world: np.ndarray  # reference at the same instant [m]


class PatternGenerator:
    """Tick-by-tick CoM generation from a swappable ZMP reference.

    Args:
        gains: Preview gains (their ``params.dt`` is the tick period).
        reference: The ZMP reference to follow from tick 0.
        initial_com_in_world: Initial CoM (x, y) [m]; default the reference at t=0.
            The cart starts at rest.
    """

    def __init__(
        self,
        gains: PreviewGains,
        reference: ZmpReference,
        initial_com_in_world: np.ndarray | None = None,
    ) -> None:
        self.gains = gains
        self.dt = gains.params.dt
        self.n_preview = gains.f.size
        self.tick = 0
        self.reference = reference
        self._samples = self._sample_from(reference, 0, np.empty((0, 2)))
        start = self._samples[0] if initial_com_in_world is None else initial_com_in_world
        self.controller = PreviewController(gains, np.asarray(start, dtype=float)[:2])

    # ---- reference ---------------------------------------------------------------------
    def _sample_from(self, ref: ZmpReference, tick: int, head: np.ndarray) -> np.ndarray:
        end_tick = max(math.ceil(ref.end_time / self.dt), tick) + self.n_preview + 2
        return np.concatenate([head[:tick], ref.sample_ticks(tick, end_tick - tick, self.dt)])

    def replace_reference(self, reference: ZmpReference, at_tick: int | None = None) -> None:
        """Follow ``reference`` from tick ``at_tick`` (default: the current tick) on.

        The samples before ``at_tick`` are kept, so the past is untouched and the
        controller state is not changed.

        Raises:
            PlanError: If ``at_tick`` is before the current tick (a swap into the past).
        """
        at_tick = self.tick if at_tick is None else int(at_tick)
        if at_tick < self.tick:
            raise PlanError(
                f"cannot swap the reference at tick {at_tick} (t={at_tick * self.dt:.3f} s): the "
                f"generator is already at tick {self.tick}; valid: at_tick >= {self.tick}"
            )
        self.reference = self.reference.spliced(at_tick * self.dt, reference)
        self._samples = self._sample_from(reference, at_tick, self._samples)

    def window(self) -> np.ndarray:
        """Reference samples p^ref_k .. p^ref_{k+N}, (N+1, 2) [m]."""
        k, n = self.tick, self.n_preview
        if k + n + 1 > self._samples.shape[0]:
            pad = np.repeat(self._samples[-1:], k + n + 1 - self._samples.shape[0] + 64, axis=0)
            self._samples = np.concatenate([self._samples, pad])
        return self._samples[k : k + n + 1]

    # ---- ticking -----------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Time of the current state [s]."""
        return self.tick * self.dt

    def step(self) -> PatternSample:
        """Advance one tick and return the state at the new time."""
        window = self.window()
        self.controller.step(window[0], window)
        self.tick += 1
        return self.sample_of_state(None)

    def sample_of_state(self, sample: PatternSample | None) -> PatternSample:
        """The sample of the controller's current state.

        For a state changed after :meth:`step` (by
        :class:`hrpstop.control.cart_limit.CartZmpLimit`); ``sample``'s reference
        is kept. None: a fresh sample of this tick.
        """
        state = self.controller.state
        return PatternSample(
            time=self.time,
            com_in_world=state[0].copy(),
            com_velocity_in_world=state[1].copy(),
            com_acceleration_in_world=state[2].copy(),
            zmp_in_world=self.controller.zmp,
            zmp_ref_in_world=self.window()[0].copy() if sample is None else sample.zmp_ref_in_world,
        )

    def run(self, n_ticks: int) -> dict[str, np.ndarray]:
        """Tick ``n_ticks`` times; return stacked ``time``, ``com``, ``zmp``, ``zmp_ref`` arrays."""
        out = [self.step() for _ in range(n_ticks)]
        return {
            "time": np.array([s.time for s in out]),
            "com": np.array([s.com_in_world for s in out]),
            "com_velocity": np.array([s.com_velocity_in_world for s in out]),
            "zmp": np.array([s.zmp_in_world for s in out]),
            "zmp_ref": np.array([s.zmp_ref_in_world for s in out]),
        }

    def predict(self, n_ticks: int) -> np.ndarray:
        """The ZMP the generator will produce over the next ``n_ticks`` if nothing is swapped.

        Returns:
            (n_ticks, 2) cart-table ZMP [m] at ticks k+1 .. k+n_ticks.
        """
        return self._predict(n_ticks)["zmp"][:, 1:].T

    def predict_state(self, n_ticks: int) -> np.ndarray:
        """The cart state over the next ``n_ticks`` if nothing is swapped.

        Returns:
            (n_ticks, 3, 2): [x, ẋ, ẍ] per axis [m, m/s, m/s²] at ticks k+1 .. k+n_ticks.
        """
        return self._predict(n_ticks)["state"][:, 1:].transpose(1, 2, 0)

    def _predict(self, n_ticks: int) -> dict[str, np.ndarray]:
        k, n = self.tick, self.n_preview
        self.window()
        need = k + n_ticks + n + 1
        if need > self._samples.shape[0]:
            pad = np.repeat(self._samples[-1:], need - self._samples.shape[0], axis=0)
            self._samples = np.concatenate([self._samples, pad])
        refs = self._samples[k:need].T  # (2, T)
        c = self.controller
        return simulate_batch(
            self.gains,
            refs,
            n_ticks,
            initial_state=c.state.T,
            initial_prev_state=c.prev_state.T,
            initial_jerk=c.jerk,
        )
