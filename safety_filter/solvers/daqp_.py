"""DAQP (dense dual active-set, Arnström et al.) through its native ``daqp.Model`` workspace.

The workspace is allocated once in :meth:`setup`; each tick H is kept (it is constant), f, A and the
bounds are updated in place and the solve starts from the previous working set (DAQP keeps it in
the workspace), which is the warm start for successive ticks.
"""

from __future__ import annotations

import time

import numpy as np

from ..qp_problem import QPProblem
from .base import Backend, SolveResult, SolveStatus

try:
    import daqp
except ImportError:  # pragma: no cover - optional dependency
    daqp = None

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

_INF = 1e30


class DaqpBackend(Backend):
    """Native DAQP with a persistent workspace."""

    name = "daqp"

    def __init__(self, *, time_limit: float = 0.02, max_iterations: int = 1000) -> None:
        if daqp is None:
            from ..exceptions import MissingDependencyError

            raise MissingDependencyError("daqp", "solvers", "the daqp backend")
        super().__init__(time_limit=time_limit, max_iterations=max_iterations)
        self._model = None
        self._shape: tuple[int, int] | None = None

    def _bounds(self, problem: QPProblem) -> tuple[np.ndarray, np.ndarray]:
        """DAQP's stacked bounds [variable bounds; rows], written into the workspace's arrays
        (the rows' lower bounds stay -inf)."""
        n = problem.n
        self._upper[:n] = problem.ub
        self._upper[n:] = problem.h
        self._lower[:n] = problem.lb
        return self._upper, self._lower

    def setup(self, problem: QPProblem) -> None:
        start = time.perf_counter()
        self._upper = np.empty(problem.n + problem.m)
        self._lower = np.full(problem.n + problem.m, -_INF)
        upper, lower = self._bounds(problem)
        model = daqp.Model()
        model.setup(
            np.ascontiguousarray(problem.P),
            problem.q.copy(),
            np.ascontiguousarray(problem.G),
            upper,
            lower,
        )
        settings = model.settings
        settings["iter_limit"] = self.max_iterations
        settings["time_limit"] = self.time_limit
        model.settings = settings
        self._model = model
        self._shape = (problem.n, problem.m)
        self._P = problem.P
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
            upper, lower = self._bounds(problem)
            kwargs = {}
            if problem.P is not self._P:
                kwargs["H"] = np.ascontiguousarray(problem.P)
                self._P = problem.P
            self._model.update(
                f=problem.q, A=np.ascontiguousarray(problem.G), bupper=upper, blower=lower, **kwargs
            )
        self._fresh = False
        x, _, flag, info = self._model.solve()
        elapsed = time.perf_counter() - start
        status = _STATUS.get(int(flag), SolveStatus.FAILED)
        return self._finish(
            x if status is SolveStatus.SOLVED else None,
            status,
            info.get("iterations", -1),
            elapsed,
            setup_time=setup_time,
            raw_status=int(flag),
            extras={"lam": info.get("lam")},
        )
