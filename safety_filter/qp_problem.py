"""The filter's QP as data: what every solver backend receives and what benchmarks record.

    minimise    1/2 x^T P x + q^T x
    subject to  G x <= h,   lb <= x <= ub

Dense arrays: the filter's problems are small (tens of variables, a few hundred rows) and dense
active-set solvers are the fast path. The row structure is fixed for a given horizon and number
of people considered, so successive ticks differ only in values (warm starts are meaningful).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: A right-hand side h or upper bound ub at or above this bounds nothing (the filter's filler
#: rows and open slack bounds); backends that know infinity may treat it as infinite.
NO_BOUND: float = 1e6


def all_finite(array: NDArray[np.float64]) -> bool:
    """Every entry of ``array`` is finite. Fast path: a sum of squares (a dot product, cheaper
    than a numpy reduction) is finite only when every entry is; when it is not (a NaN or an
    infinity, or an overflow of finite entries) the entries are tested one by one."""
    flat = array.reshape(-1)
    return math.isfinite(flat.dot(flat)) or bool(np.isfinite(flat).all())


@dataclass
class QPProblem:
    """One QP. Shapes: P (n, n) symmetric PSD, q (n,), G (m, n), h (m,), lb and ub (n,).

    ``hard_rows`` is a boolean mask (m,) of the safety rows (separation, braking) whose
    violation a benchmark reports separately; ``pattern`` an optional boolean mask (m, n) of the
    entries of G that may be non-zero in any tick (sparse backends set up their structure from
    it; None: every entry); ``meta`` holds free-form labels (scenario, tick, number of people).
    """

    P: NDArray[np.float64]
    q: NDArray[np.float64]
    G: NDArray[np.float64]
    h: NDArray[np.float64]
    lb: NDArray[np.float64]
    ub: NDArray[np.float64]
    hard_rows: NDArray[np.bool_] | None = None
    meta: dict = field(default_factory=dict)
    pattern: NDArray[np.bool_] | None = None

    @property
    def n(self) -> int:
        """Number of variables."""
        return self.q.shape[0]

    @property
    def m(self) -> int:
        """Number of inequality rows (bounds excluded)."""
        return self.h.shape[0]

    def objective(self, x: NDArray[np.float64]) -> float:
        """1/2 x^T P x + q^T x."""
        return float(0.5 * x @ self.P @ x + self.q @ x)

    def max_violation(self, x: NDArray[np.float64], rows: NDArray[np.bool_] | None = None) -> float:
        """Largest constraint violation of ``x`` (0 when feasible), over ``rows`` if given."""
        slack = self.G @ x - self.h
        if rows is not None:
            slack = slack[rows]
        bounds = np.concatenate([self.lb - x, x - self.ub]) if rows is None else np.zeros(1)
        return float(max(np.max(slack, initial=0.0), np.max(bounds, initial=0.0), 0.0))


def save_problems(path: str | Path, problems: Sequence[QPProblem]) -> None:
    """Write ``problems`` (same shapes or not) to one compressed ``.npz`` file."""
    arrays: dict[str, Any] = {"count": np.array(len(problems))}  # arrays, by name
    for i, problem in enumerate(problems):
        for name in ("P", "q", "G", "h", "lb", "ub"):
            arrays[f"{i}/{name}"] = getattr(problem, name)
        hard = problem.hard_rows if problem.hard_rows is not None else np.zeros(problem.m, bool)
        arrays[f"{i}/hard_rows"] = hard
        if problem.pattern is not None:
            arrays[f"{i}/pattern"] = problem.pattern
        arrays[f"{i}/meta"] = np.array(repr(problem.meta))
    np.savez_compressed(path, **arrays)


def load_problems(path: str | Path) -> list[QPProblem]:
    """Read problems written by :func:`save_problems`, in their original order."""
    import ast

    with np.load(path, allow_pickle=False) as data:
        count = int(data["count"])
        return [
            QPProblem(
                data[f"{i}/P"],
                data[f"{i}/q"],
                data[f"{i}/G"],
                data[f"{i}/h"],
                data[f"{i}/lb"],
                data[f"{i}/ub"],
                hard_rows=data[f"{i}/hard_rows"],
                meta=ast.literal_eval(str(data[f"{i}/meta"])),
                pattern=data[f"{i}/pattern"] if f"{i}/pattern" in data else None,
            )
            for i in range(count)
        ]
