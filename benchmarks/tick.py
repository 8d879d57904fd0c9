"""The whole-tick timer: ``SafetyFilter.step`` timed per robot, backend and crowd size.

    python -m benchmarks.tick                        # default backend, both robots, seeded crowd
    python -m benchmarks.tick --solvers daqp osqp qpsolvers:quadprog --samples 2000
    python -m benchmarks.tick --solvers all          # every backend the filter has
    python -m benchmarks.tick --native auto off      # compiled per-tick function vs casadi's VM
    python -m benchmarks.tick --problems DIR         # replay the ticks recorded in DIR
    python -m benchmarks.tick --period 0.05          # paced at 20 Hz, as a control loop runs

One way of timing a tick (:func:`timed_step`: ``perf_counter_ns`` around ``step``, and the
thread's CPU time, which leaves out the time other processes took the core), two sources of
ticks:

- a seeded crowd (default, :class:`CrowdLoop`): each robot driven closed loop (it moves with
  the filter's output) through people walking on seeded straight lines around its path,
  commanded forward and turning gently, so the QP changes every tick;
- recorded ticks (``--problems DIR``, :class:`TickCase`): the inputs of the problem sets that
  ``python -m benchmarks.record`` (or the suite) saved in DIR, replayed through a fresh filter
  built from the recorded settings with only the backend (and ``--native``) changed, each pass
  from ``SafetyFilter.reset()``. The suite's ``tick:<backend>`` cases are these, run by
  :mod:`.run` among its other cases.

``--warmup`` ticks are discarded and ``--samples`` timed; with the seeded crowd every case's
loop is timed in ``--rounds`` alternating rounds (default 10: the cases share the machine's
drift, which on a shared guest can change its speed by 1.5x within minutes). The timer pins
itself to one core and BLAS to one thread where it can (``--no-pin``: neither, as a deployed
filter runs, its BLAS threads then set by ``FilterConfig.blas_threads``), and leaves the garbage
collector on, as a control loop does (the suite pins to ``--cores`` and turns the collector off
while timing). ``--period S`` starts the crowd's ticks at most every S seconds and sleeps in
between, as a control loop does: back to back, every tick finds the last one's code and data in
the caches; paced, a tick also pays for fetching them again (docs/benchmarking.md, "Paced
ticks"). It prints one row per (robot, backend, per-tick code, source, people): wall-time
median, p99 and max, CPU-time median and p99, the medians of the filter's build and solve times
over the ticks that solved a QP, and the statuses. When the filter reports its stages
(``result.diagnostics["stages"]``: stage name -> seconds), a second table gives each row's
median per stage and a third the tail (:func:`tail_table`); without them, only the totals.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from time import perf_counter_ns, thread_time_ns
from types import SimpleNamespace
from typing import Any

import numpy as np

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter
from safety_filter.config import load_toml
from safety_filter.diagnostics import STAGES  # the order of the stage columns
from safety_filter.solvers import available_solvers

from . import machine
from .backends import backend_errors
from .harness import CALL_FIELDS, Case, passes_needed
from .problem_sets import TickInput, load_sets
from .summary import stage_medians, summarise_ticks

#: Columns of the suite's ticks.csv, one row per timed ``step``.
TICK_FIELDS = (
    *CALL_FIELDS,
    "status",
    "solver_status",
    "build_us",
    "solve_us",
    "rest_us",
    *(f"stage_{stage}_us" for stage in STAGES),
)


# --- timing one tick ---------------------------------------------------------------------------


def timed_step(
    safety_filter: SafetyFilter, tick: TickInput, errors: tuple[type[BaseException], ...]
) -> tuple[Any, int, int]:
    """``safety_filter.step`` on ``tick``: its result (or the error it raised, one of
    ``errors``: ``step`` must never raise, so a raise is recorded, not fatal), its wall time and
    its thread CPU time [ns]."""
    step, t = safety_filter.step, tick.t
    nominal, robot, people = tick.nominal, tick.robot, tick.people
    cpu_start, start = thread_time_ns(), perf_counter_ns()
    try:
        outcome = step(nominal, robot, people, t=t)
    except errors as err:
        outcome = err
    return outcome, perf_counter_ns() - start, thread_time_ns() - cpu_start


def tick_row(outcome: Any, elapsed_ns: int, cpu_ns: int) -> dict[str, Any]:
    """The sample of one timed tick: wall and CPU time [us], status, solver status, the filter's
    build, solve and remaining time [us] (NaN where its diagnostics lack them), and its stages
    [us] when it reports them (``stages``, and a ``stage_<name>_us`` column each). Reads the
    diagnostics, which the filter builds on first access: call it after the timing."""
    nan = float("nan")
    row: dict[str, Any] = {"time_us": elapsed_ns / 1e3, "cpu_us": cpu_ns / 1e3}
    if isinstance(outcome, BaseException):
        row.update(status="raised", solver_status=f"raised {outcome!r}"[:80], stages={})
        row.update(build_us=nan, solve_us=nan, rest_us=nan)
        return row
    info = outcome.diagnostics
    build, solve = 1e6 * info.get("build_time", nan), 1e6 * info.get("solve_time", nan)
    stages = {str(name): 1e6 * float(s) for name, s in (info.get("stages") or {}).items()}
    row.update(
        status=str(outcome.status.value),
        solver_status=info.get("solver_status", ""),
        build_us=build,
        solve_us=solve,
        rest_us=max(1e6 * info.get("tick_time", nan) - build - solve, 0.0),
        stages=stages,
        **{f"stage_{name}_us": us for name, us in stages.items()},
    )
    return row


def per_tick_code(safety_filter: SafetyFilter | None) -> str:
    """How the filter's per-tick casadi function runs: "native" (compiled C) or "vm" (casadi's
    virtual machine); "?" without a filter."""
    if safety_filter is None:
        return "?"
    return "native" if safety_filter.model.function.class_name() == "External" else "vm"


# --- source 1: a seeded crowd, closed loop ----------------------------------------------------


def crowd(
    count: int, tick: int, dt: float, rng_seed: int, center, person: Callable = Person
) -> list[Person]:
    """``count`` people walking on seeded straight lines in a 9 m x 8 m box around ``center``
    (people leaving the box come back on the other side), built with ``person`` (another
    tree's ``Person`` for a baseline run)."""
    rng = np.random.default_rng(rng_seed)
    start = rng.uniform([-3.0, -4.0], [6.0, 4.0], size=(count, 2))
    speed = rng.uniform(0.0, 1.4, size=count)
    angle = rng.uniform(-math.pi, math.pi, size=count)
    velocity = np.stack([speed * np.cos(angle), speed * np.sin(angle)], axis=1)
    offset = start + velocity * tick * dt
    offset[:, 0] = -3.0 + (offset[:, 0] + 3.0) % 9.0
    offset[:, 1] = -4.0 + (offset[:, 1] + 4.0) % 8.0
    position = offset + np.asarray(center)
    return [person(i, tuple(position[i]), tuple(velocity[i])) for i in range(count)]


#: This package's value types, as :func:`crowd_tick` builds the loop's inputs by default.
OWN_TYPES = SimpleNamespace(Command=Command, RobotState=RobotState, Person=Person)


def crowd_tick(
    people: int, tick: int, dt: float, pose, command, types: Any = OWN_TYPES
) -> tuple[Any, Any, list[Any]]:
    """The inputs of the seeded crowd's closed loop at ``tick``: the nominal (forward, turning
    gently), the robot's state at ``pose`` (x, y, yaw) moving with the last ``command`` and the
    crowd of ``people``, built with ``types``' Command, RobotState and Person (another tree's
    for a baseline run)."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    world = (c * command.vx - s * command.vy, s * command.vx + c * command.vy)
    state = types.RobotState(tuple(pose[:2]), pose[2], world, command.wz)
    nominal = types.Command(0.8, 0.0, 0.3 * math.sin(0.05 * tick))
    crowd_now = crowd(people, tick, dt, 7, pose[:2], types.Person) if people else []
    return nominal, state, crowd_now


class CrowdLoop:
    """The seeded crowd of ``people``, closed loop: the robot moves with the filter's output
    (unicycle/holonomic kinematics). :meth:`run` continues the loop where it stopped, so cases
    can be timed in alternating rounds. ``max_people``: the filter's K (None: its default);
    ``settings``: more FilterConfig fields (a --config file's); ``period`` [s]: start a tick at
    most every ``period``, sleeping in between as a control loop does (0: back to back). Pacing
    changes only when a tick runs, never what it computes."""

    def __init__(
        self,
        robot: str,
        solver: str,
        people: int,
        native: str = "auto",
        max_people: int | None = None,
        settings: dict[str, Any] | None = None,
        period: float = 0.0,
    ) -> None:
        fields = dict(settings or {})
        if max_people is not None:
            fields["max_people"] = max_people
        config = FilterConfig.from_dict(
            {**fields, "robot": robot, "solver": solver, "native": native}
        )
        self.filter = SafetyFilter(config)  # compiles the per-tick function first when needed
        self.people, self.dt = people, config.dt
        self.errors = backend_errors()
        self.tick = 0
        self.pose = np.zeros(3)
        self.command = Command.zero()
        self._pace = machine.Pacer(period)

    @property
    def code(self) -> str:
        """The per-tick code that ran (:func:`per_tick_code`)."""
        return per_tick_code(self.filter)

    def run(self, ticks: int) -> list[dict[str, Any]]:
        """The rows (:func:`tick_row`) of the next ``ticks`` ticks."""
        rows = []
        for tick in range(self.tick, self.tick + ticks):
            nominal, state, crowd_now = crowd_tick(
                self.people, tick, self.dt, self.pose, self.command
            )
            self._pace()
            outcome, elapsed, cpu = timed_step(
                self.filter, TickInput(tick * self.dt, nominal, state, crowd_now), self.errors
            )
            if isinstance(outcome, BaseException):  # no command came out: the robot stops
                self.filter.reset()
                self.command = Command.zero()
            else:
                self.command = outcome.command
            self.pose += self.dt * np.array([*state.velocity, self.command.wz])
            rows.append(tick_row(outcome, elapsed, cpu))
        self.tick += ticks
        return rows


# --- source 2: recorded ticks, replayed (the suite's tick:<backend> cases) ---------------------


@dataclass
class TickCase(Case):
    """``SafetyFilter.step`` with backend ``solver`` over the recorded ticks of the problem set,
    through a filter built from the recorded settings (``native``: the per-tick function's mode;
    None: as recorded), made afresh for each chunk; every pass starts from ``reset()``."""

    solver: str = ""
    native: str | None = None
    kind: str = "tick"
    _filter: SafetyFilter | None = field(default=None, repr=False)
    _errors: tuple[type[BaseException], ...] = field(default=(), repr=False)

    @property
    def name(self) -> str:
        return f"tick:{self.solver}"

    @property
    def size(self) -> int:
        return len(self.problem_set.ticks)

    @property
    def code(self) -> str:
        """The per-tick code of the last chunk's filter (:func:`per_tick_code`)."""
        return per_tick_code(self._filter)

    def warm_up(self, warmup: int) -> None:
        config = self.problem_set.filter_config(solver=self.solver, native=self.native)
        self._filter, self._errors = SafetyFilter(config), backend_errors()
        for tick in self.problem_set.ticks[:warmup]:
            timed_step(self._filter, tick, self._errors)

    def start_pass(self) -> None:
        self._filter.reset()

    def timed_call(self, index: int, round_index: int) -> tuple[int, dict]:
        outcome, elapsed, cpu = timed_step(
            self._filter, self.problem_set.ticks[index], self._errors
        )
        if isinstance(outcome, BaseException):
            self._filter.reset()
        return elapsed, {**self.call_row(index, round_index), **tick_row(outcome, elapsed, cpu)}


# --- the command line -------------------------------------------------------------------------

#: The key columns of a printed row: name, width, alignment.
KEYS = (("robot", 11, "<"), ("solver", 20, "<"), ("code", 6, "<"), ("source", 17, "<"))
#: The figures of a printed row: header, key of :func:`summarise`, width.
FIGURES = (
    ("median_us", "median", 10),
    ("p99_us", "p99", 9),
    ("max_us", "max", 9),
    ("cpu_med", "cpu_median", 8),
    ("cpu_p99", "cpu_p99", 8),
    ("cpu_max", "cpu_max", 8),
    ("build", "build_median", 7),
    ("solve", "solve_median", 7),
    ("x_solve", "solve_ratio", 7),
)


#: The slowest share of a case's ticks (by CPU time) that the tail table reads.
TAIL = 0.01


def summarise(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The figures of one case: :func:`.summary.summarise_ticks` (no deadline), the count of
    each status, and the stage medians and statuses of its slowest :data:`TAIL` of ticks by CPU
    time (at least one tick)."""
    figures = summarise_ticks(rows, budget_us=math.inf)
    figures["statuses"] = dict(Counter(row["status"] for row in rows))
    # the whole tick's median over the filter's own solve median, same run
    figures["solve_ratio"] = figures["median"] / figures["solve_median"]
    slowest = sorted(rows, key=lambda row: row["cpu_us"])[-max(1, round(TAIL * len(rows))) :]
    figures["tail"] = {
        "ticks": len(slowest),
        "cpu_median": float(np.median([row["cpu_us"] for row in slowest])),
        "stages": stage_medians(slowest),
        "statuses": dict(Counter(row["status"] for row in slowest)),
    }
    return figures


def _number(value: float, width: int) -> str:
    return f"{'-' if not math.isfinite(value) else f'{value:.1f}':>{width}}"


def _keys(case: dict[str, Any]) -> str:
    cells = [f"{case[name]:{align}{width}}" for name, width, align in KEYS]
    return " ".join([*cells, f"{case['people']:>6}"])


def _key_titles() -> str:
    return _keys({name: name for name, _, _ in KEYS} | {"people": "people"})


def header() -> str:
    """The header of the totals table."""
    figures = (f"{title:>{width}}" for title, _, width in FIGURES)
    return " ".join([_key_titles(), *figures]) + "  statuses"


def totals_row(case: dict[str, Any], figures: dict[str, Any]) -> str:
    """One row of the totals table."""
    numbers = [_number(figures[key], width) for _, key, width in FIGURES]
    return " ".join([_keys(case), *numbers]) + f"  {figures['statuses']}"


def ordered_stages(names: Sequence[str]) -> list[str]:
    """The stage names in :data:`STAGES` order, others after them in the order given."""
    known = [stage for stage in STAGES if stage in names]
    return known + [name for name in dict.fromkeys(names) if name not in STAGES]


def stage_table(measured: Sequence[tuple[dict[str, Any], dict[str, Any]]]) -> list[str]:
    """The per-stage table: for each (case, figures) whose ticks reported stages, the median
    total and the median of each stage [us] ("-": the case's ticks never reported that stage);
    no lines when no case reported any."""
    names, columns, titles = _stage_columns(measured, "_us")
    if not names:
        return []
    lines = [
        "# per-stage medians [us] (the filter's diagnostics['stages']; each over the ticks that"
        " report that stage)",
        " ".join([_key_titles(), f"{'median_us':>10}", *titles]),
    ]
    for case, figures in measured:
        if not figures["stages"]:
            continue
        values = [figures["stages"].get(name, math.nan) for name in names]
        cells = [_number(value, width) for value, (_, width) in zip(values, columns, strict=True)]
        lines.append(" ".join([_keys(case), _number(figures["median"], 10), *cells]))
    return lines


def _stage_columns(
    measured: Sequence[tuple[dict[str, Any], dict[str, Any]]], suffix: str
) -> tuple[list[str], list[tuple[str, int]], list[str]]:
    """The stages any case reported (:func:`ordered_stages`), their columns (title: the name
    and ``suffix``, width) and the titles right-aligned to their widths."""
    names = ordered_stages([name for _, figures in measured for name in figures["stages"]])
    columns = [(f"{name}{suffix}", max(len(name) + len(suffix), 8)) for name in names]
    return names, columns, [f"{title:>{width}}" for title, width in columns]


def tail_table(measured: Sequence[tuple[dict[str, Any], dict[str, Any]]]) -> list[str]:
    """The tail table: for each (case, figures) whose ticks reported stages, its slowest
    :data:`TAIL` of ticks by CPU time: their count, CPU median [us] and, per stage, their median
    over the case's median of that stage. One stage far above the others points at a code path
    (that stage's work grows on those ticks); all stages up alike point at the machine (the
    core ran slower for a while: a shared guest's neighbours, frequency, caches)."""
    names, columns, titles = _stage_columns(measured, "_x")
    if not names:
        return []
    lines = [
        f"# the slowest {TAIL:.0%} of each case's ticks by CPU time: each stage's median there over"
        " its median over all ticks",
        " ".join([_key_titles(), f"{'ticks':>6}", f"{'cpu_us':>8}", *titles]) + "  statuses",
    ]
    for case, figures in measured:
        if not figures["stages"]:
            continue
        tail = figures["tail"]
        ratios = [
            tail["stages"].get(name, math.nan) / figures["stages"].get(name, math.nan)
            for name in names
        ]
        cells = [
            f"{'-' if not math.isfinite(ratio) else f'{ratio:.2f}':>{width}}"
            for ratio, (_, width) in zip(ratios, columns, strict=True)
        ]
        head = [_keys(case), f"{tail['ticks']:>6}", _number(tail["cpu_median"], 8)]
        lines.append(" ".join([*head, *cells]) + f"  {tail['statuses']}")
    return lines


def crowd_cases(args: argparse.Namespace) -> Iterator[tuple[dict[str, Any], list[dict]]]:
    """(case, rows) of the seeded crowd, per robot, backend, native mode and number of people;
    every case's closed loop timed in ``--rounds`` alternating rounds (after its warm-up), so
    a change of the machine's speed during the run reaches every case alike."""
    loops = []
    for robot in args.robots:
        for solver in args.solvers:
            for native in args.native:
                for people in args.people:
                    slots = max(args.max_people, people) if args.max_people else None
                    for period in args.period:
                        loop = CrowdLoop(
                            robot, solver, people, native, slots, args.settings, period
                        )
                        loop.run(args.warmup)
                        case = {"robot": robot, "solver": solver, "source": crowd_source(period)}
                        loops.append(({**case, "people": people}, loop, []))
    rounds = max(1, min(args.rounds, args.samples))
    for index in range(rounds):
        ticks = args.samples * (index + 1) // rounds - args.samples * index // rounds
        for _, loop, rows in loops:
            rows += loop.run(ticks)
    for case, loop, rows in loops:
        yield {**case, "code": loop.code}, rows


def crowd_source(period: float) -> str:
    """The source column of the seeded crowd: "crowd", or "crowd@Nms" when paced every N ms (one
    cell without spaces, as every cell of the tables)."""
    return "crowd" if period == 0.0 else f"crowd@{period * 1e3:g}ms"


def replay_cases(
    args: argparse.Namespace, sets: Sequence[Any]
) -> Iterator[tuple[dict[str, Any], list[dict]]]:
    """(case, rows) of the recorded ``sets``, per robot, backend, native mode and set: at least
    ``--samples`` ticks in whole passes over the set, the first ``--samples`` kept."""
    for robot in args.robots:
        for solver in args.solvers:
            for native in args.native:
                for problem_set in (s for s in sets if s.robot == robot):
                    tick_case = TickCase(
                        args.samples, problem_set=problem_set, solver=solver, native=native
                    )
                    passes = passes_needed(args.samples, tick_case.size, rounds=1)
                    rows = tick_case.chunk(passes, args.warmup, 0, math.inf)[: args.samples]
                    case = {"robot": robot, "solver": solver, "code": tick_case.code}
                    yield {**case, "source": problem_set.name, "people": problem_set.people}, rows


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.tick", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--robots", nargs="+", default=["scout_mini", "go1"])
    parser.add_argument(
        "--solvers", nargs="+", default=[FilterConfig().solver], help="backends, or 'all'"
    )
    parser.add_argument(
        "--people",
        nargs="+",
        type=int,
        default=[0, 1, 5, 20, 50],
        help="crowd sizes (with --problems: the sets with these numbers of people)",
    )
    parser.add_argument("--samples", type=int, default=1000, help=">= 1000 for percentiles")
    parser.add_argument(
        "--max-people",
        type=int,
        default=0,
        metavar="K",
        help="the filter's K: at least this, and at least each crowd size (0: the default 20)",
    )
    parser.add_argument("--warmup", type=int, default=100)
    parser.add_argument(
        "--rounds",
        type=int,
        default=10,
        help="seeded crowd: the cases' closed loops timed in this many alternating rounds",
    )
    parser.add_argument(
        "--native",
        nargs="+",
        default=[FilterConfig().native],
        choices=["auto", "off", "require"],
        help="FilterConfig.native modes to time (the code column says what ran)",
    )
    parser.add_argument(
        "--problems",
        type=Path,
        default=None,
        metavar="DIR",
        help="replay the ticks of the problem sets recorded in DIR instead of the seeded crowd "
        "(--robots and --people select the sets)",
    )
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        metavar="TOML",
        help="FilterConfig settings for the seeded crowd (robot, solver and native come from "
        "the options above), e.g. groups = false",
    )
    parser.add_argument(
        "--period",
        nargs="+",
        type=machine.period,
        default=[0.0],
        metavar="S",
        help="seeded crowd: start a tick at most every S seconds, sleeping in between as a "
        "control loop does (0.05: 20 Hz; 0, the default: back to back); several values are "
        "cases timed in the same rounds",
    )
    parser.add_argument(
        "--no-pin",
        action="store_true",
        help="leave the CPU affinity and the BLAS threads alone (as a deployed filter runs: "
        "then FilterConfig.blas_threads decides)",
    )
    args = parser.parse_args(argv)
    if any(args.period) and args.problems is not None:
        parser.error("argument --period: paces the seeded crowd, not --problems replays")
    args.settings = {}
    if args.config is not None:
        args.settings = load_toml(args.config)
        args.settings.pop("robot", None)
    if args.solvers == ["all"]:
        args.solvers = available_solvers()
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.problems is None:
        cases = crowd_cases(args)
        source = "a seeded crowd, closed loop, default N/K"
    else:
        sets = [s for s in load_sets(args.problems) if s.ticks and s.people in args.people]
        sets.sort(key=lambda s: (s.people, s.name))
        if not any(s.robot in args.robots for s in sets):
            print(f"no set in {args.problems} has those robots and people", file=sys.stderr)
            return 2
        cases = replay_cases(args, sets)
        source = f"the ticks recorded in {args.problems}, replayed with their settings"
    with machine.pinned_unless(args.no_pin) as hygiene:
        print(f"# {machine.cpu_model()}, Python {sys.version.split()[0]}, {hygiene}")
        print(f"# SafetyFilter.step on {source},")
        print(f"# {args.samples} samples after {args.warmup} warm-up")
        print("# wall: perf_counter_ns; cpu: thread_time_ns (excludes time the core was taken by")
        print("# other processes); build/solve: medians of the step's own diagnostics over the")
        print("# ticks that solved a QP ('-': none did); code: the per-tick casadi function as")
        print("# compiled C (native) or casadi's VM (vm); source: crowd (crowd@Nms: paced every")
        print("# N ms) or the recorded set; x_solve: the tick's median over the filter's own")
        print("# solve median in this run")
        print(header())
        measured = []
        for case, rows in cases:
            figures = summarise(rows)
            measured.append((case, figures))
            print(totals_row(case, figures), flush=True)
    for line in [*stage_table(measured), *tail_table(measured)]:
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
