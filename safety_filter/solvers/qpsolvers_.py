"""Any solver qpsolvers knows, called cold each tick (comparable with qpbenchmark's cold solves).

Registered as ``"qpsolvers:<name>"`` (e.g. ``"qpsolvers:quadprog"``). qpsolvers builds the
solver's data from scratch on every call: simple, but slower than the native backends.
"""

from __future__ import annotations

import time
from typing import Any

import qpsolvers

from ..exceptions import ConfigError
from ..qp_problem import QPProblem
from .base import Backend, SolveResult, SolveStatus

#: Accuracy settings passed to the solver (qpsolvers forwards them): ADMM needs tightening.
SETTINGS = {
    "osqp": {"eps_abs": 1e-7, "eps_rel": 1e-7, "polishing": True, "max_iter": 20000},
    # ProxQP without its duality-gap check reported wrong answers as solved
    # (docs/benchmarking.md section 4).
    "proxqp": {"eps_abs": 1e-9, "eps_rel": 0.0, "check_duality_gap": True},
}


class QpsolversBackend(Backend):
    """``qpsolvers.solve_problem`` with the given solver, cold."""

    def __init__(
        self, solver: str, *, time_limit: float | None = 0.02, max_iterations: int = 1000
    ) -> None:
        if solver not in qpsolvers.available_solvers:
            raise ConfigError(f"qpsolvers:{solver}: qpsolvers has no solver {solver!r} installed")
        super().__init__(time_limit=time_limit, max_iterations=max_iterations)
        self.solver = solver
        self.name = f"qpsolvers:{solver}"

    def solve(self, problem: QPProblem, warm_start=None) -> SolveResult:
        qp = qpsolvers.Problem(
            problem.P, problem.q, problem.G, problem.h, lb=problem.lb, ub=problem.ub
        )
        kwargs: dict[str, Any] = dict(SETTINGS.get(self.solver, {}))
        if warm_start is not None:
            kwargs["initvals"] = warm_start
        start = time.perf_counter()
        solution = qpsolvers.solve_problem(qp, solver=self.solver, **kwargs)
        elapsed = time.perf_counter() - start
        found = bool(solution.found) and solution.x is not None
        status = SolveStatus.SOLVED if found else SolveStatus.FAILED
        return self._finish(
            solution.x if found else None,
            status,
            -1,
            elapsed,
            raw_status=solution.found,
            extras={"extras": solution.extras},
        )
