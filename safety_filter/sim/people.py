"""People models for the closed loop: who is where at time t (ground truth, world frame).

Every model answers :meth:`PeopleModel.people` for the current time and is moved on by
:meth:`PeopleModel.advance`, which also receives the robot's state so reactive models can respond
to it. The kinematic models here (standing, constant velocity, scripted waypoints, replay) are
closed-form in t and ignore the robot; reactive walkers live in :mod:`.social_force`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import InvalidInputError
from ..types import Person, RobotState
from .trajectories import Tracks


class PeopleModel(ABC):
    """One or more simulated people."""

    @abstractmethod
    def people(self, t: float) -> list[Person]:
        """The people present at time ``t`` [s] (the time last advanced to)."""

    def advance(self, t: float, dt: float, robot: RobotState) -> None:  # noqa: B027
        """Move from time ``t`` to ``t + dt`` [s]; ``robot`` is the robot's true state at ``t``.

        The closed-form models need nothing here; reactive models override it.
        """


def _point(name: str, value: Sequence[float]) -> tuple[float, float]:
    x, y = (float(v) for v in value)
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InvalidInputError(name, f"must be finite, got {value!r}")
    return (x, y)


@dataclass(frozen=True)
class Standing(PeopleModel):
    """A person standing still at ``position`` [m], facing ``heading`` [rad] (None: unknown)."""

    id: int | str
    position: tuple[float, float]
    heading: float | None = None
    engaged: bool = False

    def people(self, t: float) -> list[Person]:
        return [Person(self.id, self.position, (0.0, 0.0), self.heading, engaged=self.engaged)]


@dataclass(frozen=True)
class ConstantVelocity(PeopleModel):
    """A person at ``position`` [m] at ``start_time`` [s], walking with ``velocity`` [m/s].

    Before ``start_time`` they stand at ``position`` facing the direction they will walk.
    """

    id: int | str
    position: tuple[float, float]
    velocity: tuple[float, float]
    start_time: float = 0.0
    engaged: bool = False

    def people(self, t: float) -> list[Person]:
        heading = math.atan2(self.velocity[1], self.velocity[0])
        elapsed = max(t - self.start_time, 0.0)
        velocity = self.velocity if t >= self.start_time else (0.0, 0.0)
        x = self.position[0] + self.velocity[0] * elapsed
        y = self.position[1] + self.velocity[1] * elapsed
        return [Person(self.id, (x, y), velocity, heading, engaged=self.engaged)]


@dataclass(frozen=True)
class WaypointWalker(PeopleModel):
    """A person walking a polyline of waypoints at ``speed`` [m/s], then standing at its end.

    Attributes:
        waypoints: (x, y) points [m], at least two.
        speed: walking speed [m/s] (> 0).
        start_time: time [s] at which they leave the first waypoint (standing there before).
        final_heading: orientation [rad] once arrived; None keeps the last walking direction.
        engaged: the robot's interaction target.
    """

    id: int | str
    waypoints: tuple[tuple[float, float], ...]
    speed: float
    start_time: float = 0.0
    final_heading: float | None = None
    engaged: bool = False
    _cumulative: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        points = tuple(_point("WaypointWalker.waypoints", p) for p in self.waypoints)
        if len(points) < 2:
            raise InvalidInputError("WaypointWalker.waypoints", "need at least two waypoints")
        if not (math.isfinite(self.speed) and self.speed > 0):
            raise InvalidInputError("WaypointWalker.speed", f"must be > 0, got {self.speed}")
        lengths = np.hypot(*np.diff(np.array(points), axis=0).T)
        object.__setattr__(self, "waypoints", points)
        object.__setattr__(self, "_cumulative", np.concatenate([[0.0], np.cumsum(lengths)]))

    @property
    def arrival_time(self) -> float:
        """Time [s] at which the walker reaches the last waypoint."""
        return self.start_time + float(self._cumulative[-1]) / self.speed

    def people(self, t: float) -> list[Person]:
        s = min(max(t - self.start_time, 0.0) * self.speed, float(self._cumulative[-1]))
        k = int(
            np.clip(
                np.searchsorted(self._cumulative, s, side="right") - 1, 0, len(self.waypoints) - 2
            )
        )
        (x0, y0), (x1, y1) = self.waypoints[k], self.waypoints[k + 1]
        length = max(float(self._cumulative[k + 1] - self._cumulative[k]), 1e-12)
        frac = (s - float(self._cumulative[k])) / length
        direction = ((x1 - x0) / length, (y1 - y0) / length)
        position = (x0 + (x1 - x0) * frac, y0 + (y1 - y0) * frac)
        walking = self.start_time <= t < self.arrival_time
        velocity = (direction[0] * self.speed, direction[1] * self.speed) if walking else (0.0, 0.0)
        heading = math.atan2(direction[1], direction[0])
        if t >= self.arrival_time and self.final_heading is not None:
            heading = self.final_heading
        return [Person(self.id, position, velocity, heading, engaged=self.engaged)]


@dataclass(frozen=True)
class Replay(PeopleModel):
    """People replayed from recorded tracks.

    Simulation time t maps to track time ``start + t``; positions are shifted by ``offset`` [m].
    """

    tracks: Tracks
    start: float = 0.0
    offset: tuple[float, float] = (0.0, 0.0)

    def people(self, t: float) -> list[Person]:
        return self.tracks.people(self.start + t, offset=self.offset)


__all__ = ["ConstantVelocity", "PeopleModel", "Replay", "Standing", "WaypointWalker"]
