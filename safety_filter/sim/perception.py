"""Simulated people perception: latency, position/velocity noise and dropout.

Each tick the true people are recorded; the filter sees the snapshot taken ``latency`` [s] ago
(by default t1 - dt: the paper's reaction time t1 = 0.15 s less the control period, see
:func:`default_latency`), with independent Gaussian noise on
each position and velocity component, and each person missing from that tick's list with
probability ``dropout`` (a tracker that lost them). Until a snapshot that old exists (the
first ``latency`` seconds of a run) the robot sees the oldest one, the start of the run: a
tracker runs before the robot moves, so the robot never starts blind. All randomness comes
from one seeded generator, drawn in a fixed order, so a run is reproducible.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..exceptions import InvalidInputError
from ..types import Person


@dataclass(frozen=True)
class PerceptionSettings:
    """Imperfections of the simulated tracker.

    Attributes:
        latency: age of what the robot sees [s] (>= 0).
        position_noise: standard deviation per axis [m].
        velocity_noise: standard deviation per axis [m/s].
        dropout: probability in [0, 1) that a person is missing from one tick's detections.
    """

    latency: float = 0.15
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    dropout: float = 0.0

    def __post_init__(self) -> None:
        for name in ("latency", "position_noise", "velocity_noise"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise InvalidInputError(f"PerceptionSettings.{name}", f"must be >= 0, got {value}")
        if not 0.0 <= self.dropout < 1.0:
            raise InvalidInputError(
                "PerceptionSettings.dropout", f"must be in [0, 1), got {self.dropout}"
            )


def default_latency(t1: float, dt: float) -> float:
    """The tracker's age [s] that matches a reaction time ``t1`` [s] at control period ``dt``.

    The filter's t1 is the time from a measurement to the robot reacting; one control period of
    it passes while the computed command is executed, so what it sees is ``t1 - dt`` old.
    """
    return max(float(t1) - float(dt), 0.0)


class Perception:
    """The robot's view of the people (see the module docstring).

    Args:
        settings: imperfections. seed: seed of the noise and dropout generator.
    """

    def __init__(self, settings: PerceptionSettings | None = None, *, seed: int = 0) -> None:
        self.settings = settings or PerceptionSettings()
        self.rng = np.random.default_rng(seed)
        self._history: deque[tuple[float, tuple[Person, ...]]] = deque()

    def observe(self, t: float, truth: Sequence[Person]) -> list[Person]:
        """Record the true people at ``t`` [s] and return what the robot sees now."""
        self._history.append((t, tuple(truth)))
        cutoff = t - self.settings.latency + 1e-9
        snapshot: tuple[Person, ...] | None = None
        while self._history and self._history[0][0] <= cutoff:
            # Keep the newest snapshot at or before the cutoff for the next tick too.
            if len(self._history) > 1 and self._history[1][0] <= cutoff:
                self._history.popleft()
                continue
            snapshot = self._history[0][1]
            break
        if snapshot is None:
            snapshot = self._history[0][1]
        return [person for person in (self._corrupt(p) for p in snapshot) if person is not None]

    def _corrupt(self, person: Person) -> Person | None:
        s = self.settings
        # Draw every number every time so the sequence does not depend on the settings' zeros.
        noise = self.rng.normal(size=4)
        missing = self.rng.random() < s.dropout
        if missing:
            return None
        x, y = person.position
        vx, vy = person.velocity
        return replace(
            person,
            position=(x + s.position_noise * noise[0], y + s.position_noise * noise[1]),
            velocity=(vx + s.velocity_noise * noise[2], vy + s.velocity_noise * noise[3]),
        )


__all__ = ["Perception", "PerceptionSettings", "default_latency"]
