"""The exact optimum of each recorded QP, against which every benchmarked answer is checked.

Two independent references: DAQP (dense dual active set: exact up to round-off when it
terminates) and Clarabel (interior point) at 1e-10. The one whose own KKT check passes at
``STRICT`` tolerances is used (DAQP first); when both pass, their objective values must agree
within the benchmark's objective tolerance, else the problem is flagged ``"disputed"`` and
left out of success counts (it says more about the problem than about a solver).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import qpsolvers
from checks import Multipliers, Tolerances, check_solution
from numpy.typing import NDArray
from qpsolvers.exceptions import QPError
from scipy.sparse import csc_matrix

from safety_filter.qp_problem import QPProblem

#: Tolerances the reference itself must meet (two orders tighter than the benchmark's).
STRICT = Tolerances(
    primal=1e-8, dual=1e-8, gap=1e-8, objective_abs=np.inf, objective_rel=0.0, active=1e-9
)

#: Reference solvers in order of preference, with their settings (qpsolvers keyword names).
REFERENCE_SOLVERS: dict[str, dict] = {
    "daqp": {},
    "clarabel": {"tol_feas": 1e-10, "tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10},
}


@dataclass(frozen=True)
class Reference:
    """Optimum of one problem: ``x`` (n,), ``objective`` [cost units], the solver that gave it
    ("daqp", "clarabel" or "disputed"), and the objective spread between references."""

    x: NDArray[np.float64]
    objective: float
    source: str
    spread: float


def as_qpsolvers(problem: QPProblem, sparse: bool = False) -> qpsolvers.Problem:
    """The same QP as a ``qpsolvers.Problem``: dense arrays (shared, not copied), or CSC
    matrices for the solvers that take only sparse ones."""
    P, G = problem.P, problem.G
    if sparse:
        P, G = csc_matrix(P), csc_matrix(G)
    return qpsolvers.Problem(P, problem.q, G, problem.h, lb=problem.lb, ub=problem.ub)


def needs_sparse(solver: str) -> bool:
    """True for qpsolvers backends that accept only sparse matrices."""
    return solver in qpsolvers.sparse_solvers and solver not in qpsolvers.dense_solvers


def reference_solution(problem: QPProblem, tol: Tolerances) -> Reference:
    """Solve ``problem`` with every reference solver; see the module docstring."""
    candidates: dict[str, tuple[NDArray[np.float64], float]] = {}
    for name, settings in REFERENCE_SOLVERS.items():
        try:
            qp = as_qpsolvers(problem, sparse=needs_sparse(name))
            solution = qpsolvers.solve_problem(qp, solver=name, **settings)
        except QPError:
            continue
        if not solution.found or solution.x is None:
            continue
        x = np.asarray(solution.x, dtype=float)
        multipliers = Multipliers(np.asarray(solution.z, float), np.asarray(solution.z_box, float))
        verdict = check_solution(problem, x, True, multipliers, x, problem.objective(x), STRICT)
        if verdict.ok:
            candidates[name] = (x, problem.objective(x))
    if not candidates:
        nan = np.full(problem.n, np.nan)
        return Reference(nan, float("nan"), "none", float("nan"))
    objectives = [objective for _, objective in candidates.values()]
    spread = float(max(objectives) - min(objectives))
    name = next(iter(candidates))
    x, objective = candidates[name]
    if spread > tol.objective_abs + tol.objective_rel * abs(objective):
        name = "disputed"
    return Reference(x, objective, name, spread)
