r"""Cart-table model and Kajita's ZMP preview control in incremental form.

The cart-table model (Kajita 2003) is a triple integrator with the CoM jerk as
input and the ZMP as output, sampled with period ``dt``:

.. math::

    \mathbf x_{k+1} = A \mathbf x_k + B u_k, \qquad
    p_k = C \mathbf x_k = x_k - \frac{z_c}{g} \ddot x_k,

with :math:`\mathbf x = [x, \dot x, \ddot x]` in [m], [m/s], [m/s²] and
:math:`u` in [m/s³].

Optimal preview control with integral action (Katayama 1985) works on the
augmented state :math:`\tilde{\mathbf x}_k = [e_k, \Delta\mathbf x_k]` with
:math:`e_k = p_k - p^{ref}_k` and :math:`\Delta\mathbf x_k = \mathbf x_k - \mathbf x_{k-1}`.
The input increment is the paper's eq. (1):

.. math::

    \Delta u_k = -K \tilde{\mathbf x}_k + \sum_{i=1}^{N} f_i \, \Delta p^{ref}_{k+i}.

**Sign convention.** ``K = [K_e, K_x]`` multiplies the augmented state with a
minus sign; ``f_i`` multiplies the reference *increments* with a plus sign
(``f_i > 0`` for the first previews). Summing eq. (1) from a state at rest at
the origin gives Kajita's form

.. math::

    u_k = -G_i \sum_{j\le k} e_j - G_x \mathbf x_k - \sum_{j=1}^{N} G_p(j)\, p^{ref}_{k+j}

with :math:`G_i = K_e`, :math:`G_x = K_x` and :math:`G_p(j) = -f_j`.

The incremental form matters when the previewed future is swapped: the summed
form makes the jerk jump by :math:`\sum_j f_j (p^{new}_{k+j} - p^{old}_{k+j})`,
while eq. (1) only sees the change of the *increments*, so the controller state
never has to be touched.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg

from hrpstop.constants import CONTROL_DT, GRAVITY
from hrpstop.errors import ConfigError, check_finite, check_positive

__all__ = [
    "PreviewController",
    "PreviewGains",
    "PreviewParams",
    "simulate_batch",
]


@dataclass(frozen=True)
class PreviewParams:
    """Parameters of the cart-table preview controller."""

    com_height: float = 0.814  # z_c [m]
    gravity: float = GRAVITY  # g [m] / [s]²
    dt: float = CONTROL_DT  # sampling period [s]
    preview_time: float = 1.6  # preview horizon [s]
    qe: float = 1.0  # weight of the ZMP error [1] / [m]²
    r: float = 1e-6  # weight of the jerk increment [1] / ([m] / [s]³)²

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            check_finite(field.name, getattr(self, field.name))
        check_positive("com_height", self.com_height)
        check_positive("gravity", self.gravity)
        check_positive("dt", self.dt)
        check_positive("qe", self.qe)
        check_positive("r", self.r)
        if self.preview_time < self.dt:
            raise ConfigError(
                f"preview_time={self.preview_time} is shorter than dt={self.dt}; "
                "the preview horizon must hold at least one sample"
            )
        if self.dt > 0.1:
            raise ConfigError(f"dt={self.dt} s is too coarse; valid: 0 < dt <= 0.1 s")

    @property
    def preview_steps(self) -> int:
        """Number N of previewed samples."""
        return round(self.preview_time / self.dt)

    @property
    def omega(self) -> float:
        """Natural frequency sqrt(g / z_c) of the linear inverted pendulum [1/s]."""
        return math.sqrt(self.gravity / self.com_height)

    def to_dict(self) -> dict[str, float]:
        """Return the parameters as a plain dict."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class PreviewGains:
    """Gains of eq. (1) and the discrete model they were computed for.

    Attributes:
        params: The parameters the gains belong to.
        A: Cart-table state matrix, (3, 3).
        B: Cart-table input matrix, (3,).
        C: ZMP output row, (3,).
        K: State feedback gain on [e, Δx], (4,).
        f: Preview gains f_1..f_N on the reference increments, (N,).
        closed_loop: Ã - B̃K, (4, 4).
    """

    params: PreviewParams
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    K: np.ndarray
    f: np.ndarray
    closed_loop: np.ndarray

    @classmethod
    def from_params(cls, params: PreviewParams | None = None) -> PreviewGains:
        """Solve the discrete Riccati equation and build the gains."""
        params = PreviewParams() if params is None else params
        dt, zc, g = params.dt, params.com_height, params.gravity
        A = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        B = np.array([dt**3 / 6.0, dt * dt / 2.0, dt])
        C = np.array([1.0, 0.0, -zc / g])
        At = np.zeros((4, 4))
        At[0, 0] = 1.0
        At[0, 1:] = C @ A
        At[1:, 1:] = A
        Bt = np.concatenate([[C @ B], B])[:, None]  # (4, 1)
        Q = np.diag([params.qe, 0.0, 0.0, 0.0])
        R = np.array([[params.r]])
        P = scipy.linalg.solve_discrete_are(At, Bt, Q, R)
        denom = float(params.r + (Bt.T @ P @ Bt)[0, 0])
        K = (Bt.T @ P @ At)[0] / denom  # (4,)
        Ac = At - Bt @ K[None, :]
        n = params.preview_steps
        f = np.empty(n)
        # f_i = (R + B̃ᵀPB̃)⁻¹ B̃ᵀ (Ãcᵀ)^{i-1} P Ĩ with Ĩ = [1, 0, 0, 0]; the reference
        # enters the error dynamics as -Δp^ref, hence the plus sign in eq. (1).
        vec = P[:, 0].copy()
        for i in range(n):
            f[i] = (Bt[:, 0] @ vec) / denom
            vec = Ac.T @ vec
        return cls(params=params, A=A, B=B, C=C, K=K, f=f, closed_loop=Ac)

    @property
    def integral_gain(self) -> float:
        """Kajita's G_i (gain on the summed ZMP error)."""
        return float(self.K[0])

    @property
    def state_gain(self) -> np.ndarray:
        """Kajita's G_x (gain on the cart state), (3,)."""
        return self.K[1:].copy()

    @property
    def kajita_preview_gain(self) -> np.ndarray:
        """Kajita's G_p(j) = -f_j, (N,)."""
        return -self.f

    @cached_property
    def spectral_radius(self) -> float:
        """Largest eigenvalue modulus of the closed loop Ã - B̃K (< 1 means stable)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.closed_loop))))


class PreviewController:
    """One axis (or several, stacked) of the preview controller, stepped tick by tick.

    The controller owns the cart state and the last state (for Δx) and nothing
    about the future: at every tick the caller hands it the reference now and
    over the preview window, so the future can be replaced at any tick without
    touching the state (the paper's key property).

    Args:
        gains: Preview gains.
        position: Initial CoM position per axis [m], shape (n_axes,). The cart
            starts at rest there with zero velocity and acceleration.
    """

    def __init__(self, gains: PreviewGains, position: np.ndarray | float) -> None:
        self.gains = gains
        pos = np.atleast_1d(np.asarray(position, dtype=float))
        self.state = np.zeros((3, pos.size))  # rows [x, ẋ, ẍ], one column per axis
        self.state[0] = pos
        self.prev_state = self.state.copy()
        self.jerk = np.zeros(pos.size)  # u_{k-1} [m/s³]
        # Hoisted for the tick (A·x, B·u as plain arrays).
        self._A = gains.A
        self._B = gains.B[:, None]
        self._C = gains.C
        self._Ke = gains.K[0]
        self._Kx = gains.K[1:]
        self._f = gains.f

    @property
    def zmp(self) -> np.ndarray:
        """Cart-table ZMP p_k = x - z_c/g ẍ per axis [m]."""
        return self._C @ self.state

    def step(self, ref_now: np.ndarray, ref_window: np.ndarray) -> np.ndarray:
        """Advance one tick.

        Args:
            ref_now: p^ref_k per axis [m], (n_axes,).
            ref_window: p^ref_{k}..p^ref_{k+N} per axis [m], (N+1, n_axes). The
                first row must equal ``ref_now``.

        Returns:
            The new cart state x_{k+1}, (3, n_axes).
        """
        err = self._C @ self.state - ref_now
        dx = self.state - self.prev_state
        # Δp^ref_{k+1..k+N}: np.diff's subtraction, without its call overhead.
        d_ref = ref_window[1:] - ref_window[:-1]
        du = -self._Ke * err - self._Kx @ dx + self._f @ d_ref
        self.jerk = self.jerk + du
        self.prev_state = self.state
        self.state = self._A @ self.state + self._B * self.jerk
        return self.state

    def move_zmp(self, zmp: np.ndarray) -> None:
        """Redo the last :meth:`step` with the jerk whose new ZMP is ``zmp`` [m], (n_axes,).

        x_{k+1} = A x_k + B u and p_{k+1} = C x_{k+1}, so a jerk change Δu moves
        the new ZMP by (C B) Δu and the new state by B Δu. The next step's
        increment starts from the changed jerk.
        """
        du = (np.asarray(zmp, dtype=float) - self._C @ self.state) / (self._C @ self._B[:, 0])
        self.jerk = self.jerk + du
        self.state = self.state + self._B * du

    def snapshot(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return copies of (state, prev_state, jerk) for a later :meth:`restore`."""
        return self.state.copy(), self.prev_state.copy(), self.jerk.copy()

    def restore(self, snap: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        """Restore a :meth:`snapshot`."""
        self.state, self.prev_state, self.jerk = (a.copy() for a in snap)


def feedforward(gains: PreviewGains, refs: np.ndarray, n_ticks: int) -> np.ndarray:
    """Preview term Σ_i f_i Δp^ref_{k+i} for k = 0..n_ticks-1 of each row of ``refs``.

    Args:
        gains: Preview gains.
        refs: References p^ref_0..p^ref_{T}, shape (batch, T+1) with T >= n_ticks - 1 + N.
        n_ticks: Number of ticks to evaluate.

    Returns:
        Array (batch, n_ticks).
    """
    n = gains.f.size
    d = np.diff(refs, axis=1)  # d[:, j] = p_{j+1} - p_j
    # ff[k] = Σ_{i=1..N} f_i d[k+i-1]: a correlation, done as one matrix product
    # over a strided window view (exact, no FFT round-off).
    windows = np.lib.stride_tricks.sliding_window_view(d, n, axis=1)[:, :n_ticks]
    return windows @ gains.f


def simulate_batch(
    gains: PreviewGains,
    refs: np.ndarray,
    n_ticks: int,
    initial_state: np.ndarray | None = None,
    initial_prev_state: np.ndarray | None = None,
    initial_jerk: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Simulate many references at once (the vectorised batch path).

    The closed loop is linear in the initial condition and the reference, so
    responses superpose; this function is the plain evaluation of eq. (1) for a
    batch of references, exactly as :class:`PreviewController` would tick it.

    Args:
        gains: Preview gains.
        refs: References sampled at ``dt`` from tick 0, (batch, T+1) with
            T >= n_ticks - 1 + N (the preview must be available for every tick).
        n_ticks: Number of ticks to simulate.
        initial_state: Cart state at tick 0, (batch, 3); default at rest at refs[:, 0].
        initial_prev_state: State at tick -1, (batch, 3); default equal to the initial state.
        initial_jerk: u_{-1}, (batch,); default 0.

    Returns:
        ``state`` (batch, n_ticks+1, 3) for ticks 0..n_ticks, ``zmp`` (batch, n_ticks+1),
        ``error`` (batch, n_ticks+1) = zmp - refs[:, :n_ticks+1], ``jerk`` (batch, n_ticks).
    """
    refs = np.atleast_2d(np.asarray(refs, dtype=float))
    batch, length = refs.shape
    n = gains.f.size
    if length < n_ticks + n:
        raise ConfigError(
            f"refs has {length} samples; simulating {n_ticks} ticks with a preview of {n} "
            f"needs at least {n_ticks + n}"
        )
    ff = feedforward(gains, refs, n_ticks)
    x = np.zeros((batch, 3))
    if initial_state is None:
        x[:, 0] = refs[:, 0]
    else:
        x[:] = initial_state
    xp = x.copy() if initial_prev_state is None else np.array(initial_prev_state, dtype=float)
    u = np.zeros(batch) if initial_jerk is None else np.array(initial_jerk, dtype=float)
    A, B, C = gains.A, gains.B, gains.C
    Ke, Kx = gains.K[0], gains.K[1:]
    states = np.empty((batch, n_ticks + 1, 3))
    jerks = np.empty((batch, n_ticks))
    states[:, 0] = x
    for k in range(n_ticks):
        err = x @ C - refs[:, k]
        u = u - Ke * err - (x - xp) @ Kx + ff[:, k]
        xp = x
        x = x @ A.T + u[:, None] * B
        states[:, k + 1] = x
        jerks[:, k] = u
    zmp = states @ C
    return {
        "state": states,
        "zmp": zmp,
        "error": zmp - refs[:, : n_ticks + 1],
        "jerk": jerks,
    }
