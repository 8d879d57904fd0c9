"""The timing loop: every case (a backend on a problem set), in tick order, checked on every solve.

Protocol (docs/benchmarking.md section 3): ``time.perf_counter_ns`` around the solver call, and the
thread's CPU time (``time.thread_time_ns``, which leaves out the time the process was preempted
on a shared machine: wall time is what a control loop sees, CPU time what the solver costs);
the first ``warmup`` solves of every chunk discarded; the garbage collector off while timing;
the run split into rounds, each running every case once in a freshly shuffled order, so slow
drifts of a shared machine spread over all backends; each sample written (and flushed) as soon
as its chunk ends, so an interrupted run keeps what it measured.
"""

from __future__ import annotations

import csv
import gc
import math
import random
import time
from abc import ABC, abstractmethod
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
    "cpu_us",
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
class Case(ABC):
    """One timed case. ``target``: timed calls wanted over all rounds; ``samples``: one row per
    timed call; ``kind`` names the CSV file its rows go to."""

    target: int
    samples: list[dict] = field(default_factory=list)
    kind: str = "solve"

    @property
    @abstractmethod
    def label(self) -> str:
        """``backend@set``."""

    @property
    @abstractmethod
    def size(self) -> int:
        """Timed calls in one pass over the set."""

    @abstractmethod
    def chunk(self, passes: int, warmup: int, round_index: int, cap_s: float) -> list[dict]:
        """``passes`` timed passes after ``warmup`` discarded calls, ended early once the timed
        calls of this chunk add up to ``cap_s`` [s]."""


@dataclass
class SolveCase(Case):
    """A QP backend on a problem set: every answer checked against the set's references.
    ``setup_us``: persistent set-up time at the start of each pass [us]."""

    backend: Backend | None = None
    problem_set: ProblemSet | None = None
    tol: Tolerances = field(default_factory=Tolerances)
    setup_us: list[float] = field(default_factory=list)

    @property
    def label(self) -> str:
        return f"{self.backend.name}@{self.problem_set.name}"

    @property
    def size(self) -> int:
        return len(self.problem_set.problems)

    def chunk(self, passes: int, warmup: int, round_index: int, cap_s: float) -> list[dict]:
        backend, problem_set = self.backend, self.problem_set
        problems = problem_set.problems
        backend.reset(problems[0])
        for problem in problems[:warmup]:
            backend.answer(backend.solve(backend.prepare(problem)), problem)
        rows: list[dict] = []
        clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns
        spent, cap_ns = 0, cap_s * 1e9
        for _ in range(passes):
            if spent > cap_ns:
                break
            start = clock()
            backend.reset(problems[0])
            self.setup_us.append((clock() - start) / 1e3)
            for tick, problem in enumerate(problems):
                prepared = backend.prepare(problem)
                cpu_start, start = cpu_clock(), clock()
                raw = backend.solve(prepared)
                elapsed, cpu = clock() - start, cpu_clock() - cpu_start
                spent += elapsed
                answer = backend.answer(raw, problem)
                rows.append(self._row(tick, round_index, elapsed, cpu, answer))
                if spent > cap_ns:
                    break
        return rows

    def _row(self, tick: int, round_index: int, elapsed_ns: int, cpu_ns: int, answer) -> dict:
        problem_set, backend = self.problem_set, self.backend
        reference = problem_set.references[tick]
        verdict = check_solution(
            problem_set.problems[tick],
            answer.x,
            answer.found,
            answer.multipliers,
            reference.x,
            reference.objective,
            self.tol,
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
            "time_us": elapsed_ns / 1e3,
            "cpu_us": cpu_ns / 1e3,
            "found": answer.found,
            "status": answer.status,
            "iterations": answer.iterations,
            **verdict.as_dict(),
        }
        if verdict.reason in ("no answer", "solver reported failure"):
            row["reason"] = f"{verdict.reason}: {answer.status}"[:80]
        if reference.source in ("none", "disputed"):
            row["ok"], row["reason"] = False, f"reference {reference.source}"
        return row


def passes_needed(samples: int, size: int, rounds: int) -> int:
    """Passes over a set of ``size`` calls per round so a case gets at least ``samples``."""
    return max(1, math.ceil(samples / max(size, 1) / rounds))


def run_cases(
    cases: Sequence[Case],
    rounds: int,
    warmup: int,
    seed: int,
    cap_s: float,
    sinks: dict[str, IO[str]],
    fields: dict[str, Sequence[str]],
    progress: Callable[[str], None] = print,
) -> list[str]:
    """Run every case for ``rounds`` rounds in shuffled order, the rows of each chunk written
    to ``sinks[case.kind]`` (CSV with columns ``fields[case.kind]``) and flushed at once. A
    case's chunk in one round stops after ``cap_s / rounds`` seconds of timed calls (slow
    backends then have fewer samples than their target; the sample count is reported).

    Returns the order in which cases ran (labels, round by round), recorded with the results.
    """
    writers = {}
    for kind, sink in sinks.items():
        writers[kind] = csv.DictWriter(sink, fieldnames=list(fields[kind]), extrasaction="ignore")
        writers[kind].writeheader()
    rng = random.Random(seed)
    order: list[str] = []
    for round_index in range(rounds):
        shuffled = list(cases)
        rng.shuffle(shuffled)
        for case in shuffled:
            passes = passes_needed(case.target, case.size, rounds)
            gc.collect()
            gc.disable()
            try:
                rows = case.chunk(passes, warmup, round_index, cap_s / rounds)
            finally:
                gc.enable()
            case.samples.extend(rows)
            writers[case.kind].writerows(rows)
            sinks[case.kind].flush()
            order.append(case.label)
            progress(f"round {round_index + 1}/{rounds}  {case.label}: {len(rows)} timed calls")
    return order
