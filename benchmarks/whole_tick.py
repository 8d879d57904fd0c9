"""Whole-tick mode: ``SafetyFilter.step`` (validate, build, solve, fallback, smoothing) timed per
backend on the recorded tick inputs of a problem set.

Every backend replays the same inputs (the closed loop was recorded once, with the default
backend), through a fresh filter built from the recorded settings with only ``solver`` changed;
each pass starts from ``SafetyFilter.reset()``. The filter's own diagnostics split each tick into
build (validation, people, linearisation, QP assembly), solve, and the rest (fallback checks and
ruckig smoothing).
"""

from __future__ import annotations

import dataclasses
import sys
import time
from dataclasses import dataclass

from backends import backend_errors
from harness import Case
from problem_sets import ProblemSet

from safety_filter import FilterConfig, SafetyFilter

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

#: Columns of ticks.csv, one row per timed ``step``.
TICK_FIELDS = (
    "backend",
    "set",
    "people",
    "tick",
    "round",
    "time_us",
    "cpu_us",
    "status",
    "solver_status",
    "build_us",
    "solve_us",
    "rest_us",
)


def recorded_config(problem_set: ProblemSet, solver: str | None = None) -> FilterConfig:
    """The FilterConfig the set was recorded with, with ``solver`` as backend if given."""
    config = FilterConfig.from_dict(tomllib.loads(problem_set.config_toml))
    return config if solver is None else dataclasses.replace(config, solver=solver)


@dataclass
class TickCase(Case):
    """``SafetyFilter.step`` with backend ``solver`` over the set's recorded ticks."""

    solver: str = ""
    problem_set: ProblemSet | None = None
    kind: str = "tick"

    @property
    def label(self) -> str:
        return f"tick:{self.solver}@{self.problem_set.name}"

    @property
    def size(self) -> int:
        return len(self.problem_set.ticks)

    def chunk(self, passes: int, warmup: int, round_index: int, cap_s: float) -> list[dict]:
        ticks = self.problem_set.ticks
        safety_filter = SafetyFilter(recorded_config(self.problem_set, self.solver))
        for tick in ticks[:warmup]:
            safety_filter.step(nominal=tick.nominal, robot=tick.robot, people=tick.people, t=tick.t)
        rows: list[dict] = []
        errors = backend_errors()
        clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns
        spent, cap_ns = 0, cap_s * 1e9
        for _ in range(passes):
            if spent > cap_ns:
                break
            safety_filter.reset()
            for index, tick in enumerate(ticks):
                cpu_start, start = cpu_clock(), clock()
                try:
                    result = safety_filter.step(
                        nominal=tick.nominal, robot=tick.robot, people=tick.people, t=tick.t
                    )
                except errors as err:  # step must never raise: recorded, reported
                    result = err
                elapsed, cpu = clock() - start, cpu_clock() - cpu_start
                spent += elapsed
                row = {
                    "backend": f"tick:{self.solver}",
                    "set": self.problem_set.name,
                    "people": self.problem_set.people,
                    "tick": index,
                    "round": round_index,
                    "time_us": elapsed / 1e3,
                    "cpu_us": cpu / 1e3,
                }
                if isinstance(result, BaseException):
                    row.update(status="raised", solver_status=f"raised {result!r}"[:80])
                    row.update(build_us=float("nan"), solve_us=float("nan"), rest_us=float("nan"))
                    safety_filter.reset()
                else:
                    info = result.diagnostics
                    build, solve = 1e6 * info["build_time"], 1e6 * info["solve_time"]
                    row.update(
                        status=str(result.status.value),
                        solver_status=info["solver_status"],
                        build_us=build,
                        solve_us=solve,
                        rest_us=max(1e6 * info["tick_time"] - build - solve, 0.0),
                    )
                rows.append(row)
                if spent > cap_ns:
                    break
        return rows
