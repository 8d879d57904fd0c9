"""Time SafetyFilter.step per backend and crowd size (median, p99, max; perf_counter_ns).

    python benchmarks/tick.py                       # default backend, both robots
    python benchmarks/tick.py --solvers daqp osqp qpsolvers:quadprog --samples 2000

Each case drives the robot through a seeded crowd scenario (people walking on straight lines
around the robot's path, the robot commanded forward and turning gently) so the QP changes every
tick as in closed loop. Warm-up ticks are discarded. The process is pinned to one core and BLAS
to one thread when possible. Prints one table row per (robot, backend, people).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time

import numpy as np

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter
from safety_filter.solvers import available_solvers


def _pin() -> str:
    notes = []
    if hasattr(os, "sched_setaffinity"):
        cores = sorted(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cores[-1]})
        notes.append(f"pinned to core {cores[-1]}")
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
        notes.append("1 BLAS thread")
    except ImportError:
        notes.append("threadpoolctl missing: BLAS threads not limited")
    return ", ".join(notes)


def crowd(count: int, tick: int, dt: float, rng_seed: int, robot_x: float) -> list[Person]:
    """``count`` people walking on seeded straight lines, 1-6 m around the robot."""
    rng = np.random.default_rng(rng_seed)
    start = rng.uniform([-3.0, -4.0], [6.0, 4.0], size=(count, 2))
    start[:, 0] += robot_x
    speed = rng.uniform(0.0, 1.4, size=count)
    angle = rng.uniform(-math.pi, math.pi, size=count)
    velocity = np.stack([speed * np.cos(angle), speed * np.sin(angle)], axis=1)
    position = start + velocity * (tick % 200) * dt
    # keep the crowd around the robot: people who wandered off come back on the other side
    position[:, 0] = robot_x - 3.0 + (position[:, 0] - robot_x + 3.0) % 9.0
    position[:, 1] = -4.0 + (position[:, 1] + 4.0) % 8.0
    return [Person(i, tuple(position[i]), tuple(velocity[i])) for i in range(count)]


def run_case(robot: str, solver: str, people: int, samples: int, warmup: int) -> dict:
    config = FilterConfig(robot=robot, solver=solver)
    filt = SafetyFilter(config)
    dt = config.dt
    times = np.empty(samples, dtype=np.int64)
    statuses: dict[str, int] = {}
    x = 0.0
    for tick in range(warmup + samples):
        crowd_now = crowd(people, tick, dt, 7, x) if people else []
        state = RobotState((x, 0.0), 0.0, (0.5, 0.0), 0.0)
        nominal = Command(0.8, 0.0, 0.2 * math.sin(0.05 * tick))
        begin = time.perf_counter_ns()
        result = filt.step(nominal, state, crowd_now, t=tick * dt)
        elapsed = time.perf_counter_ns() - begin
        x = (x + 0.02) % 5.0
        if tick >= warmup:
            times[tick - warmup] = elapsed
            statuses[result.status.value] = statuses.get(result.status.value, 0) + 1
    us = times / 1e3
    return {
        "median": float(np.median(us)),
        "p99": float(np.percentile(us, 99)),
        "max": float(np.max(us)),
        "statuses": statuses,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["scout_mini", "go1"])
    parser.add_argument("--solvers", nargs="+", default=[FilterConfig().solver])
    parser.add_argument("--people", nargs="+", type=int, default=[0, 1, 5, 20, 50])
    parser.add_argument("--samples", type=int, default=1000, help=">= 1000 for percentiles")
    parser.add_argument("--warmup", type=int, default=100)
    args = parser.parse_args(argv)
    if args.solvers == ["all"]:
        args.solvers = available_solvers()
    machine = platform.processor() or platform.machine()
    print(f"# {machine}, Python {sys.version.split()[0]}, {_pin()}")
    print(f"# SafetyFilter.step, default N/K, {args.samples} samples after {args.warmup} warm-up")
    header = f"{'robot':<11} {'solver':<20} {'people':>6} {'median_us':>10} {'p99_us':>9}"
    print(f"{header} {'max_us':>9}  statuses")
    for robot in args.robots:
        for solver in args.solvers:
            for people in args.people:
                row = run_case(robot, solver, people, args.samples, args.warmup)
                cells = f"{robot:<11} {solver:<20} {people:>6} {row['median']:>10.1f}"
                print(
                    f"{cells} {row['p99']:>9.1f} {row['max']:>9.1f}  {row['statuses']}", flush=True
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
