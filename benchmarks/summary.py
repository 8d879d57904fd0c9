"""From timed samples to the figures of the results table, per backend and number of people.

Time percentiles and the deadline-miss rate count every solve (a failed solve costs its time in
a control loop too); the shifted geometric mean counts correct solves only; "success" means the
answer passed every check of :mod:`checks`; "wrong" counts answers the solver reported as solved
that failed a check (they count as failures).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence

import numpy as np
from stats import performance_profile, shifted_geometric_mean, time_summary


def _max(values: Iterable[float]) -> float:
    finite = [v for v in values if v == v]  # drop NaN
    return float(max(finite)) if finite else float("nan")


def summarise(samples: Sequence[dict], budget_us: float, setup_us: Sequence[float] = ()) -> dict:
    """Figures over ``samples`` (rows of samples.csv, one backend): see the module docstring."""
    times = np.array([row["time_us"] for row in samples], dtype=float)
    ok = np.array([bool(row["ok"]) for row in samples])
    found = np.array([bool(row["found"]) for row in samples])
    answered = [row for row in samples if row["found"]]
    reasons: dict[str, int] = defaultdict(int)
    for row in samples:
        if not row["ok"]:
            reasons[row["reason"]] += 1
    return {
        "samples": len(samples),
        "success_rate": float(ok.mean()) if len(samples) else float("nan"),
        "wrong": int(np.count_nonzero(found & ~ok)),
        "not_solved": int(np.count_nonzero(~found)),
        **time_summary(times, budget_us),
        "shifted_geomean": shifted_geometric_mean(times[ok]),
        "setup_median": float(np.median(setup_us)) if len(setup_us) else float("nan"),
        "max_hard_violation": _max(row["hard_violation"] for row in answered),
        "max_primal_residual": _max(row["primal_residual"] for row in answered),
        "max_dual_residual": _max(row["dual_residual"] for row in answered),
        "max_duality_gap": _max(row["duality_gap"] for row in answered),
        "max_objective_gap": _max(row["objective_gap"] for row in answered),
        "max_u0_error": _max(row["u0_error"] for row in answered),
        "dual_source": ",".join(sorted({row["dual_source"] for row in answered})) or "none",
        "failures": dict(sorted(reasons.items(), key=lambda item: -item[1])),
    }


def per_problem_times(samples: Sequence[dict]) -> dict[tuple[str, int], float]:
    """(set, tick) -> median time [us] over repeats, ``inf`` if any repeat failed a check."""
    groups: dict[tuple[str, int], list[dict]] = defaultdict(list)
    for row in samples:
        groups[(row["set"], int(row["tick"]))].append(row)
    return {
        key: float(np.median([r["time_us"] for r in rows]))
        if all(r["ok"] for r in rows)
        else float("inf")
        for key, rows in groups.items()
    }


def profiles(
    samples_by_backend: dict[str, Sequence[dict]], taus: np.ndarray
) -> dict[str, np.ndarray]:
    """Performance profiles of the backends over the problems they all ran (same keys)."""
    per_backend = {name: per_problem_times(rows) for name, rows in samples_by_backend.items()}
    common = sorted(set.intersection(*(set(times) for times in per_backend.values())))
    matrix = {name: np.array([times[key] for key in common]) for name, times in per_backend.items()}
    return performance_profile(matrix, taus)
