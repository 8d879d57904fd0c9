"""The backend interface: one status enum, one result type, one base class."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..qp_problem import QPProblem, all_finite


class SolveStatus(str, enum.Enum):
    """Outcome of a solve, the same for every backend."""

    SOLVED = "solved"
    INACCURATE = "inaccurate"  # the backend's own "solved inaccurate"; the filter rejects it
    INFEASIBLE = "infeasible"
    ITERATION_LIMIT = "iteration_limit"
    TIME_LIMIT = "time_limit"
    FAILED = "failed"  # numerical trouble, unbounded, exception inside the backend

    @property
    def ok(self) -> bool:
        """True only for SOLVED."""
        return self is SolveStatus.SOLVED


@dataclass
class SolveResult:
    """What a backend returns.

    Attributes:
        x: (n,) solution (None unless the backend returned a finite vector).
        status: :class:`SolveStatus`.
        iterations: the backend's iteration count (-1 if it does not report one).
        solve_time: wall time of the solve call [s] (perf_counter).
        setup_time: wall time spent (re)building the backend's data this call [s].
        solver: backend name.
        raw_status: the backend's own status (code or text).
        extras: backend-specific values (duals, residuals).
    """

    x: NDArray[np.float64] | None
    status: SolveStatus
    iterations: int
    solve_time: float
    setup_time: float = 0.0
    solver: str = ""
    raw_status: object = None
    extras: dict = field(default_factory=dict)


class Backend:
    """A QP backend for problems of one fixed shape.

    Use: ``backend = cls(time_limit=..., max_iterations=...)``; ``backend.setup(problem)`` once
    (structure, allocation, factorisation where it applies); then each tick
    ``backend.solve(problem, warm_start=x_prev)`` with a problem of the same shapes (and the
    same sparsity ``pattern``). Persistent backends update their data in place; generic ones
    solve cold. ``solve`` never raises for a numerical failure: it returns a FAILED result.
    A solve longer than ``time_limit`` [s] is reported as TIME_LIMIT (its x is dropped);
    ``time_limit=None``: no wall-clock limit (only ``max_iterations``), for reproducible runs.
    """

    name: str = ""
    #: Largest |u_0 - reference| expected on the filter's QPs [same units as u]; set from
    #: :data:`safety_filter.solvers.TOLERANCES` by ``make_backend``.
    tolerance: float = 1e-4

    def __init__(self, *, time_limit: float | None = 0.02, max_iterations: int = 1000) -> None:
        self.time_limit = None if time_limit is None else float(time_limit)
        self.max_iterations = int(max_iterations)
        self.is_setup = False

    def setup(self, problem: QPProblem) -> None:
        """Prepare for problems shaped like ``problem``."""
        self.is_setup = True

    def solve(
        self, problem: QPProblem, warm_start: NDArray[np.float64] | None = None
    ) -> SolveResult:
        """Solve ``problem``; ``warm_start`` is a primal guess (used where the backend can)."""
        raise NotImplementedError

    def _finish(
        self, x, status: SolveStatus, iterations: int, solve_time: float, **kw
    ) -> SolveResult:
        """Common post-processing: non-finite x -> FAILED; too late -> TIME_LIMIT."""
        if (
            status is SolveStatus.SOLVED
            and self.time_limit is not None
            and solve_time > self.time_limit
        ):
            status = SolveStatus.TIME_LIMIT
        if x is not None:
            x = np.asarray(x, dtype=float)
            if x.ndim != 1:
                x = x.reshape(-1)
            if not all_finite(x):
                x, status = None, SolveStatus.FAILED
        if status is not SolveStatus.SOLVED:
            x = None if status is not SolveStatus.INACCURATE else x
        return SolveResult(x, status, int(iterations), solve_time, solver=self.name, **kw)
