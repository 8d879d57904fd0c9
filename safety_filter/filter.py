"""The safety filter: nominal command in, the closest safe command out, one QP per control tick.

One tick (:meth:`SafetyFilter.step`) is one straight line through modules named after what
they do (docs/architecture.md):

1. validate (:mod:`.validation`): bad input -> "invalid_input", an emergency stop and the
   reason; people predicted to the tick time by the declared perception latency, missing
   tracks held (:mod:`.tracks`);
2. people (:mod:`.people`): the nearest K that may be inside their public zone, packed in slots;
3. model (:mod:`.model`): one casadi call evaluates the proxemic model along the plan
   (linearised around the previous plan shifted by one step, or the nominal command) and
   writes every constraint part's rows (:mod:`.constraints`);
4. QP (:mod:`.qp`): cost and bounds; solve (:mod:`.solvers`) with the configured backend;
5. fallback: failed, infeasible, late (over the wall-clock ``time_limit``, reason "late: ...")
   or a hard row violated -> jerk-limited emergency stop ("stop");
6. shape (:mod:`.smoothing`): ruckig's acceleration- and jerk-limited step;
7. monitor (:mod:`.monitor`): the shaped command against the exact braking bound from the
   current margins to every person's safety requirement (the engaged person's stop target is
   the plan's, see :mod:`.arrival`); when it fails, the translational target is scaled down
   until the shaped command passes (normal braking), else the emergency stop ("stop").

With nobody inside a public zone no QP is solved and the output is the nominal command shaped by
ruckig, status "free" ("constrained" when clamping to the velocity limits changed it).

The contract: :meth:`SafetyFilter.step` never raises (a fault inside the tick is a flagged stop,
and if even the stop fails, a clipped-arithmetic deceleration); the output never leaves the
profile's velocity range; an emergency stop only slows down on every axis; vx never crosses zero
against the nominal's direction (``FilterConfig.allow_reverse`` lifts this), except in the
equilibrium rule's back-off from the engaged person, slower than its ``back_off_speed``
(:mod:`.arrival`).
"""

from __future__ import annotations

import enum
import functools
import gc
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import cast

import numpy as np
from numpy.typing import NDArray

from .arrival import ArrivalHold, Engaged, Equilibrium, stop_distance
from .config import FilterConfig, RobotProfile
from .constraints import Layout, motion_limits, parts_for
from .constraints.base import translational_speed
from .diagnostics import Diagnostics, StageClock, TickRecord, diagnostics
from .exceptions import HabituationFileError
from .facing import Facing
from .fallback import emergency_step
from .group_memory import GroupMemory
from .groups import Group, GroupRules, detect_groups
from .habituation import Habituation, person_calm
from .model import NowColumn, TickModel
from .monitor import BrakingMonitor
from .people import PeopleSlots, PersonColumn, TableColumn, pack_groups
from .proxemics.params import ProxemicParams
from .qp import QPBuilder, TickData
from .qp_problem import QPProblem, all_finite
from .smoothing import CommandSmoother, Proposal
from .solvers import SolveResult, SolveStatus, make_backend
from .threads import limit_blas_threads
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
        diagnostics: :class:`~.diagnostics.Diagnostics`, built on first access.
    """

    command: Command
    status: FilterStatus
    reason: str = ""
    _record: TickRecord = field(default_factory=lambda: TickRecord(""), repr=False, compare=False)

    @cached_property
    def diagnostics(self) -> Diagnostics:
        """The tick's diagnostics (:class:`~.diagnostics.Diagnostics`)."""
        return diagnostics(self._record)


class SafetyFilter:
    """Proxemic safety filter for one robot. Not thread-safe: one filter per control loop."""

    def __init__(self, config: FilterConfig | None = None) -> None:
        self.config = config if config is not None else FilterConfig()
        cfg = self.config
        limit_blas_threads(cfg.blas_threads)  # process-wide (.threads)
        self.profile: RobotProfile = cfg.profile
        # FilterConfig has filled in these defaults (its fields also take the inputs' types).
        self.params = cast(ProxemicParams, cfg.proxemics)
        self.blocks = cast("tuple[int, ...]", cfg.blocks)
        group_slots = 0 if cfg.groups is None else cfg.max_groups
        self.model = TickModel(
            self.profile,
            self.params,
            self.blocks,
            cfg.dt,
            cfg.max_people,
            parts_for(cfg.speed_rule),
            cfg.native,
            group_slots,
            cfg.attention,
        )
        layout = self.model.layout
        self.builder = QPBuilder(
            self.profile, cfg.weights, layout, self.model.hard_rows, self.model.pattern
        )
        self.backend = make_backend(cfg.solver, time_limit=cfg.time_limit)
        self._latency = cfg.perception_latency
        self.smoother = CommandSmoother(self.profile, cfg.dt)
        self.monitor = BrakingMonitor(self.profile, cfg.max_people, cfg.native)
        self.tracks = TrackHold(cast(float, cfg.track_hold))
        self.arrival: ArrivalHold | Equilibrium = ArrivalHold()
        if cfg.equilibrium is not None:
            min_vx = float(self.profile.min_velocity[0])
            self.arrival = Equilibrium(cfg.equilibrium, self.profile.nu, min_vx, cfg.dt)
        self.facing: Facing | None = None  # the engaged group's o-space centre (.facing)
        if cfg.facing is not None and cfg.groups is not None:
            reach = self.profile.footprint_radius
            self.facing = Facing(cfg.facing, self.profile.nu, reach, cfg.dt)
        stop_model = None
        if cfg.personalization is not None:
            from .proxemics.personalization import RubberSheet

            stop_model = RubberSheet.load(cfg.personalization)
        self.slots = PeopleSlots(self.profile, self.params, cfg.max_people, stop_model)
        self.habituation: Habituation | None = None
        if cfg.habituation is not None:
            self.habituation = Habituation(cfg.habituation, cfg.habituation_path)
        self._lower = np.asarray(self.profile.min_velocity)
        self._upper = np.asarray(self.profile.max_velocity)
        self._boxes = _command_boxes(self._lower, self._upper, self.config.allow_reverse)
        self._horizon_time = cfg.horizon * cfg.dt
        hold = 0.0 if cfg.groups is None else cfg.groups.hold
        self.group_memory = GroupMemory(hold, cfg.dt)  # groups missed on a tick (.group_memory)
        if cfg.groups is not None:
            corners = np.asarray(self.profile.footprint_corners)
            self._group_reach = (
                self.profile.max_speed * self._horizon_time
                + cfg.groups.max_member_distance
                + float(np.max(np.hypot(corners[:, 0], corners[:, 1])))
            )
        self._float_boxes = {
            reverse: (tuple(low.tolist()), tuple(high.tolist()))
            for reverse, (low, high) in self._boxes.items()
        }
        # the previous plan's entries the shifted plan holds, (B, nu) indices into x
        self._shift = _shifted_blocks(layout)[:, None] * layout.nu + np.arange(layout.nu)
        self._translational = list(self.profile.translational_axes)
        self._hard_rows = _hard_prefix(self.builder.hard_rows)
        self._excess = _Excess(int(self.builder.hard_rows.sum()), layout.n)
        self.reset()

    # --- public -------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the previous plan, time and executed command (the next valid tick's measured
        velocity becomes the executed command the smoothing starts from)."""
        self.smoother.reset()
        self.tracks.reset()
        self.arrival.reset()
        self.group_memory.reset()
        if self.facing is not None:
            self.facing.reset()
        if self.habituation is not None:
            self.habituation.close()  # the encounters in progress end here
        self.last_problem: QPProblem | None = None
        self.last_solution: NDArray[np.float64] | None = None
        self._last_t: float | None = None
        self._started = False

    def stop(self, reason: str) -> FilterResult:
        """The next step of the emergency stop without a tick (e.g. a source went stale),
        status "stop" with ``reason``; never raises."""
        return self._emergency(FilterStatus.STOP, reason, time.perf_counter(), self._record())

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
        emergency stop; any fault inside the tick gives a "stop" with the reason. Python's
        cyclic garbage collector is paused during the tick (a collection that falls due runs
        when the caller next allocates, outside the tick); reference counting frees the tick's
        own objects as usual.
        """
        start = time.perf_counter()
        collecting = gc.isenabled()
        if collecting:  # no cyclic collection inside the tick: one that falls due runs after it
            gc.disable()
        record = self._record()
        try:
            problem = tick_problem(nominal, robot, people, t, self._last_t, self.profile)
            if problem:
                result = self._emergency(FilterStatus.INVALID_INPUT, problem, start, record)
                self._remember(result, record)
                return result
            if t is not None:
                self._last_t = float(t)
            if self._latency > 0.0:
                people = [_predicted(person, self._latency) for person in people]
            people, record.held = self.tracks.update(
                people, self._last_t, robot.position, self.config.max_people
            )
            record.people = people
            result = self._tick(nominal, robot, people, StageClock(start), record)
            self._remember(result, record)
            return result
        except Exception as err:
            # A fault inside the tick (backend, numerics, a warning made an error, a bug).
            logger.exception("safety filter tick failed")
            return self._emergency(FilterStatus.STOP, f"internal error: {err!r}", start, record)
        finally:
            if collecting:
                gc.enable()

    def _record(self) -> TickRecord:
        return TickRecord(self.backend.name)

    def _remember(self, result: FilterResult, record: TickRecord) -> None:
        """Tell the habituation memory (when on, and the tick had a time) who was near and
        whether the tick was calm for them (:func:`~.habituation.person_calm`). A memory file
        that cannot be written is logged, never raised (the memory keeps the encounter)."""
        if self.habituation is None or self._last_t is None:
            return
        stopped = result.status in (FilterStatus.STOP, FilterStatus.INVALID_INPUT)
        considered, unsettled = [], []
        data = record.data
        if data is not None and not stopped:
            now, model = data.model.now, data.model
            monitor = record.fallback != ""  # the braking monitor scaled the command
            for slot in np.flatnonzero(model.considered):
                pid = record.people[data.chosen[slot]].id
                considered.append(pid)
                calm = person_calm(
                    float(now[NowColumn.DISTANCE, slot]),
                    float(now[NowColumn.D_SAFETY, slot]),
                    float(now[NowColumn.MARGIN, slot]),
                    bool(model.engaged[slot]),
                    float(self.model.persons[slot, PersonColumn.COMFORT_SCALE]),
                    self.params.phi,
                )
                if monitor or not calm:
                    unsettled.append(pid)
        try:
            self.habituation.observe(self._last_t, considered, stopped, unsettled)
        except HabituationFileError:
            logger.exception("habituation memory not saved (kept in memory)")

    # --- the tick -------------------------------------------------------------------------------
    def _tick(
        self,
        nominal: Command,
        robot: RobotState,
        people: Sequence[Person],
        clock: StageClock,
        record: TickRecord,
    ) -> FilterResult:
        profile, nu = self.profile, self.profile.nu
        clock.mark("validate")
        start = clock.start
        measured: NDArray[np.float64] | None = None
        if not self._started:  # first tick after construction or reset(): start from the robot
            self._started = True
            measured = self._measured(robot)
            beyond = self.smoother.reset(measured)
            if beyond > MEASURED_TOLERANCE:
                reason = (
                    f"measured velocity {beyond:.2f} beyond the robot's limits: braking from "
                    "the limits"
                )
                return self._emergency(FilterStatus.STOP, reason, start, record)
        if not people:  # nobody: no QP, the nominal clamped to the command box (plain floats)
            return self._nobody(nominal, clock, record)
        if measured is None:
            measured = self._measured(robot)
        u_nom = self._axes(nominal.as_tuple())
        state = np.array([robot.position[0], robot.position[1], robot.yaw])
        low, high = self._command_box(u_nom)
        # the engaged person's hold or back-off (.arrival): the command the QP tracks
        box_low = low[0]
        reference, low, high = self.arrival.reference(u_nom, low, high, state)
        record.backing_off = bool(low[0] < box_low)  # vx may reverse: the one exception
        if self.facing is not None and not record.backing_off:  # at an engaged group: turn
            reference, record.facing = self.facing.reference(reference, state)
        target = np.minimum(np.maximum(reference, low), high)
        record.holding = frozenset(self.arrival.held)

        # people: the nearest K that may be inside their public zone
        chosen, rows = self.slots.select(people, state[:2])
        data = None
        if len(chosen):
            scale = None
            if self.habituation is not None and self._last_t is not None:
                scale = functools.partial(self.habituation.scale, t=self._last_t)
            persons, arrival = self.model.persons, self.arrival
            self.slots.pack(
                persons, people, chosen, rows, state[:2], arrival.raised, scale, arrival.at_rest
            )
            clock.mark("people")
            if self.config.groups is not None:
                record.groups = self._groups(people, chosen, rows, state)
                clock.mark("groups")
            # model: the proxemic model along the plan, and every part's rows
            command, accel = self.smoother.velocity, self.smoother.acceleration
            motion = motion_limits(profile, robot.yaw, command, accel, measured, reference)
            linearization = self._linearization(target)
            outputs = self.model.evaluate(state, linearization, motion)
            clock.mark("model")
            if np.count_nonzero(outputs.considered):
                data = TickData(
                    profile=profile,
                    params=self.params,
                    dt=self.config.dt,
                    state=state,
                    command=command,
                    accel=accel,
                    nominal=reference,
                    linearization=linearization,
                    motion=motion,
                    model=outputs,
                    chosen=tuple(chosen.tolist()),
                )
        record.data = data
        speed = translational_speed(self.smoother.velocity, profile)
        self.arrival.after_tick(
            self._last_t,
            state,
            speed,
            [] if data is None else _engaged(data, people, self.model.persons, self.params),
        )
        if self.facing is not None:
            self.facing.after_tick(self._last_t, state, speed, record.groups)
        if data is None:  # nobody inside a public zone: no QP
            self.last_problem, self.last_solution = None, None
            record.build_time = clock.mark("people") - start
            status = FilterStatus.FREE if (target == u_nom).all() else FilterStatus.CONSTRAINED
            return self._shape(target, status, None, measured, clock, record)

        # QP
        problem = self.builder.build(data, (low, high))
        problem.meta.update(robot=profile.name, nu=nu, people=len(chosen))
        self.last_problem = problem
        record.problem, record.slices = problem, self.model.slices
        built = clock.mark("build")
        record.build_time = built - start
        unusable = _non_finite(problem)
        if unusable:
            self.last_solution = None
            reason = f"QP data not finite: {unusable}"
            return self._emergency(FilterStatus.STOP, reason, start, record)
        # solve, or fall back to the emergency stop
        result = self._solve(problem)
        record.solve_time, record.result = result.solve_time, result
        failure = self._failure(problem, result)
        clock.mark("solve")  # the solver and the check of its answer
        if failure:
            self.last_solution = None
            return self._emergency(FilterStatus.STOP, failure, start, record)
        x = cast("NDArray[np.float64]", result.x)  # no failure: solved
        record.x = x
        self.last_solution = x
        u0 = np.minimum(np.maximum(x[:nu], low), high)  # the solver's tolerance, not beyond
        free = all(abs(d) <= 1e-6 for d in (u0 - u_nom).tolist())  # NaN: not free
        if free:
            u0 = u_nom
        status = FilterStatus.FREE if free else FilterStatus.CONSTRAINED
        return self._shape(u0, status, data, measured, clock, record)

    def _nobody(self, nominal: Command, clock: StageClock, record: TickRecord) -> FilterResult:
        """The tick without people: the nominal clamped to the command box, shaped; the plan
        and the arrival hold and the facing rule's group are forgotten."""
        self.arrival.reset()
        if self.facing is not None:
            self.facing.reset()
        self.last_problem, self.last_solution = None, None
        vx, vy, wz = nominal.vx, nominal.vy, nominal.wz
        u_nom = (vx, wz) if self.profile.nu == 2 else (vx, vy, wz)
        low, high = self._float_boxes[vx < 0.0]
        # np.minimum(np.maximum(u, low), high) element by element, ties resolved as numpy does
        raised = [u if u > lo else lo for u, lo in zip(u_nom, low, strict=True)]
        target = tuple([r if r < hi else hi for r, hi in zip(raised, high, strict=True)])
        status = FilterStatus.FREE if target == u_nom else FilterStatus.CONSTRAINED
        record.build_time = clock.mark("people") - clock.start
        return self._shape(target, status, None, None, clock, record)

    def _groups(
        self,
        people: Sequence[Person],
        chosen: NDArray[np.int_],
        rows: NDArray[np.float64],
        state: NDArray[np.float64],
    ) -> list[Group]:
        """Detect the groups among the slots' people (``chosen`` and ``rows`` from
        :meth:`PeopleSlots.select`) the robot could reach within the horizon (a member within
        the robot's and their own travel over it, plus the largest member distance and the
        footprint), add those the detector reported within the last ``GroupRules.hold``
        seconds (:class:`~.group_memory.GroupMemory`), and pack them; the rest cannot be
        entered before the next ticks see them."""
        travel = rows[:, TableColumn.SPEED] * self._horizon_time
        near = rows[:, TableColumn.DISTANCE] - travel <= self._group_reach
        motion = rows[:, PersonColumn.X : PersonColumn.VY + 1].view(complex)  # x + iy, vx + i vy
        index = chosen.tolist()
        found = detect_groups(
            motion[:, 0],
            motion[:, 1],
            rows[:, TableColumn.HEADING],
            lambda k: people[index[k]],
            cast(GroupRules, self.config.groups),
            among=near,
        )
        kept = self.group_memory.update(self._last_t, found)  # and those missed just now
        return pack_groups(self.model.groups, kept, state[:2])

    def _measured(self, robot: RobotState) -> NDArray[np.float64]:
        """The measured body-frame velocity in the command's axes (nu,)."""
        body = robot.body_velocity()
        return self._axes((body[0], body[1], robot.yaw_rate))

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
        rows: slice | NDArray[np.bool_]
        if problem.hard_rows is self.builder.hard_rows:
            rows, excess = self._hard_rows, self._excess
        else:  # another problem's mask (None: every row)
            mask = problem.hard_rows
            rows = slice(None) if mask is None else mask
            excess = _Excess(problem.m if mask is None else int(np.count_nonzero(mask)), problem.n)
        # G x - h on the hard rows, lb - x and x - ub in one array; its max propagates NaN
        np.matmul(problem.G[rows], x, out=excess.rows)
        np.subtract(excess.rows, problem.h[rows], out=excess.rows)
        np.subtract(problem.lb, x, out=excess.low)
        np.subtract(x, problem.ub, out=excess.high)
        violation = float(excess.values.max(initial=0.0))
        if not violation <= HARD_ROW_TOLERANCE:  # NaN fails too
            return f"solver {result.solver}: hard constraint violated by {violation:.2e}"
        return ""

    def _linearization(self, target: NDArray[np.float64]) -> NDArray[np.float64]:
        """The previous plan shifted by one step (re-blocked), or the nominal command held."""
        if self.last_solution is None:
            return np.tile(target, (len(self.blocks), 1))
        return self.last_solution.take(self._shift)

    def _shape(
        self,
        target,
        status: FilterStatus,
        data: TickData | None,
        measured,
        clock: StageClock,
        record: TickRecord,
    ) -> FilterResult:
        """Shape ``target``, check it with the braking monitor, scale down or stop if needed."""
        proposal: Proposal | None  # None: no scaled command passes
        proposal = self.smoother.propose(target)
        clock.mark("shape")
        if data is not None:
            self.monitor.load(data.model.monitored, data.motion, float(data.state[2]))
            if not self._passes(proposal, measured):
                proposal, scale = self._scaled(target, measured)
                if proposal is None:
                    reason = "braking monitor: no shaped command keeps the stopping distance"
                    return self._emergency(FilterStatus.STOP, reason, clock.start, record)
                record.fallback = f"translational target scaled by {scale:.3f} (braking monitor)"
                status = FilterStatus.CONSTRAINED
            clock.mark("monitor")
        self.smoother.commit(proposal)
        record.acceleration_cut = proposal.cut
        record.clock = clock
        record.tick_time = time.perf_counter() - clock.start
        return FilterResult(self._command(proposal.velocity), status, "", record)

    def _passes(self, proposal: Proposal, measured) -> bool:
        """The loaded tick's braking monitor accepts ``proposal``."""
        velocity, accel = proposal.velocity.tolist(), proposal.acceleration.tolist()
        return self.monitor.passes(velocity, accel, measured, MONITOR_TOLERANCE)

    def _scaled(self, target, measured) -> tuple[Proposal | None, float]:
        """The largest scale of the translational target whose shaped command passes."""
        values: list[float] = np.asarray(target, dtype=float).tolist()
        translational = self._translational

        def shaped(scale: float) -> Proposal:
            scaled = [v * scale if axis in translational else v for axis, v in enumerate(values)]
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
        self, status: FilterStatus, reason: str, start: float, record: TickRecord
    ) -> FilterResult:
        """The next step of the emergency stop; never raises (:mod:`.fallback`)."""
        proposal = emergency_step(self.smoother, self.profile, self.config.dt)
        self.smoother.commit(proposal)
        self.last_solution = None
        record.fallback = "emergency stop"
        record.tick_time = time.perf_counter() - start
        logger.warning("safety filter stop: %s", reason)
        return FilterResult(self._command(proposal.velocity), status, reason, record)

    def _axes(self, values: tuple[float, float, float]) -> NDArray[np.float64]:
        vx, vy, wz = values
        return np.array([vx, wz]) if self.profile.nu == 2 else np.array([vx, vy, wz])

    def _command(self, velocity: NDArray[np.float64]) -> Command:
        values = velocity.tolist()
        if self.profile.nu == 2:
            return Command(values[0], 0.0, values[1])
        return Command(*values)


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


def _engaged(
    data: TickData, people: Sequence[Person], persons: NDArray[np.float64], params: ProxemicParams
) -> list[Engaged]:
    """The considered engaged people as the arrival rules read them: their margin to the stop
    target and their comfortable distance, the stop distance standing (the safety distance at
    rest, :func:`~.arrival.stop_distance`), never below the footprint's reach at rest."""
    if not any(people[index].engaged for index in data.chosen):  # only they can be engaged
        return []
    now, found = data.model.now, []
    for slot in data.model.engaged.nonzero()[0]:
        person, row = people[data.chosen[slot]], persons[slot]
        d_rest = float(row[PersonColumn.RADIUS]) + params.robot_size  # Eq. 1 standing
        reach = float(
            now[NowColumn.DISTANCE, slot]
            - now[NowColumn.SAFETY_MARGIN, slot]
            - now[NowColumn.D_SAFETY, slot]
        )
        offset, factor = row[PersonColumn.STOP_OFFSET], row[PersonColumn.STOP_FACTOR]
        comfortable = max(float(stop_distance(offset, factor, d_rest)), d_rest + reach)
        margin = float(now[NowColumn.MARGIN, slot])
        found.append(Engaged(person.id, margin, person.position, person.velocity, comfortable))
    return found


def _hard_prefix(hard_rows: NDArray[np.bool_]) -> slice | NDArray[np.bool_]:
    """The hard rows as a slice when they are the first rows (the builder's layout), else the
    mask itself: a slice selects them without copying G."""
    count = int(hard_rows.sum())
    return slice(0, count) if hard_rows[:count].all() else hard_rows


class _Excess:
    """A buffer for the hard-row check of :meth:`SafetyFilter._failure`: ``rows`` (the hard
    rows' G x - h), ``low`` (lb - x), ``high`` (x - ub), views of ``values``."""

    __slots__ = ("high", "low", "rows", "values")

    def __init__(self, rows: int, n: int) -> None:
        self.values = np.empty(rows + 2 * n)
        self.rows, self.low, self.high = self.values[:rows], self.values[rows:-n], self.values[-n:]


def _non_finite(problem: QPProblem) -> str:
    """The names of the QP's arrays holding NaN or inf ("" when all are finite)."""
    return ", ".join(name for name in ("q", "G", "h") if not all_finite(getattr(problem, name)))


__all__ = ["FilterResult", "FilterStatus", "SafetyFilter"]
