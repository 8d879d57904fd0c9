"""DAQP (dense dual active-set, Arnström et al.) through its native ``daqp.Model`` workspace.

The filter's Hessian P is constant, so the backend hands DAQP the problem in least-distance
form: with P = R^T R (Cholesky, computed once) and x = R^-1 z,

    min 1/2 z^T z + (R^-T q)^T z   s.t.   [R^-1; G R^-1] z within [lb, ub; -inf, h]

(the transformation DAQP itself makes; done here with one BLAS product per tick, in about the same
time as DAQP's own update of A with P: 0.9-1.1x for the filter's problems, 25 December 2026;
either way DAQP's update of the rows, not its solve, is most of the time). The workspace is
allocated once in :meth:`setup`; each tick f, the rows and the bounds are updated in place and the
solve starts from the previous working set (DAQP keeps it in the workspace), which is the warm
start for successive ticks. The box bounds are general rows here, in the same order, so the duals
keep DAQP's layout (variables first, then G's rows).
"""

from __future__ import annotations

import time
from typing import Any

import daqp
import numpy as np
from scipy.linalg import solve_triangular

from ..qp_problem import QPProblem
from .base import Backend, SolveResult, SolveStatus

#: DAQP exit flags (https://darnstrom.github.io/daqp/parameters)
_STATUS = {
    1: SolveStatus.SOLVED,
    2: SolveStatus.SOLVED,  # soft-optimal (soft constraints are not used here)
    -1: SolveStatus.INFEASIBLE,
    -2: SolveStatus.FAILED,  # cycling
    -3: SolveStatus.FAILED,  # unbounded
    -4: SolveStatus.ITERATION_LIMIT,
    -5: SolveStatus.FAILED,  # non-convex
    -6: SolveStatus.FAILED,  # initial working set overdetermined
    -7: SolveStatus.TIME_LIMIT,
}

#: DAQP's infinity (DAQP_INF in its C sources; its Python API exports no constant).
_INF = 1e30


class DaqpBackend(Backend):
    """Native DAQP with a persistent workspace."""

    name = "daqp"

    def __init__(self, *, time_limit: float | None = 0.02, max_iterations: int = 1000) -> None:
        super().__init__(time_limit=time_limit, max_iterations=max_iterations)
        self._model: Any = None  # a daqp.Model once set up (daqp has no stubs)
        self._shape: tuple[int, int] | None = None

    def _bounds(self, problem: QPProblem) -> None:
        """Write DAQP's stacked bounds [variable bounds; rows] into the workspace's arrays (the
        rows' lower bounds stay -inf)."""
        self._upper_x[...] = problem.ub
        self._upper_rows[...] = problem.h
        self._lower_x[...] = problem.lb

    def _factor(self, P: np.ndarray) -> None:
        """R^-1 for P = R^T R, and the rows' first block (the box bounds on x = R^-1 z)."""
        upper = np.linalg.cholesky(P).T  # raises LinAlgError when P is not positive definite
        self._inverse = solve_triangular(upper, np.eye(P.shape[0]))
        self._inverse_t = self._inverse.T
        self._rows[: P.shape[0]] = self._inverse
        self._P = P

    def _transform(self, problem: QPProblem) -> None:
        """Write G R^-1 into the rows and the linear term R^-T q into its array."""
        np.matmul(problem.G, self._inverse, out=self._g_rows)
        np.matmul(self._inverse_t, problem.q, out=self._linear)

    def setup(self, problem: QPProblem) -> None:
        start = time.perf_counter()
        n, m = problem.n, problem.m
        self._upper = np.empty(n + m)
        self._lower = np.full(n + m, -_INF)
        self._rows = np.empty((n + m, n))
        self._linear = np.empty(n)
        # views written every tick (in place: DAQP reads the arrays handed to update)
        self._upper_x, self._upper_rows = self._upper[:n], self._upper[n:]
        self._lower_x, self._g_rows = self._lower[:n], self._rows[n:]
        self._factor(problem.P)
        self._bounds(problem)
        self._transform(problem)
        model = daqp.Model()
        model.setup(np.eye(n), self._linear, self._rows, self._upper, self._lower)
        settings = model.settings
        settings["iter_limit"] = self.max_iterations
        if self.time_limit is not None:
            settings["time_limit"] = self.time_limit
        model.settings = settings
        self._model = model
        self._shape = (n, m)
        self.setup_time = time.perf_counter() - start
        self.is_setup = True
        self._fresh = True

    def solve(self, problem: QPProblem, warm_start=None) -> SolveResult:
        setup_time = 0.0
        if self._model is None or self._shape != (problem.n, problem.m):
            self.setup(problem)
            setup_time = self.setup_time
        start = time.perf_counter()
        if not self._fresh:
            if problem.P is not self._P:
                self._factor(problem.P)
            self._bounds(problem)
            self._transform(problem)
            self._model.update(f=self._linear, A=self._rows, bupper=self._upper, blower=self._lower)
        self._fresh = False
        z, _, flag, info = self._model.solve()
        elapsed = time.perf_counter() - start
        status = _STATUS.get(int(flag), SolveStatus.FAILED)
        solved = status is SolveStatus.SOLVED
        return self._finish(
            self._inverse @ z if solved else None,
            status,
            info.get("iterations", -1),
            elapsed,
            setup_time=setup_time,
            raw_status=int(flag),
            extras={"lam": info.get("lam")},
        )
