"""Mutation check: would the tests notice a deliberate bug?

Copies the package and the tests to a scratch directory, applies each mutation of
:data:`MUTATIONS` there on its own (a small exact search/replace in one source file), runs the
tests named for it with a timeout, and prints a table:

    mutation | tests run | result

- ``killed``: the named tests failed (pytest exit 1): the bug was noticed.
- ``survived``: they passed with the bug in place: a gap in the tests.
- ``stale``: the search text is not (exactly once) in the file any more; the code moved and the
  mutation must be updated. Never counted as killed.
- ``timeout`` / ``error``: the tests hung, or pytest could not run them (collection error,
  no tests): not counted as killed either.

Before the mutations the named tests are run once on the unmutated copy; any failure there
aborts (a mutation "killed" by a test that fails anyway proves nothing). Exit status 0 only when
every mutation was killed.

Usage (from the repository root)::

    python tests/mutation/run.py                 # every mutation
    python tests/mutation/run.py --list          # names only
    python tests/mutation/run.py --only monitor-disabled --only closing-speed-ignored
    python tests/mutation/run.py --timeout 300 --keep   # keep the scratch copy

It never touches the working tree: only the scratch copy is edited. The suite runs with
``SAFETY_FILTER_NATIVE=off`` (as tests/conftest.py sets), so a mutated casadi formula is what
runs, never a cached compiled library.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: What is copied to the scratch directory (tests import the package and their helpers).
COPIED = ("safety_filter", "platforms", "tests", "pyproject.toml")


@dataclass(frozen=True)
class Mutation:
    """One deliberate bug: replace ``search`` (must occur exactly once) by ``replace`` in
    ``path`` (relative to the repository root), then run ``tests`` (pytest node ids)."""

    name: str
    path: str
    search: str
    replace: str
    tests: tuple[str, ...]


FILTER = "safety_filter/filter.py"
VALIDATION = "safety_filter/validation.py"
SMOOTHING = "safety_filter/smoothing.py"
T_CONTRACT = "tests/test_contract.py"
T_FILTER = "tests/test_filter.py"
T_PROPS = "tests/test_filter_properties.py"
T_LOOP = "tests/test_filter_closed_loop.py"
T_CONS = "tests/test_constraints.py"
T_ORACLE = "tests/test_filter_oracle.py"

MUTATIONS: tuple[Mutation, ...] = (
    Mutation(
        "nan-person-position-accepted",
        VALIDATION,
        "    if not _pair(person.position, MAX_COORDINATE):",
        "    if False:",
        (T_FILTER,),
    ),
    Mutation(
        "nominal-not-clamped-when-free",
        FILTER,
        "            return self._shape(target, status, None, measured, clock, record)",
        "            return self._shape(u_nom, FilterStatus.FREE, None, measured, clock, record)",
        (T_FILTER, T_PROPS),
    ),
    Mutation(
        "personalization-file-ignored",
        FILTER,
        "        self.slots = PeopleSlots(self.profile, self.params, cfg.max_people, stop_model)",
        "        self.slots = PeopleSlots(self.profile, self.params, cfg.max_people, None)",
        (T_FILTER,),
    ),
    Mutation(
        "monitor-disabled",
        FILTER,
        "            if not self._passes(proposal, measured):",
        "            if False:",
        (T_PROPS, T_ORACLE),
    ),
    Mutation(
        "closing-speed-ignored",
        "safety_filter/constraints/braking.py",
        "        closing=people[:, BrakingColumn.CLOSING],\n        arithmetic=CASADI,",
        "        closing=0.0,\n        arithmetic=CASADI,",
        (T_PROPS, T_ORACLE),
    ),
    Mutation(
        "no-emergency-stop-on-solver-failure",
        FILTER,
        "            return self._emergency(FilterStatus.STOP, failure, start, record)",
        "            return self._shape(u_nom, FilterStatus.CONSTRAINED, data, measured, clock, "
        "record)",
        (T_FILTER,),
    ),
    Mutation(
        "reaction-time-ignored-in-braking",
        "safety_filter/constraints/braking.py",
        "        reaction_time=profile.t1,\n        accel=accel,\n"
        "        closing=people[:, BrakingColumn.CLOSING],",
        "        reaction_time=0.0,\n        accel=accel,\n"
        "        closing=people[:, BrakingColumn.CLOSING],",
        (T_PROPS, T_ORACLE),
    ),
    Mutation(
        "human-speed-term-dropped-from-d-safety",
        "safety_filter/proxemics/zones.py",
        "    return closing * f_v * (t1 + t2) + r_min + robot_size\n",
        "    return 0.0 * closing * f_v * (t1 + t2) + r_min + robot_size\n",
        (T_PROPS, T_ORACLE),
    ),
    Mutation(
        "separation-row-sign-flipped",
        "safety_filter/constraints/separation.py",
        "            rows.append(ca.if_else(use, -coefficients, 0.0))",
        "            rows.append(ca.if_else(use, coefficients, 0.0))",
        (T_CONS,),
    ),
    Mutation(
        "speed-cap-ignored",
        "safety_filter/constraints/speed_cap.py",
        "        rhs = self.shrink * tick.field - ca.mtimes(grad_j, tick.commands)",
        "        rhs = self.shrink * tick.field - ca.mtimes(grad_j, tick.commands) + 100.0",
        (T_FILTER, T_LOOP),
    ),
    Mutation(
        "track-hold-dropped",
        "safety_filter/tracks.py",
        "        if t is None or self.hold_time <= 0.0:",
        "        if True:",
        (T_FILTER,),
    ),
    Mutation(
        "duplicate-ids-accepted",
        VALIDATION,
        "        if pid in ids:",
        "        if False:",
        (T_FILTER,),
    ),
    Mutation(
        "time-going-backwards-accepted",
        VALIDATION,
        "    elif last_t is not None and float(t) <= last_t:  # type: ignore[arg-type]",
        "    elif last_t is not None and float(t) == last_t:  # type: ignore[arg-type]",
        (T_FILTER,),
    ),
    Mutation(
        "ruckig-normal-limits-doubled",
        "safety_filter/smoothing.py",
        "        self._normal = self._input(profile.max_acceleration, profile.max_jerk, "
        "emergency=False)",
        "        self._normal = self._input(\n"
        "            [2 * a for a in profile.max_acceleration],\n"
        "            [2 * j for j in profile.max_jerk],\n"
        "            emergency=False,\n"
        "        )",
        (T_FILTER, T_PROPS),
    ),
    Mutation(
        "emergency-stop-limits-doubled",
        "safety_filter/smoothing.py",
        "        self._emergency = self._input(\n"
        "            profile.emergency_deceleration, profile.emergency_jerk, emergency=True\n"
        "        )",
        "        self._emergency = self._input(\n"
        "            [2 * a for a in profile.emergency_deceleration],\n"
        "            [2 * j for j in profile.emergency_jerk],\n"
        "            emergency=True,\n"
        "        )",
        (T_FILTER, T_PROPS),
    ),
    Mutation(
        "direction-factor-undercuts-closing-speed",
        "safety_filter/proxemics/zones.py",
        "    return arithmetic.maximum(linear, arithmetic.maximum(arithmetic.cos(abs_alpha), 0.0))",
        "    return linear",
        ("tests/test_zones.py", T_PROPS, T_ORACLE),
    ),
    Mutation(
        "footprint-ignored-in-required-distance",
        "safety_filter/model.py",
        "    req_now = d_now + ca.fmax(\n"
        "        _extent(bearing, motion[MotionInput.ROTATION], corners) - params.robot_size, 0.0\n"
        "    )",
        "    req_now = d_now + 0.0 * (",
        (T_LOOP, T_ORACLE),
    ),
    Mutation(
        "engaged-stop-target-ignored",
        "safety_filter/model.py",
        "    target = ca.if_else(engaged, ca.fmax(stop, req_now), req_now)",
        "    target = req_now",
        (T_LOOP,),
    ),
    Mutation(
        "farthest-people-fill-the-slots",
        "safety_filter/people.py",
        '        chosen = candidates[distance[candidates].argsort(kind="stable")][: self.slots]',
        '        chosen = candidates[(-distance[candidates]).argsort(kind="stable")][: self.slots]',
        (T_FILTER, T_ORACLE),
    ),
    Mutation(
        "invalid-input-passes-the-nominal",
        FILTER,
        "                result = self._emergency(FilterStatus.INVALID_INPUT, problem, start, "
        "record)",
        "                result = FilterResult(nominal, FilterStatus.INVALID_INPUT, problem, "
        "record)",
        (T_FILTER,),
    ),
    Mutation(
        "hard-row-violation-accepted",
        FILTER,
        "        if not violation <= HARD_ROW_TOLERANCE:  # NaN fails too",
        "        if violation > 1e9:",
        (T_FILTER,),
    ),
    Mutation(
        "heading-rotation-ignored-in-monitor",
        "safety_filter/monitor.py",
        "        motion[2] = rotation_during_stop(",
        "        motion[2] = 0.0 * rotation_during_stop(",
        (T_PROPS, T_ORACLE, T_LOOP),
    ),
    Mutation(
        "bearing-sweep-ignored",
        "safety_filter/constraints/braking.py",
        "    return bearing + (low + high) / 2, (high - low) / 2",
        "    return bearing + 0.0 * low, 0.0 * high",
        (T_LOOP, T_PROPS, T_ORACLE),
    ),
    Mutation(
        "arrival-hold-never-engages",
        "safety_filter/arrival.py",
        "                self.held.add(pid)",
        "                pass",
        ("tests/test_arrival.py", T_LOOP),
    ),
    Mutation(
        "equilibrium-never-backs-off",
        "safety_filter/arrival.py",
        "                track.phase = Phase.BACK_OFF",
        "                pass",
        ("tests/test_equilibrium.py",),
    ),
    Mutation(
        "equilibrium-back-off-unbounded",
        "safety_filter/arrival.py",
        "            speed = min(self.reverse, self.rules.back_off_gain * max(shortfall, 0.0))",
        "            speed = 1.0 * max(shortfall, 0.0) / 0.05",
        ("tests/test_equilibrium.py",),
    ),
    Mutation(
        "nan-passes-the-fast-path",
        VALIDATION,
        "        return value - value == 0.0 and -bound <= value <= bound",
        "        return True",
        (T_CONTRACT, T_FILTER),
    ),
    Mutation(
        "huge-yaw-accepted",
        VALIDATION,
        "MAX_ANGLE = 2.0**32",
        "MAX_ANGLE = 1e300",
        (T_CONTRACT,),
    ),
    Mutation(
        "none-time-after-times-accepted",
        VALIDATION,
        '        if last_t is not None:\n            return f"t: None after timed ticks',
        '        if False:\n            return f"t: None after timed ticks',
        (T_CONTRACT,),
    ),
    Mutation(
        "step-lets-exceptions-out",
        FILTER,
        "        except Exception as err:\n            # A fault inside the tick",
        "        except ArithmeticError as err:\n            # A fault inside the tick",
        (T_CONTRACT,),
    ),
    Mutation(
        "emergency-stop-may-speed-up",
        SMOOTHING,
        "        return np.minimum(velocity, 0.0), np.maximum(velocity, 0.0)",
        "        return lower, upper",
        (T_CONTRACT, "tests/test_smoothing.py", "tests/test_smoothing_replay.py"),
    ),
    Mutation(
        "emergency-stop-may-speed-up-float-path",
        SMOOTHING,
        "                low = v if v < 0.0 else 0.0  # np.minimum(v, 0.0): ties give the second",
        "                low = lower[i]",
        (T_CONTRACT, "tests/test_smoothing.py", "tests/test_smoothing_replay.py"),
    ),
    Mutation(
        "no-zero-crossing-guard",
        SMOOTHING,
        "    low = np.where((target < 0.0) | (velocity < 0.0), lower, 0.0)",
        "    low = lower",
        ("tests/test_smoothing.py", T_CONTRACT, "tests/test_smoothing_replay.py"),
    ),
    Mutation(
        "no-zero-crossing-guard-float-path",
        SMOOTHING,
        "                low = lower[i] if (t < 0.0 or v < 0.0) else 0.0",
        "                low = lower[i]",
        ("tests/test_smoothing.py", T_CONTRACT, "tests/test_smoothing_replay.py"),
    ),
    Mutation(
        "reverse-against-the-nominal",
        FILTER,
        "        forward_low[0], reverse_high[0] = 0.0, 0.0",
        "        pass",
        (T_CONTRACT,),
    ),
    Mutation(
        "start-above-the-limits",
        SMOOTHING,
        "        self.velocity = np.clip(velocity, self.lower, self.upper)",
        "        self.velocity = velocity.copy()",
        (T_CONTRACT, "tests/test_smoothing.py"),
    ),
    Mutation(
        "perception-latency-ignored",
        FILTER,
        "            if self._latency > 0.0:",
        "            if False:",
        (T_CONTRACT,),
    ),
    Mutation(
        "violated-group-row-dropped",
        "safety_filter/constraints/group_space.py",
        "                use = group.used > 0.5\n",
        "                use = ca.logic_and(group.used > 0.5, gap >= 0.0)\n",
        ("tests/test_qp_assembly.py", "tests/test_group_space.py"),
    ),
    Mutation(
        "missed-group-forgotten",
        FILTER,
        "        kept = self.group_memory.update(self._last_t, found)",
        "        kept = found",
        ("tests/test_group_space.py",),
    ),
    Mutation(
        "blas-pool-left-alone",
        FILTER,
        "        limit_blas_threads(cfg.blas_threads)  # process-wide (.threads)\n",
        "",
        ("tests/test_threads.py",),
    ),
)


def copy_tree(destination: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache", "*.egg-info")
    for name in COPIED:
        source = ROOT / name
        if source.is_dir():
            shutil.copytree(source, destination / name, ignore=ignore)
        elif source.exists():
            shutil.copy2(source, destination / name)


def run_tests(scratch: Path, tests: tuple[str, ...], timeout: float) -> tuple[str, str, float]:
    """(pytest outcome, first failing test, seconds): outcome "passed", "failed", "timeout" or
    "error"."""
    env = dict(os.environ, PYTHONPATH=str(scratch), SAFETY_FILTER_NATIVE="off")
    command = [
        sys.executable,
        "-m",
        "pytest",
        "-x",
        "-q",
        "-p",
        "no:cacheprovider",
        "-p",
        "no:randomly",
        *tests,
    ]
    start = time.monotonic()
    try:
        done = subprocess.run(
            command, cwd=scratch, env=env, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return "timeout", "", time.monotonic() - start
    seconds = time.monotonic() - start
    outcome = {0: "passed", 1: "failed"}.get(done.returncode, "error")
    if outcome == "error":
        tail = (done.stdout + done.stderr).strip().splitlines()[-5:]
        print(f"    pytest exit {done.returncode}: " + " | ".join(tail), file=sys.stderr)
    failing = [
        line[len("FAILED ") :].split(" - ")[0]
        for line in done.stdout.splitlines()
        if line.startswith("FAILED ")
    ]
    first = failing[0].split("/")[-1] if failing else ""
    return outcome, first, seconds


def check_scratch_imports(scratch: Path) -> None:
    """The scratch copy, not the installed package, must be what the tests import."""
    env = dict(os.environ, PYTHONPATH=str(scratch))
    found = subprocess.run(
        [sys.executable, "-c", "import safety_filter; print(safety_filter.__file__)"],
        cwd=scratch,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    if not Path(found).resolve().is_relative_to(scratch.resolve()):
        raise SystemExit(f"the scratch copy is not imported (got {found}); aborting")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", action="append", default=[], help="run this mutation only")
    parser.add_argument("--list", action="store_true", help="list the mutations and exit")
    parser.add_argument("--timeout", type=float, default=300.0, help="per mutation [s]")
    parser.add_argument("--keep", action="store_true", help="keep the scratch directory")
    args = parser.parse_args(argv)
    names = [m.name for m in MUTATIONS]
    if len(set(names)) != len(names):
        raise SystemExit("duplicate mutation names")
    unknown = sorted(set(args.only) - set(names))
    if unknown:
        raise SystemExit(f"unknown mutation(s): {', '.join(unknown)}")
    chosen = [m for m in MUTATIONS if not args.only or m.name in args.only]
    if args.list:
        for m in chosen:
            print(f"{m.name}: {m.path} -> {' '.join(m.tests)}")
        return 0

    scratch = Path(tempfile.mkdtemp(prefix="safety-filter-mutation-"))
    try:
        copy_tree(scratch)
        check_scratch_imports(scratch)
        baseline = tuple(sorted({t for m in chosen for t in m.tests}))
        outcome, _, seconds = run_tests(scratch, baseline, args.timeout * 2)
        print(f"baseline (unmutated): {outcome} in {seconds:.0f} s: {' '.join(baseline)}")
        if outcome != "passed":
            print("the named tests do not pass unmutated: fix that first", file=sys.stderr)
            return 2
        rows = []
        for m in chosen:
            target = scratch / m.path
            original = target.read_text(encoding="utf-8")
            count = original.count(m.search)
            if count != 1:
                result, first, seconds = f"stale (search text found {count} times)", "", 0.0
            else:
                target.write_text(original.replace(m.search, m.replace), encoding="utf-8")
                try:
                    outcome, first, seconds = run_tests(scratch, m.tests, args.timeout)
                finally:
                    target.write_text(original, encoding="utf-8")
                result = {"failed": "killed", "passed": "survived"}.get(outcome, outcome)
            tests = " ".join(Path(t).name for t in m.tests)
            rows.append((m.name, tests, result, first, seconds))
            print(f"  {m.name}: {result} ({seconds:.0f} s)", file=sys.stderr, flush=True)
    finally:
        if args.keep:
            print(f"scratch copy kept in {scratch}")
        else:
            shutil.rmtree(scratch, ignore_errors=True)

    header = ("mutation", "tests run", "result", "first failing test")
    table = [header, *((n, t, r, f) for n, t, r, f, _ in rows)]
    width = [max(len(row[i]) for row in table) for i in range(len(header))]
    print()
    for j, row in enumerate(table):
        print("| " + " | ".join(cell.ljust(w) for cell, w in zip(row, width, strict=True)) + " |")
        if j == 0:
            print("|" + "|".join("-" * (w + 2) for w in width) + "|")
    killed = sum(row[2] == "killed" for row in rows)
    print(f"\n{killed} of {len(rows)} killed")
    return 0 if killed == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
