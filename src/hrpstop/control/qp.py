r"""The one QP shape the whole-body IK solves, behind a small backend switch.

.. math::

    \min_x \tfrac12 x^\top H x + g^\top x
    \quad\text{s.t.}\quad A x = b,\quad l \le x \le u

Backends (all dense, all exact active-set or proximal methods):

* ``"daqp"``: DAQP's dual active-set method called directly (default; fastest
  here, see ``docs/rmc.md``);
* ``"proxsuite"``: ProxQP's dense solver with box constraints, warm-started from
  the previous tick's solution;
* ``"qpsolvers:<name>"``: any solver through the ``qpsolvers`` front end (kept for
  benchmarks and cross-checks; the front end's checks cost tens of microseconds).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hrpstop.errors import ConfigError

__all__ = ["QP_BACKENDS", "QpSolution", "QpSolver"]

QP_BACKENDS = ("daqp", "proxsuite", "qpsolvers:daqp", "qpsolvers:proxqp")
_INF = 1e30  # DAQP's infinity
_DAQP_STATUS = {1: "daqp exitflag 1"}  # the usual answer, without formatting it each tick


@dataclass(frozen=True)
class QpSolution:
    """A QP's answer."""

    x: np.ndarray  # (n,)
    solved: bool  # the backend reported an optimal (feasible) solution
    status: str  # the backend's own status, for messages


class QpSolver:
    """Solves ``min ½xᵀHx + gᵀx  s.t.  Ax = b, lb ≤ x ≤ ub`` with one backend.

    Args:
        backend: One of :data:`QP_BACKENDS`.
        n: Number of variables.
        n_eq: Number of equality rows.
    """

    def __init__(self, backend: str, n: int, n_eq: int) -> None:
        if backend not in QP_BACKENDS:
            raise ConfigError(f"qp_backend={backend!r} is unknown; valid: {list(QP_BACKENDS)}")
        self.backend = backend
        self.n, self.n_eq = n, n_eq
        self._prox = None
        if backend == "daqp":
            import daqp

            self._daqp = daqp  # the module: see __reduce__ for copies and pickles
            # Per number of equality rows: DAQP upper and lower bound buffers, senses.
            self._daqp_bounds: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        elif backend == "proxsuite":
            import proxsuite

            self._proxsuite = proxsuite
        else:
            import qpsolvers

            self._qpsolvers = qpsolvers
            self._name = backend.split(":", 1)[1]

    def __reduce__(self) -> tuple:
        """Copy or pickle as a fresh solver of the same shape.

        Modules and a warm-started ProxQP workspace cannot be copied; the copy's
        first solve starts cold.
        """
        return (QpSolver, (self.backend, self.n, self.n_eq))

    def solve(
        self,
        H: np.ndarray,  # (n, n)
        g: np.ndarray,  # (n,)
        A: np.ndarray,  # (n_eq, n)
        b: np.ndarray,  # (n_eq,)
        lb: np.ndarray,  # (n,), -inf allowed
        ub: np.ndarray,  # (n,), +inf allowed
    ) -> QpSolution:
        """Solve one instance (``A`` may have zero rows only if built with ``n_eq=0``)."""
        if self.backend == "daqp":
            bounds = self._daqp_bounds.get(A.shape[0])
            if bounds is None:
                m = self.n + A.shape[0]
                sense = np.zeros(m, dtype=np.int32)
                sense[self.n :] = 5  # DAQP's flag for an equality row
                bounds = (np.empty(m), np.empty(m), sense)
                self._daqp_bounds[A.shape[0]] = bounds
            upper, lower, sense = bounds
            n = self.n
            np.minimum(ub, _INF, out=upper[:n])
            np.maximum(lb, -_INF, out=lower[:n])
            upper[n:] = b
            lower[n:] = b
            x, _, flag, _ = self._daqp.solve(H, g, A, upper, lower, sense)
            status = _DAQP_STATUS.get(flag) or f"daqp exitflag {flag}"
            return QpSolution(np.asarray(x), flag == 1, status)
        if self.backend == "proxsuite":
            return self._solve_prox(H, g, A, b, lb, ub)
        x = self._qpsolvers.solve_qp(H, g, A=A, b=b, lb=lb, ub=ub, solver=self._name)
        if x is None:
            return QpSolution(np.zeros(self.n), False, f"qpsolvers:{self._name} found no solution")
        return QpSolution(np.asarray(x), True, f"qpsolvers:{self._name} solved")

    def _solve_prox(self, H, g, A, b, lb, ub) -> QpSolution:
        prox = self._proxsuite.proxqp
        lb = np.maximum(lb, -1e20)
        ub = np.minimum(ub, 1e20)
        if self._prox is None or self._prox_neq != A.shape[0]:
            qp = prox.dense.QP(self.n, A.shape[0], 0, True)
            qp.settings.eps_abs = 1e-9
            qp.settings.initial_guess = prox.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            qp.settings.verbose = False
            qp.init(H, g, A, b, None, None, None, lb, ub)
            self._prox, self._prox_neq = qp, A.shape[0]
        else:
            self._prox.update(H, g, A, b, None, None, None, lb, ub)
        self._prox.solve()
        status = self._prox.results.info.status
        solved = status == prox.QPSolverOutput.PROXQP_SOLVED
        return QpSolution(np.array(self._prox.results.x), solved, f"proxsuite {status}")
