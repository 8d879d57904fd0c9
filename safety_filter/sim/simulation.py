"""The fixed-step closed loop: perception -> planner -> SafetyFilter.step -> base -> next tick.

One tick at time ``t = k * dt`` (``dt`` the filter's control period):

1. the people models give the true people at t;
2. :class:`~.perception.Perception` turns them into what the robot sees (delayed, noisy, gaps);
3. the nominal planner maps the :class:`~.planners.Observation` to a body-frame command;
4. ``SafetyFilter.step`` returns the safe command (its wall time is measured here);
5. the tick is logged (and flushed, when a log path is given);
6. the simulated base applies the safe command for dt, and the people models advance to t + dt
   (reactive walkers see the robot's state at t).

The run ends at ``duration`` [s] or as soon as ``until(state)`` is true. Everything random
(perception noise, dropout) comes from the seed, so two runs with the same inputs are identical
(tick wall times aside).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..exceptions import InvalidInputError
from ..proxemics import ProxemicParams
from ..types import Command, Person, RobotState
from .kinematics import BaseLimits, SimulatedBase
from .log import LogWriter, RunLog, jsonable
from .metrics import Metrics, compute_metrics
from .people import PeopleModel
from .perception import Perception, PerceptionSettings, default_latency
from .planners import Observation, Planner


@dataclass(frozen=True)
class SimState:
    """The true state after a tick, given to ``until``.

    Attributes:
        t: time [s]. robot: true robot state. people: true people. status: the filter's status.
    """

    t: float
    robot: RobotState
    people: tuple[Person, ...]
    status: str


@dataclass
class SimResult:
    """A finished run: its log, its metrics and where the log was written (None: memory only)."""

    log: RunLog
    metrics: Metrics
    log_path: Path | None = None
    extras: dict[str, Any] = field(default_factory=dict)


def proxemic_params(safety_filter: Any) -> ProxemicParams:
    """The proxemic settings the filter works with (the metrics judge by the same ones)."""
    return safety_filter.config.proxemics


def _status(status: Any) -> str:
    """The filter's status as its plain string value ("free", "constrained", ...)."""
    return str(getattr(status, "value", status))


def _person_record(person: Person) -> dict[str, Any]:
    return {
        "id": person.id,
        "x": person.position[0],
        "y": person.position[1],
        "vx": person.velocity[0],
        "vy": person.velocity[1],
        "heading": person.heading,
        "radius": person.radius,
        "engaged": person.engaged,
    }


class Simulation:
    """A closed-loop run of ``safety_filter`` (see the module docstring).

    Args:
        safety_filter: a :class:`~safety_filter.SafetyFilter` (its profile gives the base's
            kinematics and limits, its config the period dt).
        robot: initial robot state (world frame).
        people: the people models.
        planner: nominal planner, any ``Observation -> Command`` callable.
        duration: longest simulated time [s].
        perception: the robot's perception (default: latency t1 - dt, no noise; see
            :func:`~.perception.default_latency`).
        until: optional early-stop test on the true state after each tick (a run it ends
            has ``end_reason`` "settled").
        log_path: JSON Lines file written tick by tick; None keeps the log in memory only.
        metadata: extra header fields (scenario name, robot, seed, goal, ...).
        goal: (x, y) [m] for the time-to-goal metric. goal_tolerance: [m].
        base: what executes the commands: any object with a ``state`` (RobotState) property
            and ``step(command, dt)``; default a :class:`~.kinematics.SimulatedBase` with the
            profile's limits starting at ``robot`` (a platform client can stand in for it).
        on_tick: called after every filter step with the tick's log record and the
            FilterResult (e.g. to record ``safety_filter.last_problem`` for a benchmark).
    """

    def __init__(
        self,
        safety_filter: Any,
        *,
        robot: RobotState,
        people: Sequence[PeopleModel],
        planner: Planner,
        duration: float,
        perception: Perception | None = None,
        until: Callable[[SimState], bool] | None = None,
        log_path: str | Path | None = None,
        metadata: dict[str, Any] | None = None,
        goal: tuple[float, float] | None = None,
        goal_tolerance: float = 0.3,
        base: Any = None,
        on_tick: Callable[[dict[str, Any], Any], None] | None = None,
    ) -> None:
        if not (math.isfinite(duration) and duration > 0):
            raise InvalidInputError("Simulation.duration", f"must be > 0 [s], got {duration}")
        self.filter = safety_filter
        self.dt = float(safety_filter.config.dt)
        self.profile = safety_filter.profile
        self.base = base or SimulatedBase(BaseLimits.from_profile(self.profile), robot)
        self.people_models = tuple(people)
        self.planner = planner
        self.duration = float(duration)
        self.perception = perception or Perception(
            PerceptionSettings(default_latency(self.profile.t1, self.dt))
        )
        self.until = until
        self.log_path = None if log_path is None else Path(log_path)
        self.goal = goal
        self.goal_tolerance = goal_tolerance
        self.on_tick = on_tick
        params = proxemic_params(safety_filter)
        self.header: dict[str, Any] = {
            "type": "header",
            **jsonable(metadata or {}),
            "dt": self.dt,
            "duration": self.duration,
            "kinematics": self.profile.kinematics,
            "proxemics": jsonable(params),
            "perception": jsonable(self.perception.settings),
            "goal": None if goal is None else list(goal),
            "goal_tolerance": goal_tolerance,
        }

    def _truth(self, t: float) -> list[Person]:
        people: list[Person] = []
        for model in self.people_models:
            people.extend(model.people(t))
        return people

    def run(self, progress: Callable[[float, float], None] | None = None) -> SimResult:
        """Run to the end; ``progress(t, duration)`` [s] is called about once a simulated second."""
        log = RunLog(dict(self.header))
        writer = LogWriter(self.log_path) if self.log_path is not None else None
        end_reason = "duration"
        try:
            if writer:
                writer.write(log.header)
            steps = math.floor(self.duration / self.dt + 1e-9)
            report_every = max(1, round(1.0 / self.dt))
            for k in range(steps + 1):
                t = k * self.dt
                robot = self.base.state
                truth = self._truth(t)
                seen = self.perception.observe(t, truth)
                nominal = self.planner(Observation(t, robot, tuple(seen), self.dt))
                if not isinstance(nominal, Command):
                    raise InvalidInputError(
                        "planner", f"must return a Command, returned {type(nominal).__name__}"
                    )
                start = time.perf_counter()
                result = self.filter.step(nominal=nominal, robot=robot, people=seen, t=t)
                tick_time = time.perf_counter() - start
                record = {
                    "type": "tick",
                    "t": t,
                    "robot": {
                        "x": robot.position[0],
                        "y": robot.position[1],
                        "yaw": robot.yaw,
                        "vx": robot.velocity[0],
                        "vy": robot.velocity[1],
                        "wz": robot.yaw_rate,
                    },
                    "nominal": list(nominal.as_tuple()),
                    "command": list(result.command.as_tuple()),
                    "status": _status(result.status),
                    "reason": jsonable(result.reason),
                    "tick_time": tick_time,
                    "people": [_person_record(p) for p in truth],
                    "seen": [p.id for p in seen],
                    "diagnostics": jsonable(result.diagnostics),
                }
                log.ticks.append(record)
                if writer:
                    writer.write(record)
                if self.on_tick:
                    self.on_tick(record, result)
                if progress and k % report_every == 0:
                    progress(t, self.duration)
                self.base.step(result.command, self.dt)
                for model in self.people_models:
                    model.advance(t, self.dt, robot)
                if self.until and self.until(
                    SimState(
                        t + self.dt,
                        self.base.state,
                        tuple(self._truth(t + self.dt)),
                        str(result.status),
                    )
                ):
                    end_reason = "settled"
                    break
        except KeyboardInterrupt:
            end_reason = "interrupted"
            raise
        except Exception as err:  # recorded in the log's end line, then re-raised
            end_reason = f"error: {type(err).__name__}: {err}"
            raise
        finally:
            log.end = {"type": "end", "reason": end_reason, "ticks": len(log.ticks)}
            if writer:
                writer.write(log.end)
                writer.close()
        return SimResult(log, compute_metrics(log), self.log_path)


__all__ = ["SimResult", "SimState", "Simulation", "proxemic_params"]
