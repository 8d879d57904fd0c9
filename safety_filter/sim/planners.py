"""Nominal planners: what the robot would do without the safety filter.

A planner is any callable ``planner(observation) -> Command``: the simulator calls it every tick
with an :class:`Observation` (time, the robot's state, the people it perceives) and passes the
returned body-frame :class:`~safety_filter.types.Command` to the filter as the nominal command.
A user's own planner is just such a function. Two are provided:

- :class:`GoToGoal`: straight at a goal point (or at the engaged person) at cruise speed;
- :class:`WaypointFollower`: through a list of waypoints, then stop at the last.

Both steer with a proportional heading controller; a holonomic robot translates directly towards
the goal and turns to face it, a unicycle drives forward with ``vx = cruise * max(cos e, 0)`` for
a heading error e. Near the final goal the speed ramps down linearly inside ``slow_radius``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ..exceptions import InvalidInputError
from ..types import Command, Person, RobotState


@dataclass(frozen=True)
class Observation:
    """What a planner gets each tick.

    Attributes:
        t: simulation time [s]. robot: the robot's state (world frame).
        people: the people the robot perceives (world frame, delayed and noisy).
        dt: control period [s].
    """

    t: float
    robot: RobotState
    people: tuple[Person, ...]
    dt: float


#: Any callable from an observation to a body-frame nominal command.
Planner = Callable[[Observation], Command]

#: Goal value of :class:`GoToGoal` meaning "the perceived engaged person".
ENGAGED = "engaged"


def _steer(
    robot: RobotState,
    goal: tuple[float, float],
    speed: float,
    *,
    holonomic: bool,
    heading_gain: float,
    max_yaw_rate: float,
) -> Command:
    """Body-frame command towards ``goal`` at ``speed`` [m/s]."""
    dx, dy = goal[0] - robot.position[0], goal[1] - robot.position[1]
    if math.hypot(dx, dy) < 1e-9:
        return Command.zero()
    error = math.remainder(math.atan2(dy, dx) - robot.yaw, math.tau)
    wz = max(-max_yaw_rate, min(max_yaw_rate, heading_gain * error))
    if holonomic:
        return Command(speed * math.cos(error), speed * math.sin(error), wz)
    return Command(speed * max(math.cos(error), 0.0), 0.0, wz)


@dataclass
class GoToGoal:
    """Drive straight at ``goal`` at ``cruise_speed``, slowing inside ``slow_radius``.

    Attributes:
        goal: (x, y) [m], or :data:`ENGAGED` to head for the perceived engaged person (their last
            perceived position is kept while they are not seen; with none seen yet, stand still).
        cruise_speed: [m/s]. holonomic: translate sideways as well (Go1) instead of unicycle.
        tolerance: distance [m] at which the goal counts as reached (command 0).
        slow_radius: distance [m] inside which the speed ramps down to 0 at the goal.
        heading_gain: yaw-rate gain [1/s]. max_yaw_rate: [rad/s].
    """

    goal: tuple[float, float] | str
    cruise_speed: float = 1.0
    holonomic: bool = False
    tolerance: float = 0.1
    slow_radius: float = 1.0
    heading_gain: float = 1.5
    max_yaw_rate: float = 1.0
    _last_target: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if isinstance(self.goal, str) and self.goal != ENGAGED:
            raise InvalidInputError("GoToGoal.goal", f"expected (x, y) or {ENGAGED!r}")
        if not (math.isfinite(self.cruise_speed) and self.cruise_speed >= 0):
            raise InvalidInputError("GoToGoal.cruise_speed", "must be finite and >= 0")

    def target(self, observation: Observation) -> tuple[float, float] | None:
        """The point [m] headed for this tick."""
        if self.goal != ENGAGED:
            return self.goal  # type: ignore[return-value]
        engaged = [p for p in observation.people if p.engaged]
        if engaged:
            self._last_target = engaged[0].position
        return self._last_target

    def __call__(self, observation: Observation) -> Command:
        target = self.target(observation)
        if target is None:
            return Command.zero()
        robot = observation.robot
        distance = math.hypot(target[0] - robot.position[0], target[1] - robot.position[1])
        if distance <= self.tolerance:
            return Command.zero()
        speed = (
            self.cruise_speed * min(1.0, distance / self.slow_radius)
            if self.slow_radius > 0
            else self.cruise_speed
        )
        return _steer(
            robot,
            target,
            speed,
            holonomic=self.holonomic,
            heading_gain=self.heading_gain,
            max_yaw_rate=self.max_yaw_rate,
        )


@dataclass
class WaypointFollower:
    """Drive through ``waypoints`` in order at ``cruise_speed`` and stop at the last.

    A waypoint counts as passed within ``switch_radius`` [m]; the last one is approached like
    :class:`GoToGoal` (slowing inside ``slow_radius``, stopping within ``tolerance``).
    """

    waypoints: Sequence[tuple[float, float]]
    cruise_speed: float = 1.0
    holonomic: bool = False
    switch_radius: float = 0.5
    tolerance: float = 0.1
    slow_radius: float = 1.0
    heading_gain: float = 1.5
    max_yaw_rate: float = 1.0
    index: int = 0

    def __post_init__(self) -> None:
        self.waypoints = tuple((float(x), float(y)) for x, y in self.waypoints)
        if not self.waypoints:
            raise InvalidInputError("WaypointFollower.waypoints", "need at least one waypoint")

    def __call__(self, observation: Observation) -> Command:
        robot = observation.robot
        last = len(self.waypoints) - 1
        while self.index < last:
            wx, wy = self.waypoints[self.index]
            if math.hypot(wx - robot.position[0], wy - robot.position[1]) > self.switch_radius:
                break
            self.index += 1
        goal = self.waypoints[self.index]
        if self.index < last:
            return _steer(
                robot,
                goal,
                self.cruise_speed,
                holonomic=self.holonomic,
                heading_gain=self.heading_gain,
                max_yaw_rate=self.max_yaw_rate,
            )
        final = GoToGoal(
            goal,
            self.cruise_speed,
            self.holonomic,
            self.tolerance,
            self.slow_radius,
            self.heading_gain,
            self.max_yaw_rate,
        )
        return final(observation)


__all__ = ["ENGAGED", "GoToGoal", "Observation", "Planner", "WaypointFollower"]
