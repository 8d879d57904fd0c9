"""What a tick recorded, and the diagnostics a caller reads from it (built on first access).

:class:`TickRecord` is filled along the tick with what it computed anyway (no recomputation);
:func:`diagnostics` turns it into the documented :class:`Diagnostics` dictionary: everything in
it comes from the per-tick model's outputs (:mod:`.model`), the QP and the solver's result.
"""

from __future__ import annotations

import time
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from typing import TypedDict

import numpy as np
from numpy.typing import NDArray

from .constraints import FILLER
from .groups import Group
from .model import NowColumn
from .proxemics.zones import ZONE_NAMES, zone_index
from .qp import TickData
from .qp_problem import QPProblem
from .solvers import SolveResult
from .types import Person

_perf_counter = time.perf_counter

#: The stages of a tick, in order (:attr:`Diagnostics.stages`).
STAGES = ("validate", "people", "groups", "model", "build", "solve", "shape", "monitor")


class PersonDiagnostics(TypedDict):
    """One considered person: id; distance, d_safety, required (the engaged person's stop
    target when larger), margin [m]; zone (name); speed_cap (the field at the robot) [m/s];
    closing_speed [m/s]; braking_bound (largest approach speed allowed now) [m/s]; engaged;
    holding (the robot holds at this engaged person's reached stop target, :mod:`.arrival`)."""

    id: Hashable
    distance: float
    d_safety: float
    required: float
    margin: float
    zone: str
    speed_cap: float
    closing_speed: float
    braking_bound: float
    engaged: bool
    holding: bool


class Diagnostics(TypedDict):
    """A tick's diagnostics (times in [s]).

    solver, solver_status, iterations: the backend and its outcome ("" and 0 without a QP);
    build_time (from the tick's start to the built QP), solve_time, tick_time; stages: the time
    of each stage of :data:`STAGES` that ran; fallback: what replaced the QP's command ("" if
    nothing); acceleration_cut: the shaping cut the acceleration (a jerk step) to avoid a
    reversal through zero or an overshoot of the velocity range; backing_off: the equilibrium
    rule backs off from the engaged person, the one case in which vx may oppose the nominal
    (bounded by its back_off_speed, :mod:`.arrival`); facing: the facing rule set the command
    tracked, the robot at an engaged group's boundary turns to (or keeps) face its o-space
    centre (:mod:`.facing`); active_constraints: rows at
    their bound per part; max_slack; people: the considered people; ignored_people: ids beyond
    their public zone or beyond K; held_people: ids missing from this tick's input, held from
    their last sighting (:mod:`.tracks`); groups: the groups the robot keeps out of (kind,
    members, centre [m], radius [m], velocity [m/s]; :mod:`.groups`).
    """

    solver: str
    solver_status: str
    iterations: int
    build_time: float
    solve_time: float
    tick_time: float
    stages: dict[str, float]
    fallback: str
    acceleration_cut: bool
    backing_off: bool
    facing: bool
    active_constraints: dict[str, int]
    max_slack: float
    people: list[PersonDiagnostics]
    ignored_people: list[Hashable]
    held_people: list[Hashable]
    groups: list[dict]


class StageClock:
    """The time spent in each stage of a tick [s] (perf_counter: a measurement reported, never a
    decision). The tick only notes when each stage ended; :meth:`times` adds them up when read."""

    __slots__ = ("_ends", "start")

    def __init__(self, start: float) -> None:
        self.start = start  # perf_counter at the tick's start [s]
        self._ends: list[tuple[str, float]] = []

    def mark(self, stage: str) -> float:
        """End the current stage, named ``stage``; returns the time now."""
        now = _perf_counter()
        self._ends.append((stage, now))
        return now

    def times(self) -> dict[str, float]:
        """Stage name -> time spent in it [s] (a stage marked twice: the sum), in order."""
        times: dict[str, float] = {}
        last = self.start
        for stage, now in self._ends:
            times[stage] = times.get(stage, 0.0) + (now - last)
            last = now
        return times


@dataclass(slots=True)
class TickRecord:
    """What one tick computed (see :func:`diagnostics`); every default immutable (one is made
    per tick: nothing to build for the fields the tick does not reach)."""

    solver: str
    people: Sequence[Person] = ()
    held: Sequence[Hashable] = ()
    data: TickData | None = None
    holding: frozenset[Hashable] = frozenset()
    problem: QPProblem | None = None
    slices: dict[str, slice] | None = None
    result: SolveResult | None = None
    x: NDArray[np.float64] | None = None
    fallback: str = ""
    acceleration_cut: bool = False
    backing_off: bool = False
    facing: bool = False
    build_time: float = 0.0
    solve_time: float = 0.0
    tick_time: float = 0.0
    clock: StageClock | None = None  # None: the tick ended before its stages were kept
    groups: Sequence[Group] = ()


def diagnostics(record: TickRecord) -> Diagnostics:
    """The documented diagnostics of a tick."""
    out = Diagnostics(
        solver=record.solver,
        solver_status="",
        iterations=0,
        build_time=record.build_time,
        solve_time=record.solve_time,
        tick_time=record.tick_time,
        stages={} if record.clock is None else record.clock.times(),
        fallback=record.fallback,
        acceleration_cut=record.acceleration_cut,
        backing_off=record.backing_off,
        facing=record.facing,
        active_constraints={},
        max_slack=0.0,
        people=[],
        ignored_people=[],
        held_people=list(record.held),
        groups=[
            {
                "kind": g.kind,
                "members": list(g.members),
                "centre": list(g.centre),
                "radius": g.radius,
                "velocity": list(g.velocity),
            }
            for g in record.groups
        ],
    )
    if record.result is not None:
        out["solver_status"] = record.result.status.value
        out["iterations"] = record.result.iterations
    problem, x = record.problem, record.x
    if problem is not None and x is not None and record.slices is not None:
        residual = problem.G @ x - problem.h
        real = problem.h < FILLER
        for name, rows in record.slices.items():
            count = int(np.sum((residual[rows] > -1e-7) & real[rows]))
            if count:
                out["active_constraints"][name] = count
        n_commands = 0 if record.data is None else record.data.linearization.size
        out["max_slack"] = float(np.max(x[n_commands:], initial=0.0))
    data = record.data
    chosen = () if data is None else data.chosen
    considered = (
        set()
        if data is None
        else {index for slot, index in enumerate(chosen) if data.model.considered[slot]}
    )
    out["ignored_people"] = [p.id for i, p in enumerate(record.people) if i not in considered]
    if data is None:
        return out
    now = data.model.now
    zones = zone_index(now[NowColumn.DISTANCE], now[NowColumn.D_SAFETY], phi=data.params.phi)
    for slot, index in enumerate(chosen):
        if not data.model.considered[slot]:
            continue
        pid = record.people[index].id
        out["people"].append(
            PersonDiagnostics(
                id=pid,
                distance=float(now[NowColumn.DISTANCE, slot]),
                d_safety=float(now[NowColumn.D_SAFETY, slot]),
                required=float(now[NowColumn.REQUIRED, slot]),
                margin=float(now[NowColumn.MARGIN, slot]),
                zone=ZONE_NAMES[int(zones[slot])],
                speed_cap=float(now[NowColumn.SPEED_CAP, slot]),
                closing_speed=float(now[NowColumn.CLOSING, slot]),
                braking_bound=float(data.model.braking_bound[slot]),
                engaged=bool(data.model.engaged[slot]),
                holding=pid in record.holding,
            )
        )
    return out


__all__ = ["STAGES", "Diagnostics", "PersonDiagnostics", "StageClock", "TickRecord", "diagnostics"]
