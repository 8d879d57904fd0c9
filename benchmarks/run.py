"""Solver benchmark for the safety filter's QPs: ``python benchmarks/run.py [options]``.

    python benchmarks/run.py --quick --out /tmp/bench          # < 2 min smoke run
    python benchmarks/run.py --cores 0,1 --out bench-results    # full run
    python benchmarks/run.py --solvers 'native:*' 'qpsolvers:daqp' --problems bench-results/problems

Records the filter's QPs from closed-loop scenarios (or reuses ``--problems DIR``), times every
selected backend on them with every answer checked, and writes into ``--out``: results.json,
summary.csv, samples.csv (one row per timed solve), ticks.csv, results.md, percentiles.png and
profiles.png. See benchmarks/README.md for the protocol.
"""

from __future__ import annotations

import machine

machine.single_thread_environment()  # before numpy or any BLAS user is imported

import argparse  # noqa: E402
import fnmatch  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from datetime import datetime, timezone  # noqa: E402
from pathlib import Path  # noqa: E402

import catalogue  # noqa: E402
import numpy as np  # noqa: E402
import record  # noqa: E402
import report  # noqa: E402
from backends import PRESETS  # noqa: E402
from checks import Tolerances  # noqa: E402
from harness import Case, run_cases  # noqa: E402
from summary import profiles, summarise  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

#: Performance-profile abscissae (time ratio to the fastest correct backend).
TAUS = np.logspace(0, 3, 200)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python benchmarks/run.py", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--quick", action="store_true", help="short sets, few samples (< 2 min)")
    parser.add_argument(
        "--cores", default=None, help="comma-separated CPU ids to pin to (default: current set)"
    )
    parser.add_argument(
        "--solvers",
        nargs="+",
        default=["*"],
        metavar="PATTERN",
        help="backend names or shell patterns, e.g. 'qpsolvers:*' native:daqp (default: all)",
    )
    parser.add_argument("--out", type=Path, default=Path("bench-results"), help="output folder")
    parser.add_argument(
        "--problems", type=Path, default=None, help="reuse the sets recorded in this folder"
    )
    parser.add_argument("--samples", type=int, default=None, help="solves per case (>= 1000 full)")
    parser.add_argument("--rounds", type=int, default=None, help="shuffled rounds over all cases")
    parser.add_argument("--warmup", type=int, default=20, help="discarded solves per chunk")
    parser.add_argument(
        "--budget-us", type=float, default=1000.0, help="tick budget for deadline misses [us]"
    )
    parser.add_argument(
        "--presets",
        nargs="+",
        default=["mid"],
        choices=sorted(PRESETS),
        help="accuracy presets (eps_abs: low 1e-3, mid 1e-6, high 1e-9; default: solver's own)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the solver order")
    parser.add_argument("--list", action="store_true", help="list the backend names and exit")
    return parser.parse_args(argv)


def select(names: list[str], patterns: list[str]) -> list[str]:
    """The names matching any of ``patterns`` (exact names or fnmatch patterns)."""
    return [name for name in names if any(fnmatch.fnmatchcase(name, p) for p in patterns)]


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    started = time.perf_counter()
    samples = args.samples or (30 if args.quick else 1000)
    rounds = args.rounds or (1 if args.quick else 3)
    cores = [int(c) for c in args.cores.split(",")] if args.cores else None
    affinity = machine.pin(cores) if cores else sorted(machine.os.sched_getaffinity(0))
    tol = Tolerances()
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)

    available = catalogue.backends(args.presets)
    if args.list:
        for name in available:
            print(name)
        return 0
    chosen = select(list(available), args.solvers)
    if not chosen:
        print(f"no backend matches {args.solvers}; try --list", file=sys.stderr)
        return 2

    problem_dir = args.problems or out / "problems"
    sets = record.problem_sets(problem_dir, quick=args.quick, record=args.problems is None)
    for problem_set in sets:
        problem_set.solve_references(tol)
        print(
            f"set {problem_set.name}: {len(problem_set.problems)} QPs "
            f"(n={problem_set.problems[0].n}, m={problem_set.problems[0].m}), "
            f"references: {problem_set.reference_sources()}"
        )

    cases = [Case(available[name](), problem_set) for name in chosen for problem_set in sets]
    with threadpool_limits(limits=1), (out / "samples.csv").open("w", newline="") as sink:
        order = run_cases(cases, samples, rounds, args.warmup, tol, args.seed, sink)

    rows = []
    for name in chosen:
        mine = [case for case in cases if case.backend.name == name]
        backend = mine[0].backend
        for people in sorted({case.problem_set.people for case in mine}):
            group = [case for case in mine if case.problem_set.people == people]
            figures = summarise(
                [row for case in group for row in case.samples],
                args.budget_us,
                [t for case in group for t in case.setup_us],
            )
            rows.append(
                {
                    "backend": name,
                    "mode": backend.mode,
                    "preset": backend.preset,
                    "settings": backend.settings,
                    "group": "+".join(case.problem_set.name for case in group),
                    "people": people,
                    **figures,
                }
            )
    curves = {
        people: profiles(
            {
                case.backend.name: case.samples
                for case in cases
                if case.problem_set.people == people
            },
            TAUS,
        )
        for people in sorted({s.people for s in sets})
    }
    results = {
        "command": [sys.executable, *sys.argv],
        "finished": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "duration_s": time.perf_counter() - started,
        "machine": machine.describe(),
        "settings": {
            "quick": args.quick,
            "samples_per_case": samples,
            "rounds": rounds,
            "warmup": args.warmup,
            "budget_us": args.budget_us,
            "presets": args.presets,
            "seed": args.seed,
            "cores": affinity,
            "gc_disabled_while_timing": True,
            "tolerances": tol.__dict__,
        },
        "problem_sets": [s.describe() for s in sets],
        "order": order,
        "solve": rows,
        "profiles": {"taus": TAUS, "curves": curves},
    }
    report.write_json(out / "results.json", results)
    report.write_csv(out / "summary.csv", rows, report.SUMMARY_FIELDS)
    report.plot_percentiles(out / "percentiles.png", rows, args.budget_us)
    report.plot_profiles(out / "profiles.png", curves, TAUS)
    markdown = report.markdown(results)
    (out / "results.md").write_text(markdown, encoding="utf-8")
    print(markdown)
    print(
        f"\nwrote {out}/results.json, summary.csv, samples.csv, results.md, *.png "
        f"in {time.perf_counter() - started:.0f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
