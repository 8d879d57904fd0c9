"""The safety filter: nominal command in, the closest safe command out, one QP per control tick.

One tick (:meth:`SafetyFilter.step`):

1. validate the inputs cheaply (:mod:`.validation`; bad input -> "invalid_input": an emergency
   stop and the reason); people predicted to the tick time by the declared perception latency;
2. people -> fixed-size arrays (nearest K inside their public zone), the kinematic model
   linearised around the previous plan shifted by one step (or the nominal command);
3. assemble the QP (:mod:`.qp`) and solve it with the configured backend;
4. failed, infeasible, late (over the wall-clock ``time_limit``, reason "late: ...") or a hard
   row violated -> jerk-limited emergency stop ("stop");
5. shape the command with ruckig (acceleration and jerk limits); an independent monitor checks
   the shaped command against the exact braking bound from the current margins to every
   person's safety requirement (the engaged person's stop target is the plan's, see
   :mod:`.arrival`); when it fails, the translational target is scaled down until the shaped
   command passes (normal braking), else the emergency stop is sent ("stop").

With nobody inside a public zone no QP is solved and the output is the nominal command shaped by
ruckig, status "free" ("constrained" when clamping to the velocity limits changed it).

The contract: :meth:`SafetyFilter.step` never raises (a fault inside the tick is a flagged stop,
and if even the stop fails, a clipped-arithmetic deceleration); the output never leaves the
profile's velocity range; an emergency stop only slows down on every axis; vx never crosses zero
against the nominal's direction (``FilterConfig.allow_reverse`` lifts this).
"""

from __future__ import annotations

import enum
import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import cast

import numpy as np
from numpy.typing import NDArray

from .arrival import ArrivalHold
from .config import FilterConfig, RobotProfile
from .constraints import Layout, TickData
from .constraints.base import translational_speed
from .constraints.braking import BrakingMonitor
from .prediction import Prediction
from .proxemics.params import ProxemicParams
from .proxemics.zones import ZONE_NAMES, zone_index
from .qp import QPBuilder, prepare_tick
from .qp_problem import QPProblem
from .smoothing import CommandSmoother, Proposal
from .solvers import SolveResult, SolveStatus, make_backend
from .tracks import TrackHold, moved
from .types import Command, Person, RobotState
from .validation import tick_problem

logger = logging.getLogger(__name__)

#: Largest violation of a hard row [same units as the row] accepted from a backend.
HARD_ROW_TOLERANCE = 1e-6
#: A shaped command may exceed the braking bound by this much [m/s] (floating point).
MONITOR_TOLERANCE = 1e-9
#: A measured velocity beyond the limits by more than this [m/s, rad/s] on the first tick (after
#: construction or reset) is a flagged stop; within it (odometry noise) it is only clipped.
MEASURED_TOLERANCE = 0.05
#: Bisection steps when scaling the translational target down to pass the monitor.
SCALE_STEPS = 6


class FilterStatus(str, enum.Enum):
    """What the filter did this tick."""

    FREE = "free"  # the nominal command passed (only shaped)
    CONSTRAINED = "constrained"  # the QP (or the braking monitor) changed it
    STOP = "stop"  # emergency stop: solver failure, late, infeasible, monitor
    INVALID_INPUT = "invalid_input"  # emergency stop because the input was bad

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class FilterResult:
    """Outcome of one tick.

    Attributes:
        command: the safe command to send (body frame).
        status: :class:`FilterStatus` (compares equal to its string value).
        reason: why the filter stopped ("" unless status is stop / invalid_input).
        diagnostics: dict, built on first access: "people" (per considered person: id,
            distance [m], d_safety [m], required [m], margin [m], zone, speed_cap [m/s],
            closing_speed [m/s], braking_bound [m/s], engaged, holding: the robot holds at
            this engaged person's reached stop target, :mod:`.arrival`), "ignored_people" (beyond
            their public zone or beyond K), "held_people" (ids missing from this
            tick's input, held from their last sighting, :mod:`.tracks`),
            "active_constraints" (rows at their bound per part), "max_slack", "solver",
            "solver_status", "iterations", "build_time" [s], "solve_time" [s],
            "tick_time" [s], "fallback" (what replaced the QP's command, "" if nothing),
            "acceleration_cut" (the shaping cut the acceleration, a jerk step, to avoid a
            reversal through zero or an overshoot of the velocity range).
    """

    command: Command
    status: FilterStatus
    reason: str = ""
    _record: dict = field(default_factory=dict, repr=False, compare=False)

    @cached_property
    def diagnostics(self) -> dict:
        """The tick's diagnostics (see the class docstring)."""
        return _diagnostics(self._record)


class SafetyFilter:
    """Proxemic safety filter for one robot. Not thread-safe: one filter per control loop."""

    def __init__(self, config: FilterConfig | None = None) -> None:
        self.config = config if config is not None else FilterConfig()
        cfg = self.config
        self.profile: RobotProfile = cfg.profile
        # FilterConfig has filled in these defaults (its fields also take the inputs' types).
        self.params = cast(ProxemicParams, cfg.proxemics)
        self.blocks = cast("tuple[int, ...]", cfg.blocks)
        self.prediction = Prediction(
            self.profile, self.params, self.blocks, cfg.dt, cfg.max_people, cfg.native
        )
        self.builder = QPBuilder(self.profile, cfg.weights, self.blocks, cfg.max_people)
        self.backend = make_backend(cfg.solver, time_limit=cfg.time_limit)
        self._latency = cfg.perception_latency
        self.smoother = CommandSmoother(self.profile, cfg.dt)
        self.monitor = BrakingMonitor(self.profile, cfg.max_people, cfg.native)
        self.tracks = TrackHold(cast(float, cfg.track_hold))
        self.arrival = ArrivalHold()
        self.stop_model = None
        if cfg.personalization is not None:
            from .proxemics.personalization import RubberSheet

            self.stop_model = RubberSheet.load(cfg.personalization)
        self._lower = np.asarray(self.profile.min_velocity)
        self._upper = np.asarray(self.profile.max_velocity)
        self._boxes = _command_boxes(self._lower, self._upper, self.config.allow_reverse)
        self._shift = _shifted_blocks(self.builder.layout)
        self._translational = list(self.profile.translational_axes)
        self._hard_rows = _hard_prefix(self.builder.hard_rows)
        self.reset()

    # --- public -------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the previous plan, time and executed command (the next valid tick's measured
        velocity becomes the executed command the smoothing starts from)."""
        self.smoother.reset()
        self.tracks.reset()
        self.arrival.reset()
        self.last_problem: QPProblem | None = None
        self.last_solution: NDArray[np.float64] | None = None
        self._last_t: float | None = None
        self._started = False

    def stop(self, reason: str) -> FilterResult:
        """The next step of the emergency stop without a tick (e.g. a source went stale),
        status "stop" with ``reason``; never raises."""
        return self._emergency(FilterStatus.STOP, reason, time.perf_counter(), {})

    def step(
        self,
        nominal: Command,
        robot: RobotState,
        people: Sequence[Person] = (),
        t: float | None = None,
    ) -> FilterResult:
        """The safe command for this tick.

        Args:
            nominal: the planner's command, body frame [m/s, m/s, rad/s].
            robot: measured state, world frame.
            people: tracked people, world frame (ids unique), measured
                ``FilterConfig.perception_latency`` before ``t``.
            t: time of the measurement [s], strictly increasing between calls. None: not
                checked, and the track hold is off; once a tick had a time, None is invalid
                input (until :meth:`reset`).
        Never raises: bad input (:mod:`.validation`) gives status "invalid_input" and an
        emergency stop; any fault inside the tick gives a "stop" with the reason.
        """
        start = time.perf_counter()
        try:
            problem = tick_problem(nominal, robot, people, t, self._last_t, self.profile)
            if problem:
                return self._emergency(FilterStatus.INVALID_INPUT, problem, start, {})
            if t is not None:
                self._last_t = float(t)
            if self._latency > 0.0:
                people = [_predicted(person, self._latency) for person in people]
            people, held = self.tracks.update(
                people, self._last_t, robot.position, self.config.max_people
            )
            return self._tick(nominal, robot, people, start, held)
        except Exception as err:
            # A fault inside the tick (backend, numerics, a warning made an error, a bug).
            logger.exception("safety filter tick failed")
            return self._emergency(FilterStatus.STOP, f"internal error: {err!r}", start, {})

    # --- the tick -------------------------------------------------------------------------------
    def _tick(
        self, nominal: Command, robot: RobotState, people, start: float, held: list
    ) -> FilterResult:
        profile, nu = self.profile, self.profile.nu
        u_nom = self._axes(nominal.as_tuple())
        body = robot.body_velocity()
        measured = self._axes((body[0], body[1], robot.yaw_rate))
        if not self._started:  # first tick after construction or reset(): start from the robot
            self._started = True
            beyond = self.smoother.reset(measured)
            if beyond > MEASURED_TOLERANCE:
                reason = (
                    f"measured velocity {beyond:.2f} beyond the robot's limits: braking from "
                    "the limits"
                )
                return self._emergency(FilterStatus.STOP, reason, start, {})
        state = np.array([robot.position[0], robot.position[1], robot.yaw])
        record: dict = {
            "profile": profile,
            "people_in": people,
            "held": held,
            "solver": self.backend.name,
        }
        low, high = self._command_box(u_nom)
        target = np.minimum(np.maximum(u_nom, low), high)

        data, chosen = prepare_tick(
            prediction=self.prediction,
            profile=profile,
            blocks=self.blocks,
            dt=self.config.dt,
            params=self.params,
            people_slots=self.config.max_people,
            state=state,
            command=self.smoother.velocity,
            accel=self.smoother.acceleration,
            measured=measured,
            nominal=u_nom,
            linearization=self._linearization(target),
            people=people,
            stop_model=self.stop_model,
            holding=self.arrival.held,
        )
        record.update(data=data, chosen=chosen, holding=set(self.arrival.held))
        self.arrival.update(
            [] if data is None else _engaged_margins(data, people, chosen),
            translational_speed(self.smoother.velocity, profile),
        )
        if data is None:
            self.last_problem, self.last_solution = None, None
            record.update(build_time=time.perf_counter() - start, solve_time=0.0)
            status = FilterStatus.FREE if (target == u_nom).all() else FilterStatus.CONSTRAINED
            return self._shape(target, status, data, measured, start, record)

        problem = self.builder.build(data, (low, high))
        problem.meta.update(robot=profile.name, nu=nu, people=len(chosen))
        self.last_problem = problem
        record.update(
            problem=problem, slices=self.builder.slices, n_commands=self.builder.layout.n_commands
        )
        built = time.perf_counter()
        unusable = _non_finite(problem)
        if unusable:
            self.last_solution = None
            record.update(build_time=built - start, solve_time=0.0)
            return self._emergency(
                FilterStatus.STOP, f"QP data not finite: {unusable}", start, record
            )
        result = self._solve(problem)
        record.update(build_time=built - start, solve_time=result.solve_time, result=result)
        failure = self._failure(problem, result)
        if failure:
            self.last_solution = None
            return self._emergency(FilterStatus.STOP, failure, start, record)
        x = cast("NDArray[np.float64]", result.x)  # no failure: solved
        record["x"] = x
        self.last_solution = x
        u0 = np.minimum(np.maximum(x[:nu], low), high)  # the solver's tolerance, not beyond
        free = np.abs(u0 - u_nom).max() <= 1e-6
        if free:
            u0 = u_nom
        status = FilterStatus.FREE if free else FilterStatus.CONSTRAINED
        return self._shape(u0, status, data, measured, start, record)

    def _solve(self, problem: QPProblem) -> SolveResult:
        if not self.backend.is_setup:
            self.backend.setup(problem)
        return self.backend.solve(problem, warm_start=self.last_solution)

    def _command_box(self, u_nom: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        """Per-axis (low, high) bounds of this tick's command: the velocity limits and, unless
        ``allow_reverse``, the nominal's direction of travel: vx in [0, max] unless the nominal
        reverses (then [min, 0]). Sideways and yaw are left free: a side-step or a turn away
        is an evasive move, not a drive into what forward-facing sensors cannot see."""
        return self._boxes[bool(u_nom[0] < 0.0)]

    def _failure(self, problem: QPProblem, result: SolveResult) -> str:
        if result.status is SolveStatus.TIME_LIMIT:
            return (
                f"late: solver {result.solver} took {result.solve_time * 1e3:.1f} ms, over the "
                f"{cast(float, self.config.time_limit) * 1e3:g} ms time_limit"
            )
        if result.status is not SolveStatus.SOLVED or result.x is None:
            return f"solver {result.solver}: {result.status.value} ({result.raw_status})"
        x = result.x
        rows = self._hard_rows if problem.hard_rows is self.builder.hard_rows else problem.hard_rows
        residual = problem.G[rows] @ x
        residual -= problem.h[rows]
        # np.max propagates NaN (Python's max may drop it)
        violation = float(
            np.max((residual.max(initial=0.0), (problem.lb - x).max(), (x - problem.ub).max()))
        )
        if not violation <= HARD_ROW_TOLERANCE:  # NaN fails too
            return f"solver {result.solver}: hard constraint violated by {violation:.2e}"
        return ""

    def _linearization(self, target: NDArray[np.float64]) -> NDArray[np.float64]:
        """The previous plan shifted by one step (re-blocked), or the nominal command held."""
        count, nu = len(self.blocks), self.profile.nu
        if self.last_solution is None:
            return np.tile(target, (count, 1))
        return self.last_solution[: count * nu].reshape(count, nu)[self._shift]

    def _shape(
        self,
        target,
        status: FilterStatus,
        data: TickData | None,
        measured,
        start: float,
        record: dict,
    ) -> FilterResult:
        """Smooth ``target``, check it with the braking monitor, scale down or stop if needed."""
        proposal: Proposal | None  # None: no scaled command passes
        proposal = self.smoother.propose(target)
        if data is not None:
            self.monitor.load(data)
            if not self._passes(proposal, measured):
                proposal, scale = self._scaled(target, measured)
                if proposal is None:
                    reason = "braking monitor: no shaped command keeps the stopping distance"
                    return self._emergency(FilterStatus.STOP, reason, start, record)
                record["fallback"] = f"translational target scaled by {scale:.3f} (braking monitor)"
                status = FilterStatus.CONSTRAINED
        self.smoother.commit(proposal)
        record["acceleration_cut"] = proposal.cut
        record["tick_time"] = time.perf_counter() - start
        return FilterResult(self._command(proposal.velocity), status, "", record)

    def _passes(self, proposal: Proposal, measured) -> bool:
        """The loaded tick's braking monitor accepts ``proposal``."""
        excess = self.monitor.excess(proposal.velocity, proposal.acceleration, measured)
        return bool(excess.max() <= MONITOR_TOLERANCE)

    def _scaled(self, target, measured) -> tuple[Proposal | None, float]:
        """The largest scale of the translational target whose shaped command passes."""

        def shaped(scale: float) -> Proposal:
            scaled = target.copy()
            scaled[self._translational] *= scale
            return self.smoother.propose(scaled)

        best = shaped(0.0)
        if not self._passes(best, measured):
            return None, 0.0
        low, high, found = 0.0, 1.0, 0.0
        for _ in range(SCALE_STEPS):
            mid = (low + high) / 2
            candidate = shaped(mid)
            if self._passes(candidate, measured):
                low, best, found = mid, candidate, mid
            else:
                high = mid
        return best, found

    def _emergency(
        self, status: FilterStatus, reason: str, start: float, record: dict
    ) -> FilterResult:
        """The next step of the emergency stop; never raises (the smoother falls back to
        clipped arithmetic when ruckig fails; if even that fails, the stop is a plain
        deceleration here)."""
        try:
            proposal = self.smoother.propose_stop()
        except Exception:
            logger.exception("emergency stop shaping failed; plain deceleration")
            proposal = _plain_stop(self.smoother, self.profile, self.config.dt)
        self.smoother.commit(proposal)
        self.last_solution = None
        record["fallback"] = "emergency stop"
        record["tick_time"] = time.perf_counter() - start
        logger.warning("safety filter stop: %s", reason)
        return FilterResult(self._command(proposal.velocity), status, reason, record)

    def _axes(self, values: tuple[float, float, float]) -> NDArray[np.float64]:
        vx, vy, wz = values
        return np.array([vx, wz]) if self.profile.nu == 2 else np.array([vx, vy, wz])

    def _command(self, velocity: NDArray[np.float64]) -> Command:
        if self.profile.nu == 2:
            return Command(float(velocity[0]), 0.0, float(velocity[1]))
        return Command(float(velocity[0]), float(velocity[1]), float(velocity[2]))


def _command_boxes(lower, upper, allow_reverse: bool) -> dict[bool, tuple[NDArray, NDArray]]:
    """The command boxes of :meth:`SafetyFilter._command_box`, keyed by "the nominal reverses";
    read-only arrays (shared by every tick)."""
    forward_low, reverse_high = lower.astype(float), upper.astype(float)
    if not allow_reverse:
        forward_low[0], reverse_high[0] = 0.0, 0.0
    boxes = {False: (forward_low, upper.astype(float)), True: (lower.astype(float), reverse_high)}
    for box in boxes.values():
        for array in box:
            array.flags.writeable = False
    return boxes


def _plain_stop(smoother: CommandSmoother, profile: RobotProfile, dt: float) -> Proposal:
    """One step of a deceleration at the emergency limits towards zero, plain arithmetic (no
    library call); a non-finite executed command is replaced by zero."""
    velocity = np.nan_to_num(np.asarray(smoother.velocity, float), nan=0.0, posinf=0.0, neginf=0.0)
    step = np.asarray(profile.emergency_deceleration, float) * dt
    slower = np.sign(velocity) * np.maximum(np.abs(velocity) - step, 0.0)
    return Proposal(slower, (slower - velocity) / dt, ok=False, strong=True)


def _predicted(person: Person, latency: float) -> Person:
    """``person`` moved on by ``latency`` [s] at their velocity (constant-velocity model)."""
    x, y = person.position
    vx, vy = person.velocity
    return moved(person, (x + vx * latency, y + vy * latency))


def _shifted_blocks(layout: Layout) -> NDArray[np.int_]:
    """(B,) for each block, the block of the previous plan that held the command one step after
    the block's start (the last block for the last step): the plan shifted by one period."""
    block_of_step = np.repeat(np.arange(layout.n_blocks), layout.blocks)  # (N,)
    return block_of_step[np.minimum(layout.starts + 1, layout.horizon - 1)]


def _engaged_margins(data: TickData, people, chosen: list[int]) -> list[tuple]:
    """(id, margin to the stop target [m]) of the considered engaged people."""
    return [
        (people[chosen[slot]].id, float(data.margin[slot])) for slot in data.engaged.nonzero()[0]
    ]


def _hard_prefix(hard_rows: NDArray[np.bool_]) -> slice | NDArray[np.bool_]:
    """The hard rows as a slice when they are the first rows (the builder's layout), else the
    mask itself: a slice selects them without copying G."""
    count = int(hard_rows.sum())
    return slice(0, count) if hard_rows[:count].all() else hard_rows


def _non_finite(problem: QPProblem) -> str:
    """The names of the QP's arrays holding NaN or inf ("" when all are finite).

    Fast path: a sum is finite exactly when every term is (the entries are far below the
    overflow threshold: |G| and |q| are O(1e3), |h| <= FILLER)."""
    if math.isfinite(problem.q.sum() + problem.G.sum() + problem.h.sum()):
        return ""
    names = [name for name in ("q", "G", "h") if not np.isfinite(getattr(problem, name)).all()]
    return ", ".join(names)


# --- diagnostics (built lazily, on first access) ----------------------------------------------
def _diagnostics(record: dict) -> dict:
    from .constraints import FILLER
    from .constraints.braking import braking_bound
    from .proxemics.speed_field import PeopleArrays, person_fields

    out: dict = {
        "solver": record.get("solver", ""),
        "solver_status": "",
        "iterations": 0,
        "build_time": record.get("build_time", 0.0),
        "solve_time": record.get("solve_time", 0.0),
        "tick_time": record.get("tick_time", 0.0),
        "fallback": record.get("fallback", ""),
        "acceleration_cut": record.get("acceleration_cut", False),
        "active_constraints": {},
        "max_slack": 0.0,
        "people": [],
        "ignored_people": [],
        "held_people": record.get("held", []),
    }
    result = record.get("result")
    if result is not None:
        out["solver_status"] = result.status.value
        out["iterations"] = result.iterations
    problem, x = record.get("problem"), record.get("x")
    if problem is not None and x is not None:
        residual = problem.G @ x - problem.h
        real = problem.h < FILLER
        for name, rows in record["slices"].items():
            count = int(np.sum((residual[rows] > -1e-7) & real[rows]))
            if count:
                out["active_constraints"][name] = count
        out["max_slack"] = float(np.max(x[record["n_commands"] :], initial=0.0))
    people = record.get("people_in", ())
    chosen = record.get("chosen", [])
    data: TickData | None = record.get("data")
    considered = {
        index for slot, index in enumerate(chosen) if data is not None and data.active[slot]
    }
    out["ignored_people"] = [p.id for i, p in enumerate(people) if i not in considered]
    if data is None:
        return out
    if chosen:
        arrays = PeopleArrays.from_people([people[i] for i in chosen], data.params)
        value, _, d_field = person_fields(data.state[None, :2], arrays, data.params)
        cap = np.where(data.distance[: len(chosen)] <= d_field[0], 0.0, value[0])
        bound = braking_bound(data)
        zones = zone_index(data.distance, data.d_safety, phi=data.params.phi)
    for slot, index in enumerate(chosen):
        if not data.active[slot]:
            continue
        out["people"].append(
            {
                "id": people[index].id,
                "distance": float(data.distance[slot]),
                "d_safety": float(data.d_safety[slot]),
                "required": float(data.required[slot]),
                "margin": float(data.margin[slot]),
                "zone": ZONE_NAMES[int(zones[slot])],
                "speed_cap": float(cap[slot]),
                "closing_speed": float(data.closing[slot]),
                "braking_bound": float(bound[slot]),
                "engaged": bool(data.engaged[slot]),
                "holding": people[index].id in record.get("holding", ()),
            }
        )
    return out


__all__ = ["FilterResult", "FilterStatus", "SafetyFilter"]
