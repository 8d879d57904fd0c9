"""Cost of the tick's hot path outside the QP, per function (median, p99 over N calls).

    python -m benchmarks.hot_path                       # both robots, 0 and 20 people
    python -m benchmarks.hot_path --robots go1 --people 0 --calls 5000 --native off
    python -m benchmarks.hot_path --baseline /path/to/other/checkout   # both, interleaved

Run from the repository root: the package timed is this checkout's (the first line printed says
which file). The timer pins itself to one core and BLAS to one thread where it can
(``--no-pin``: not). ``--baseline DIR``
also times the ``safety_filter`` package of another checkout (DIR holds it; e.g. ``git archive
main safety_filter | tar -x -C DIR``), imported under another name in the same process, and the
two are timed in alternating rounds, so both columns see the same machine (this benchmark uses
only public functions, so it runs on older code too).

Inputs come from a real closed loop (:mod:`.tick`'s seeded crowd, the robot moving with the
filter's output, the nominal command forward and turning gently), recorded once per case and
implementation and replayed per function on fresh objects in the recorded order, so every call
sees the closed loop's states:

- ``tick_problem``: :func:`safety_filter.validation.tick_problem` on each tick's arguments;
- ``TrackHold.update``: the tick's people and time, with the configured hold time, and with the
  hold off (0 s);
- ``detect_groups``: :func:`safety_filter.groups.detect_groups` on the arrays, people and
  reachable set the filter gave it each tick (``--max-people`` sets K, the people it sees);
- ``propose`` / ``propose_stop`` / ``commit``: the filter's sequence of smoother calls (every
  proposal, including the braking monitor's scaled ones, and the commits) on a fresh
  :class:`~safety_filter.smoothing.CommandSmoother`;
- ``SafetyFilter.step``: the whole tick in the same closed loop (not recording).

With a baseline, the two closed loops' commands are compared too ("same commands": every tick's
output bit for bit).

Baselines in the same run: the timer's own cost (an empty call), and a bare ruckig call on the
recorded inputs: ``ruckig update`` (``Ruckig.update`` alone, its input changed before timing) and
``ruckig set+update+get`` (the three input lists set, update, the two outputs read: the least a
ruckig-based smoother does per proposal).

Garbage collection, per case, over the timed closed loop: the collections by generation, their
total pause, and the change of the collector's generation-0 count per tick (GC-tracked objects
allocated minus freed; objects freed onto CPython's free lists are not subtracted, so about 1 per
tick remains even when nothing survives). Per function, ``kept``: that count across one call with
its return value kept (median).
"""

from __future__ import annotations

import argparse
import atexit
import gc
import importlib
import logging
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from . import machine
from .tick import crowd_tick

NS = time.perf_counter_ns
ORDER = [
    "tick_problem",
    "TrackHold.update",
    "  ... hold off",
    "detect_groups",
    "propose",
    "propose_stop",
    "commit",
    "SafetyFilter.step",
    "(ruckig update)",
    "(ruckig set+update+get)",
    "(timer: empty call)",
]


def implementation(package: str) -> SimpleNamespace:
    """The hot-path names of the importable package ``package``."""

    def load(name: str):
        return importlib.import_module(f"{package}.{name}")

    logging.getLogger(package).setLevel(logging.ERROR)  # every stop logs a warning
    top = importlib.import_module(package)
    return SimpleNamespace(
        name=package,
        file=top.__file__,
        Command=top.Command,
        FilterConfig=top.FilterConfig,
        Person=top.Person,
        RobotState=top.RobotState,
        SafetyFilter=top.SafetyFilter,
        filter_module=load("filter"),
        CommandSmoother=load("smoothing").CommandSmoother,
        Proposal=load("smoothing").Proposal,
        TrackHold=load("tracks").TrackHold,
        detect_groups=load("groups").detect_groups,
        tick_problem=load("validation").tick_problem,
    )


def baseline_package(root: Path) -> str:
    """``root``/safety_filter copied to a temporary directory as ``safety_filter_baseline``."""
    source = root / "safety_filter"
    if not (source / "__init__.py").is_file():
        raise SystemExit(f"--baseline {root}: no safety_filter package there")
    where = Path(tempfile.mkdtemp(prefix="hot_path_baseline_"))
    atexit.register(shutil.rmtree, where, True)
    shutil.copytree(
        source, where / "safety_filter_baseline", ignore=shutil.ignore_patterns("*.pyc")
    )
    sys.path.insert(0, str(where))
    return "safety_filter_baseline"


# --- the closed loop -----------------------------------------------------------------------
def closed_loop(
    impl,
    filt,
    people: int,
    ticks: int,
    on_tick: Callable | None = None,
    pace: Callable[[], None] | None = None,
):
    """The loop of :class:`.tick.CrowdLoop` (with ``impl``'s types); yields (tick, elapsed ns of
    step, command tuple). ``pace`` is called right before each step (a :class:`.machine.Pacer`:
    the ticks of a control loop)."""
    dt = filt.config.dt
    pose = np.zeros(3)
    command = impl.Command.zero()
    for tick in range(ticks):
        nominal, state, crowd_now = crowd_tick(people, tick, dt, pose, command, impl)
        if pace is not None:
            pace()
        begin = NS()
        result = filt.step(nominal, state, crowd_now, t=tick * dt)
        elapsed = NS() - begin
        command = result.command
        del result
        if on_tick is not None:
            on_tick(tick)
        pose += dt * np.array([*state.velocity, command.wz])
        yield tick, elapsed, command.as_tuple()


def record(impl, config, people: int, ticks: int) -> dict[str, Any]:
    """Every call the filter makes to the hot-path functions over ``ticks`` closed-loop ticks."""
    filt = impl.SafetyFilter(config)
    tick_args: list[tuple] = []
    track_args: list[tuple] = []
    group_args: list[tuple] = []
    ops: list[tuple] = []
    made: dict[int, int] = {}  # id(proposal) -> its index among the proposals
    proposals: list = []  # kept alive: ids stay unique
    smoother, tick_problem = filt.smoother, impl.tick_problem

    def recording_tick_problem(*args):
        tick_args.append(args)
        return tick_problem(*args)

    update = filt.tracks.update

    def recording_update(people_, t, near=(0.0, 0.0), limit=None):
        track_args.append((list(people_), t, near, limit))
        return update(people_, t, near, limit)

    detect_groups = impl.filter_module.detect_groups

    def recording_detect_groups(z, w, heading, person, rules, among=None):
        people_ = [person(k) for k in range(len(z))]
        copy = None if among is None else among.copy()
        group_args.append((z.copy(), w.copy(), heading.copy(), people_, rules, copy))
        return detect_groups(z, w, heading, person, rules, among)

    def made_here(proposal):
        made[id(proposal)] = len(proposals)
        proposals.append(proposal)
        return proposal

    reset, propose, propose_stop, commit = (
        smoother.reset,
        smoother.propose,
        smoother.propose_stop,
        smoother.commit,
    )

    def recording_reset(velocity=None):
        ops.append(("reset", None if velocity is None else np.array(velocity, float)))
        return reset(velocity)

    def recording_propose(target):
        ops.append(("propose", np.array(target, float)))
        return made_here(propose(target))

    def recording_stop():
        ops.append(("stop", None))
        return made_here(propose_stop())

    def recording_commit(proposal):
        if id(proposal) in made:
            ops.append(("commit", made[id(proposal)]))
        else:  # made outside the smoother (the filter's plain-arithmetic stop)
            ops.append(("commit arrays", (proposal.velocity.copy(), proposal.acceleration.copy())))
        return commit(proposal)

    smoother.reset, smoother.propose = recording_reset, recording_propose
    smoother.propose_stop, smoother.commit = recording_stop, recording_commit
    filt.tracks.update = recording_update
    impl.filter_module.tick_problem = recording_tick_problem
    impl.filter_module.detect_groups = recording_detect_groups
    try:
        commands = [command for _, _, command in closed_loop(impl, filt, people, ticks)]
    finally:
        impl.filter_module.tick_problem = tick_problem
        impl.filter_module.detect_groups = detect_groups
    return {
        "tick_args": tick_args,
        "track_args": track_args,
        "group_args": group_args,
        "ops": ops,
        "commands": commands,
    }


# --- timing --------------------------------------------------------------------------------
class Timings:
    """Per-call ns and kept tracked objects, per function name."""

    def __init__(self) -> None:
        self.ns: dict[str, list[int]] = {}
        self.kept: dict[str, list[int]] = {}

    def add(self, name: str, ns: int, kept: int | None = None) -> None:
        self.ns.setdefault(name, []).append(ns)
        if kept is not None:
            self.kept.setdefault(name, []).append(kept)


def replay(impl, rec: dict[str, Any], config, calls: int, timings: Timings) -> None:
    """Each function on the recorded inputs, passes over the recording until ``calls`` calls."""
    count = gc.get_count
    keep: list = []  # return values, kept (the "kept" column counts what a call leaves behind)

    def timed(name: str, function: Callable, *args) -> Any:
        before = count()[0]
        begin = NS()
        value = function(*args)
        elapsed = NS() - begin
        keep.append(value)
        timings.add(name, elapsed, count()[0] - before)
        return value

    def empty() -> None:
        return None

    gc.disable()  # no collection resets the count under a call
    try:
        done = 0
        while done < calls:
            for args in rec["tick_args"]:
                timed("tick_problem", impl.tick_problem, *args)
                timed("(timer: empty call)", empty)
                done += 1
            keep.clear()
        for name, hold in (("TrackHold.update", float(config.track_hold)), ("  ... hold off", 0.0)):
            done = 0
            while done < calls:
                tracks = impl.TrackHold(hold)
                for people, t, near, limit in rec["track_args"]:
                    timed(name, tracks.update, people, t, near, limit)
                    done += 1
                keep.clear()
        done = 0
        while rec["group_args"] and done < calls:
            for z, w, heading, people, rules, among in rec["group_args"]:
                lookup = people.__getitem__
                timed("detect_groups", impl.detect_groups, z, w, heading, lookup, rules, among)
                done += 1
            keep.clear()
        done = 0
        bare = _BareRuckig(config.profile, config.dt)
        while done < calls:
            smoother = impl.CommandSmoother(config.profile, config.dt)
            proposal_type = impl.Proposal
            proposals: list = []
            for kind, value in rec["ops"]:
                if kind == "reset":
                    smoother.reset(value)
                elif kind == "propose":
                    before = np.array(smoother.velocity, float)
                    proposals.append(timed("propose", smoother.propose, value))
                    bare.time(timings, before, np.array(smoother.acceleration, float), value)
                    done += 1
                elif kind == "stop":
                    proposals.append(timed("propose_stop", smoother.propose_stop))
                    done += 1
                elif kind == "commit":
                    timed("commit", smoother.commit, proposals[value])
                else:
                    smoother.commit(proposal_type(value[0].copy(), value[1].copy(), ok=False))
            keep.clear()
    finally:
        gc.enable()
        gc.collect()


class _BareRuckig:
    """ruckig's velocity interface alone, set up like the smoother's normal mode."""

    def __init__(self, profile, dt: float) -> None:
        from ruckig import (
            ControlInterface,
            InputParameter,
            OutputParameter,
            Ruckig,
            Synchronization,
        )

        nu = profile.nu
        self.otg, self.out = Ruckig(nu, dt), OutputParameter(nu)
        inp = InputParameter(nu)
        inp.control_interface = ControlInterface.Velocity
        inp.current_position = [0.0] * nu
        inp.max_acceleration = list(profile.max_acceleration)
        inp.max_jerk = list(profile.max_jerk)
        inp.target_acceleration = [0.0] * nu
        inp.synchronization = Synchronization.No
        self.inp = inp
        self.lower = np.asarray(profile.min_velocity, float)
        self.upper = np.asarray(profile.max_velocity, float)
        self.limit = np.asarray(profile.max_acceleration, float)

    def time(self, timings: Timings, velocity, acceleration, target) -> None:
        inp, otg, out = self.inp, self.otg, self.out
        v = velocity.tolist()
        a = np.clip(acceleration, -self.limit, self.limit).tolist()
        t = np.clip(target, self.lower, self.upper).tolist()
        inp.current_velocity, inp.current_acceleration, inp.target_velocity = v, a, t
        begin = NS()
        otg.update(inp, out)
        timings.add("(ruckig update)", NS() - begin)
        begin = NS()
        inp.current_velocity = v
        inp.current_acceleration = a
        inp.target_velocity = t
        otg.update(inp, out)
        out.new_velocity  # noqa: B018 (read: what a smoother pays)
        out.new_acceleration  # noqa: B018
        timings.add("(ruckig set+update+get)", NS() - begin)


def timed_loop(impl, config, people: int, ticks: int, warmup: int, timings: Timings, gc_stats):
    """The closed loop, step timed, with the collector watched (added to ``gc_stats``)."""
    filt = impl.SafetyFilter(config)
    started = [0.0]
    collected = [False]
    counting = [False]
    last = [0]

    def callback(phase: str, info: dict) -> None:
        if phase == "start":
            started[0] = time.perf_counter()
        elif counting[0]:
            gc_stats["collections"][info["generation"]] += 1
            gc_stats["pause"] += time.perf_counter() - started[0]
            collected[0] = True

    def after_tick(tick: int) -> None:
        now = gc.get_count()[0]
        if counting[0] and not collected[0]:
            gc_stats["net"].append(now - last[0])
        last[0] = now
        collected[0] = False
        counting[0] = tick + 1 >= warmup

    gc.collect()
    gc.callbacks.append(callback)
    try:
        for tick, elapsed, _ in closed_loop(impl, filt, people, warmup + ticks, after_tick):
            if tick >= warmup:
                timings.add("SafetyFilter.step", elapsed)
    finally:
        gc.callbacks.remove(callback)


# --- report --------------------------------------------------------------------------------
def _cells(ns: list[int] | None, kept: list[int] | None) -> str:
    if not ns:
        return f"{'':>7} {'':>9} {'':>9} {'':>5}"
    us = np.asarray(ns) / 1e3
    kept_text = f"{np.median(kept):>5.0f}" if kept else f"{'':>5}"
    return f"{len(us):>7} {np.median(us):>9.2f} {np.percentile(us, 99):>9.2f} {kept_text}"


def run_case(impls, robot: str, people: int, args) -> None:
    results = []
    for impl in impls:
        settings = {} if args.max_people is None else {"max_people": args.max_people}
        config = impl.FilterConfig(robot=robot, native=args.native, **settings)
        rec = record(impl, config, people, args.warmup + max(200, min(args.ticks, 2000)))
        results.append(
            (impl, config, rec, Timings(), {"collections": [0, 0, 0], "pause": 0.0, "net": []})
        )
    rounds = max(1, args.rounds)
    for _ in range(rounds):  # alternate the implementations: both see the same machine
        for impl, config, rec, timings, gc_stats in results:
            replay(impl, rec, config, max(1, args.calls // rounds), timings)
            timed_loop(
                impl, config, people, max(1, args.ticks // rounds), args.warmup, timings, gc_stats
            )
    config = results[0][1]
    print(
        f"\n{robot}, {people} people (track_hold {float(config.track_hold):g} s, dt "
        f"{config.dt:g} s, native {args.native}, {rounds} alternating rounds)"
    )
    head = f"{'calls':>7} {'median_us':>9} {'p99_us':>9} {'kept':>5}"
    titles = "  ".join(f"{impl.name:<33}" for impl, *_ in results)
    print(f"  {'':<26} {titles}")
    ratio = "  median ratio" if len(results) == 2 else ""
    print(f"  {'function':<26} " + "  ".join(head for _ in results) + ratio)
    for name in ORDER:
        cells = [_cells(t.ns.get(name), t.kept.get(name)) for _, _, _, t, _ in results]
        if not any(t.ns.get(name) for _, _, _, t, _ in results):
            continue
        line = f"  {name:<26} " + "  ".join(cells)
        if len(results) == 2 and all(t.ns.get(name) for _, _, _, t, _ in results):
            a, b = (np.median(t.ns[name]) for _, _, _, t, _ in results)
            line += f"  {b / a:>11.2f}x"
        print(line)
    for impl, _, _, _, gc_stats in results:
        net = np.asarray(gc_stats["net"] or [0])
        generations = "/".join(str(c) for c in gc_stats["collections"])
        print(
            f"  gc {impl.name}: collections gen0/1/2 {generations} in {args.ticks} ticks, "
            f"pause {gc_stats['pause'] * 1e3:.2f} ms; gen-0 count per tick median "
            f"{np.median(net):.0f}, mean {net.mean():.2f}, max {net.max():.0f}"
        )
    if len(results) == 2:
        same = results[0][2]["commands"] == results[1][2]["commands"]
        print(f"  same commands in the recorded closed loop: {'yes' if same else 'NO'}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["scout_mini", "go1"])
    parser.add_argument("--people", nargs="+", type=int, default=[0, 20])
    parser.add_argument("--calls", type=int, default=6000, help="calls per function")
    parser.add_argument("--ticks", type=int, default=2000, help="closed-loop ticks timed")
    parser.add_argument("--warmup", type=int, default=100)
    parser.add_argument("--rounds", type=int, default=4, help="alternating rounds (baseline)")
    parser.add_argument("--native", default="auto", choices=["auto", "off", "require"])
    parser.add_argument("--max-people", type=int, help="the filter's K (default: its own)")
    parser.add_argument("--baseline", type=Path, help="a checkout whose safety_filter to compare")
    parser.add_argument("--no-pin", action="store_true", help="leave the CPU affinity alone")
    args = parser.parse_args(argv)
    impls = [implementation("safety_filter")]
    if args.baseline is not None:
        impls.append(implementation(baseline_package(args.baseline.resolve())))
    else:
        args.rounds = 1
    with machine.pinned_unless(args.no_pin) as pinned:
        for impl in impls:
            print(f"# {impl.name}: {impl.file}")
        print(f"# Python {sys.version.split()[0]}, numpy {np.__version__}, {pinned}")
        print("# per call: perf_counter_ns around the call (the empty call is the timer's cost);")
        print("# kept: GC-tracked objects a call leaves behind (median, its return value kept)")
        for robot in args.robots:
            for people in args.people:
                run_case(impls, robot, people, args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
