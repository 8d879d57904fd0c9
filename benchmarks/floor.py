"""The compiled floor of the tick: the per-tick function and DAQP alone, against the whole step.

    python -m benchmarks.floor                                   # both robots, 20 people
    python -m benchmarks.floor --robots go1 --people 100 --max-people 100
    python -m benchmarks.floor --period 0.05 --ticks 300 --rounds 1   # paced at 20 Hz

Issue 12 asks for a tick at most twice the filter's own DAQP solve. This benchmark measures what
any tick must contain, in the same run as the whole tick, so the ratio can be read against it.
One closed loop per case (:mod:`.hot_path`'s: the seeded crowd of :mod:`.tick`, the robot
moving with the filter's output) is run once with every input of the per-tick casadi function
(:class:`~safety_filter.model.TickModel`'s input arrays) and every QP recorded. Then, in rounds
that alternate with timed closed loops of ``SafetyFilter.step`` (so all see the same machine):

- ``per-tick function``: each tick's recorded inputs written into the model's buffers and the
  function run (compiled C or casadi's VM), nothing else;
- ``DAQP transform`` / ``update`` / ``solve``: the filter's DAQP backend's three steps on each
  recorded QP, in tick order from a fresh workspace (so the working set carries over from
  tick to tick as in the filter): the least-distance transform (G R^-1 and R^-T q, one BLAS
  product), ``daqp.Model.update`` and ``daqp.Model.solve``.

The replays are checked against the recording: the function's outputs and DAQP's solutions
must equal the filter's bit for bit ("replays equal the filter's: yes"). Printed per case: the
medians and p99 of each, the whole step, the floor (the function plus the three DAQP steps)
and the step's remainder (everything else: the Python around them), and the step over the
filter's solve (the ratio issue 12 bounds by 2). Only the default DAQP backend is timed.
``--period S`` waits S seconds (:class:`.machine.Pacer`) before each replayed tick of the
function, each replayed QP and each step, as a control loop runs: the floor of a paced tick,
each part starting cold (docs/benchmarking.md, "Paced ticks").
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from typing import Any

import numpy as np

from . import machine
from .hot_path import closed_loop, implementation

NS = time.perf_counter_ns
#: Rows of the report, in order.
PARTS = ("per-tick function", "DAQP transform", "DAQP update", "DAQP solve")


def record(impl, config, people: int, ticks: int) -> dict[str, list]:
    """The per-tick function's inputs and outputs and the QPs and solutions of one closed loop."""
    filt = impl.SafetyFilter(config)
    model, backend = filt.model, filt.backend
    inputs, outputs, problems, solutions = [], [], [], []
    evaluate, solve = model._eval, backend.solve

    def recording_eval() -> None:
        inputs.append([a.copy() for a in _model_inputs(model)])
        evaluate()
        outputs.append(model._values.copy())

    def recording_solve(problem, warm_start=None):
        result = solve(problem, warm_start)
        copies = {name: getattr(problem, name).copy() for name in ("q", "G", "h", "lb", "ub")}
        problems.append(dataclasses.replace(problem, **copies))  # P: the filter's one array
        solutions.append(None if result.x is None else result.x.copy())
        return result

    model._eval, backend.solve = recording_eval, recording_solve
    for _ in closed_loop(impl, filt, people, ticks):
        pass
    return {"inputs": inputs, "outputs": outputs, "problems": problems, "solutions": solutions}


def _model_inputs(model) -> tuple[np.ndarray, ...]:
    """The arrays the per-tick function reads, in its argument order."""
    return (model.x0, model.commands, model.persons, model.motion, model.groups)


def replay_function(
    model, rec: dict[str, list], times: dict[str, list[int]], pace: machine.Pacer
) -> bool:
    """Run the function alone on each recorded input (``pace`` before each); True when every
    output is the recorded."""
    same = True
    buffers = _model_inputs(model)
    for values, expected in zip(rec["inputs"], rec["outputs"], strict=True):
        for buffer, value in zip(buffers, values, strict=True):
            buffer[...] = value
        pace()
        begin = NS()
        model._eval()
        times["per-tick function"].append(NS() - begin)
        same = same and np.array_equal(model._values, expected)
    return same


def replay_daqp(
    backend_type, rec: dict[str, list], times: dict[str, list[int]], pace: machine.Pacer
) -> bool:
    """The DAQP backend's steps on each recorded QP from a fresh workspace, timed one by one
    (``pace`` before each QP); True when every solution is the filter's."""
    backend = backend_type(time_limit=None)
    same = True
    for problem, expected in zip(rec["problems"], rec["solutions"], strict=True):
        pace()
        if backend._model is None:
            backend.setup(problem)  # (the filter's first solve: set up, then solved as is)
            begin = NS()
        else:
            backend._bounds(problem)
            begin = NS()
            backend._transform(problem)
            transformed = NS()
            backend._model.update(
                f=backend._linear, A=backend._rows, bupper=backend._upper, blower=backend._lower
            )
            updated = NS()
            times["DAQP transform"].append(transformed - begin)
            times["DAQP update"].append(updated - transformed)
            begin = updated
        z, _, flag, _ = backend._model.solve()
        times["DAQP solve"].append(NS() - begin)
        x = backend._inverse @ z if int(flag) in (1, 2) else None
        same = same and (
            (x is None and expected is None)
            or (x is not None and expected is not None and np.array_equal(x, expected))
        )
    return same


def timed_steps(
    impl, config, people: int, ticks: int, warmup: int, step: list[int], pace: machine.Pacer
) -> list:
    """A fresh filter's closed loop with ``step`` timed (after ``warmup`` ticks; ``pace``
    before each); the filter's own solve times [s] of the timed ticks that solved a QP."""
    filt = impl.SafetyFilter(config)
    solve, solve_times = filt.backend.solve, []

    def noting_solve(problem, warm_start=None):
        result = solve(problem, warm_start)
        solve_times.append(result.solve_time)
        return result

    filt.backend.solve = noting_solve
    for tick, elapsed, _ in closed_loop(impl, filt, people, warmup + ticks, pace=pace):
        if tick >= warmup:
            step.append(elapsed)
        else:
            solve_times.clear()
    return solve_times


def run_case(impl, robot: str, people: int, args: argparse.Namespace) -> bool:
    """Record, replay and time one (robot, people) case; print it; True when the replays equal
    the filter's."""
    settings: dict[str, Any] = {"robot": robot, "native": args.native}
    if args.max_people is not None:
        settings["max_people"] = args.max_people
    config = impl.FilterConfig(**settings)
    if config.solver != "daqp":
        raise SystemExit(f"benchmarks.floor times the daqp backend, not {config.solver!r}")
    filt = impl.SafetyFilter(config)  # the model (compiled once) and the backend type
    rec = record(impl, config, people, args.warmup + args.ticks)
    times: dict[str, list[int]] = {name: [] for name in PARTS}
    step: list[int] = []
    solve_times: list[float] = []
    same = True
    rounds = max(1, args.rounds)
    pace = machine.Pacer(args.period)
    for _ in range(rounds):
        same = replay_function(filt.model, rec, times, pace) and same
        same = replay_daqp(type(filt.backend), rec, times, pace) and same
        per_round = max(1, args.ticks // rounds)
        solve_times += timed_steps(impl, config, people, per_round, args.warmup, step, pace)
    paced = f", paced every {args.period * 1e3:g} ms" if args.period else ""
    print(
        f"\n{robot}, {people} people (K {config.max_people}), {len(rec['problems'])} QPs in "
        f"{args.warmup + args.ticks} recorded ticks, {rounds} rounds, native {args.native}{paced}"
    )
    print(f"  {'':<24} {'calls':>7} {'median_us':>10} {'p99_us':>9}")
    medians = {}
    for name in (*PARTS, "SafetyFilter.step"):
        ns = step if name == "SafetyFilter.step" else times[name]
        if not ns:
            print(f"  {name:<24} {0:>7}")
            continue
        us = np.asarray(ns) / 1e3
        medians[name] = float(np.median(us))
        print(f"  {name:<24} {len(us):>7} {medians[name]:>10.1f} {np.percentile(us, 99):>9.1f}")
    if len(medians) == len(PARTS) + 1:
        floor = sum(medians[name] for name in PARTS)
        whole = medians["SafetyFilter.step"]
        filter_solve = float(np.median(solve_times)) * 1e6 if solve_times else float("nan")
        print(f"  floor (function + DAQP's three steps): {floor:.1f} us")
        print(f"  the rest of the step (step - floor):   {whole - floor:.1f} us")
        print(f"  filter's own solve median:             {filter_solve:.1f} us")
        print(f"  step / filter's solve:                 {whole / filter_solve:.1f}x")
    print(f"  replays equal the filter's: {'yes' if same else 'NO'}")
    return same


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["scout_mini", "go1"])
    parser.add_argument("--people", nargs="+", type=int, default=[20])
    parser.add_argument("--ticks", type=int, default=2000, help="closed-loop ticks per case")
    parser.add_argument("--warmup", type=int, default=100)
    parser.add_argument("--rounds", type=int, default=4, help="alternating rounds")
    parser.add_argument("--native", default="auto", choices=["auto", "off", "require"])
    parser.add_argument("--max-people", type=int, help="the filter's K (default: its own)")
    parser.add_argument("--no-pin", action="store_true", help="leave the CPU affinity alone")
    parser.add_argument(
        "--period",
        type=machine.period,
        default=0.0,
        metavar="S",
        help="sleep until S seconds after the last call before each replayed tick and each "
        "step, as a control loop runs (0.05: 20 Hz; default 0: back to back)",
    )
    args = parser.parse_args(argv)
    impl = implementation("safety_filter")
    same = True
    with machine.pinned_unless(args.no_pin) as pinned:
        print(f"# {impl.file}; Python {sys.version.split()[0]}, numpy {np.__version__}, {pinned}")
        print("# per call: perf_counter_ns; DAQP's steps are the filter's backend's, replayed")
        for robot in args.robots:
            for people in args.people:
                same = run_case(impl, robot, people, args) and same
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
