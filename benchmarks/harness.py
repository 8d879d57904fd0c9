"""The timing loop: every (backend, problem set) case, in tick order, checked on every solve.

Protocol (BENCHMARKING.md): ``time.perf_counter_ns`` around the solver call only; the first
``warmup`` solves of every chunk discarded; the garbage collector off while timing; the run split
into rounds, each running every case once in a freshly shuffled order, so slow drifts of a
shared machine spread over all backends; each sample written (and flushed) as soon as its chunk
ends, so an interrupted run keeps what it measured.
"""

from __future__ import annotations

import csv
import gc
import math
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import IO

from backends import Backend
from checks import Tolerances, check_solution
from problem_sets import ProblemSet

#: Columns of samples.csv, one row per timed solve.
SAMPLE_FIELDS = (
    "backend",
    "mode",
    "preset",
    "set",
    "people",
    "tick",
    "round",
    "time_us",
    "found",
    "ok",
    "reason",
    "status",
    "iterations",
    "primal_residual",
    "dual_residual",
    "duality_gap",
    "complementarity",
    "sign_violation",
    "objective_gap",
    "hard_violation",
    "u0_error",
    "dual_source",
)


@dataclass
class Case:
    """One backend on one problem set, and what it measured. ``setup_us``: persistent set-up
    time at the start of each pass [us]."""

    backend: Backend
    problem_set: ProblemSet
    samples: list[dict] = field(default_factory=list)
    setup_us: list[float] = field(default_factory=list)

    @property
    def label(self) -> str:
        """``backend@set``."""
        return f"{self.backend.name}@{self.problem_set.name}"


def passes_needed(samples: int, ticks: int, rounds: int) -> int:
    """Passes over a set of ``ticks`` per round so a case gets at least ``samples`` solves."""
    return max(1, math.ceil(samples / max(ticks, 1) / rounds))


def run_chunk(
    case: Case, passes: int, warmup: int, round_index: int, tol: Tolerances
) -> list[dict]:
    """``passes`` timed passes over the case's set after ``warmup`` discarded solves."""
    backend, problem_set = case.backend, case.problem_set
    problems = problem_set.problems
    backend.reset(problems[0])
    for problem in problems[:warmup]:
        backend.answer(backend.solve(backend.prepare(problem)), problem)
    rows = []
    clock = time.perf_counter_ns
    for _ in range(passes):
        start = clock()
        backend.reset(problems[0])
        case.setup_us.append((clock() - start) / 1e3)
        for tick, problem in enumerate(problems):
            prepared = backend.prepare(problem)
            start = clock()
            raw = backend.solve(prepared)
            elapsed = clock() - start
            answer = backend.answer(raw, problem)
            reference = problem_set.references[tick]
            verdict = check_solution(
                problem,
                answer.x,
                answer.found,
                answer.multipliers,
                reference.x,
                reference.objective,
                tol,
                nu=problem_set.nu,
            )
            row = {
                "backend": backend.name,
                "mode": backend.mode,
                "preset": backend.preset,
                "set": problem_set.name,
                "people": problem_set.people,
                "tick": tick,
                "round": round_index,
                "time_us": elapsed / 1e3,
                "found": answer.found,
                "status": answer.status,
                "iterations": answer.iterations,
                **verdict.as_dict(),
            }
            if reference.source in ("none", "disputed"):
                row["ok"], row["reason"] = False, f"reference {reference.source}"
            rows.append(row)
    return rows


def run_cases(
    cases: Sequence[Case],
    samples: int,
    rounds: int,
    warmup: int,
    tol: Tolerances,
    seed: int,
    sink: IO[str],
    progress: Callable[[str], None] = print,
) -> list[str]:
    """Run every case for ``rounds`` rounds in shuffled order; write samples to ``sink`` (CSV).

    Returns the order in which cases ran (labels, round by round), recorded with the results.
    """
    writer = csv.DictWriter(sink, fieldnames=SAMPLE_FIELDS)
    writer.writeheader()
    rng = random.Random(seed)
    order: list[str] = []
    for round_index in range(rounds):
        shuffled = list(cases)
        rng.shuffle(shuffled)
        for case in shuffled:
            passes = passes_needed(samples, len(case.problem_set.problems), rounds)
            gc.collect()
            gc.disable()
            try:
                rows = run_chunk(case, passes, warmup, round_index, tol)
            finally:
                gc.enable()
            case.samples.extend(rows)
            writer.writerows(rows)
            sink.flush()
            order.append(case.label)
            progress(f"round {round_index + 1}/{rounds}  {case.label}: {len(rows)} solves")
    return order
