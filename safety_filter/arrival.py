"""The robot in front of the engaged person: the equilibrium rule, or holding at the stop target.

The plan approaches the engaged person while the margin to their stop target is positive and
never backs away when it is negative. With a noisy tracked position the margin crosses zero in
both directions at the target, so each positive sample lets the robot creep a little closer
(with 2 cm of position noise the Scout Mini crept 5-6 cm past its target within 20 s). Which of
two rules handles the robot once it is there is set by ``FilterConfig.equilibrium``
(docs/filter.md section 11):

- :class:`Equilibrium` (default, :class:`EquilibriumRules`): Argyle and Dean's equilibrium. The
  comfortable distance is the stop distance of the person standing; the robot settles within a
  deadband of it and then holds still. When the person comes closer than the band the robot
  backs off (slowly, a bounded distance) until the comfortable distance is restored; when they
  stay beyond the band for a dwell time it approaches again. Tracker noise is kept out by
  smoothing the tracked position over a fraction of a second: the band is several standard
  deviations of the smoothed position, so noise alone never moves a settled robot.
- :class:`ArrivalHold` (``equilibrium=None``): once the robot has arrived (margin at most
  :data:`ARRIVAL_TOLERANCE`, robot nearly still) it holds: the person's stop target is raised by
  :data:`ARRIVAL_HYSTERESIS` until their distance exceeds that raised target (they stepped
  back), then the robot approaches the normal target again. It never backs off.

Both are updated after a tick's people are evaluated and act from the next tick; both depend
only on the tracked people, the robot's state and the tick time (never the wall clock). Safety
does not depend on either: the braking rows and the braking monitor check every person's safety
requirement on every tick, during a back-off too.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Hashable, Iterable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .arithmetic import NUMPY, Arithmetic
from .proxemics.personalization import STOP_CLEARANCE
from .rules import TickClock, check_ranges

#: Margin to the stop target [m] within which a still robot counts as arrived.
ARRIVAL_TOLERANCE = 0.02
#: How much the stop target is raised while holding [m] (:class:`ArrivalHold`; about 5
#: standard deviations of a 2 cm position noise).
ARRIVAL_HYSTERESIS = 0.10
#: Largest translational speed [m/s] of a robot that counts as still.
STILL_SPEED = 0.05


def stop_distance(offset, factor, d_safety, arithmetic: Arithmetic = NUMPY):
    """Where the robot stops for an engaged person [m]: ``offset + factor * d_safety`` (the
    rubber-sheet terms of :func:`~.people.engaged_stop_terms`), never below
    ``d_safety + STOP_CLEARANCE``; over any arithmetic (the per-tick function and the
    equilibrium rule use the one formula)."""
    return arithmetic.maximum(offset + factor * d_safety, d_safety + STOP_CLEARANCE)


class Engaged(NamedTuple):
    """What the rules read of one considered engaged person after a tick.

    Attributes:
        id: the person's id. margin: distance minus the plan's stop target [m].
        position: tracked position (x, y) [m], world frame. velocity: tracked (vx, vy) [m/s].
        comfortable: the stop distance of the person standing, never below their safety
            requirement at rest (footprint included) [m].
    """

    id: Hashable
    margin: float
    position: tuple[float, float]
    velocity: tuple[float, float]
    comfortable: float


class ArrivalHold:
    """The engaged people the robot holds in front of (by id): the rule without equilibrium."""

    def __init__(self) -> None:
        self.held: set[Hashable] = set()

    def reset(self) -> None:
        """Hold nobody."""
        self.held.clear()

    @property
    def raised(self) -> set[Hashable]:
        """Ids whose stop target is raised by :data:`ARRIVAL_HYSTERESIS` (the held)."""
        return self.held

    @property
    def at_rest(self) -> frozenset[Hashable]:
        """Ids whose stop distance is the one standing (none: the paper's, with their speed)."""
        return frozenset()

    def reference(
        self, nominal: NDArray[np.float64], low: NDArray, high: NDArray, state: NDArray
    ) -> tuple[NDArray[np.float64], NDArray, NDArray]:
        """The command the QP tracks and its box: the nominal's, unchanged."""
        return nominal, low, high

    def after_tick(
        self, t: float | None, state: NDArray, speed: float, engaged: Sequence[Engaged]
    ) -> None:
        """:meth:`update` from the tick's engaged people."""
        self.update([(person.id, person.margin) for person in engaged], speed)

    def update(self, engaged: Iterable[tuple[Hashable, float]], speed: float) -> None:
        """After a tick: ``engaged`` (id, margin to the stop target [m], raised when held) of
        the considered engaged people, ``speed`` the robot's translational speed [m/s]."""
        margins = dict(engaged)
        self.held &= margins.keys()  # no longer engaged or considered: nothing to hold
        for pid, margin in margins.items():
            if pid in self.held:
                if margin > 0.0:  # beyond the raised target: the person stepped back
                    self.held.discard(pid)
            elif margin <= ARRIVAL_TOLERANCE and speed <= STILL_SPEED:
                self.held.add(pid)


@dataclass(frozen=True)
class EquilibriumRules:
    """Settings of the equilibrium rule (:class:`Equilibrium`, docs/filter.md section 11), SI.

    Attributes:
        smoothing: time constant [s] of the first-order low-pass of the engaged person's tracked
            position and velocity the rule reads (0: the raw track). 0.25 s: 5 cm of white
            position noise at 20 Hz becomes 1.6 cm (0.15 m/s of velocity noise 0.05 m/s); a
            step of the person shows after about a quarter of a second.
        deadband: half-width [m] of the band around the comfortable distance in which a settled
            robot holds still (0.10: over 6 standard deviations of the smoothed 5 cm noise,
            about a quarter of a step).
        dwell: how long [s] the person must stay beyond the band before the robot approaches
            again (0.3: six ticks at 20 Hz; a lean or a sway back does not pull the robot).
        back_off_speed: largest speed [m/s] of a back-off, also the bound on the reversing vx
            (0.25: slow; the robot's sensors face forward). 0: never back off.
        back_off_gain: the back-off speed is ``min(back_off_speed, back_off_gain * shortfall)``
            with the shortfall [m] below the comfortable distance [1/s] (2.0: the robot
            slows down over the last 12 cm).
        back_off_distance: longest back-off [m] before the robot settles in band again (0.6:
            a step and a half; then it holds, the braking rows still forbid approaching).
        standing_speed: the engaged person counts as standing while their smoothed speed is
            below this [m/s]; their stop distance is then the one at rest, free of the
            tracker's velocity noise (0.3: as :attr:`~.groups.GroupRules.walking_speed`).
    """

    smoothing: float = 0.25
    deadband: float = 0.10
    dwell: float = 0.3
    back_off_speed: float = 0.25
    back_off_gain: float = 2.0
    back_off_distance: float = 0.6
    standing_speed: float = 0.3

    def __post_init__(self) -> None:
        bounds = {
            "smoothing": (0.0, 5.0),
            "deadband": (0.0, 1.0),
            "dwell": (0.0, 10.0),
            "back_off_speed": (0.0, 0.5),
            "back_off_gain": (0.0, 20.0),
            "back_off_distance": (0.0, 2.0),
            "standing_speed": (0.0, 2.0),
        }
        check_ranges(self, bounds, positive=("deadband", "back_off_gain"))


class Phase(str, enum.Enum):
    """Where the robot is in its interaction with one engaged person."""

    APPROACH = "approach"  # not yet arrived: the plan approaches the stop target
    SETTLED = "settled"  # arrived: the robot holds still
    BACK_OFF = "back_off"  # the person came closer than the band: the robot backs off
    FOLLOW = "follow"  # they stayed beyond the band for the dwell: the plan approaches again

    def __str__(self) -> str:
        return self.value


@dataclass
class _Track:
    """The rule's memory of one engaged person."""

    position: NDArray[np.float64]  # smoothed tracked position [m]
    velocity: NDArray[np.float64]  # smoothed tracked velocity [m/s]
    t: float  # tick time of the last update [s]
    comfortable: float  # [m]
    phase: Phase = Phase.APPROACH
    settled_at: float = 0.0  # the smoothed distance at which the robot last settled [m]
    beyond_since: float | None = None  # when they went beyond the band (SETTLED) [s]
    backed: float = 0.0  # distance backed off since last settled in the band [m]
    robot: NDArray[np.float64] | None = None  # robot position at the last update [m]


class Equilibrium:
    """The equilibrium rule for one robot (see the module docstring and docs/filter.md).

    Args:
        rules: its settings. nu: command axes (2: unicycle vx, wz; 3: holonomic vx, vy, wz).
        min_vx: the profile's smallest vx [m/s] (<= 0): a back-off never reverses faster.
        dt: control period [s], the tick time step when the filter gets no time.
    """

    def __init__(self, rules: EquilibriumRules, nu: int, min_vx: float, dt: float) -> None:
        self.rules = rules
        self.nu = nu
        self.reverse = min(rules.back_off_speed, max(-float(min_vx), 0.0))
        self.tracks: dict[Hashable, _Track] = {}
        self._clock = TickClock(dt)

    def reset(self) -> None:
        """Forget every engaged person."""
        self.tracks.clear()
        self._clock.reset()

    # --- what the tick reads ------------------------------------------------------------------
    @property
    def held(self) -> set[Hashable]:
        """Ids the robot is settled in front of (holds still)."""
        return {pid for pid, track in self.tracks.items() if track.phase is Phase.SETTLED}

    @property
    def raised(self) -> frozenset[Hashable]:
        """Ids whose stop target is raised (none: a settled robot holds by its command)."""
        return frozenset()

    @property
    def at_rest(self) -> set[Hashable]:
        """Ids whose stop distance is the one standing (smoothed speed below standing_speed)."""
        limit = self.rules.standing_speed
        return {pid for pid, track in self.tracks.items() if _norm(track.velocity) < limit}

    def phase(self, pid: Hashable) -> Phase | None:
        """The phase with person ``pid`` (None: not engaged and considered)."""
        track = self.tracks.get(pid)
        return None if track is None else track.phase

    def reference(
        self, nominal: NDArray[np.float64], low: NDArray, high: NDArray, state: NDArray
    ) -> tuple[NDArray[np.float64], NDArray, NDArray]:
        """The command the QP tracks and the box of its vx (``low``, ``high`` from the
        no-reversal rule), from the ``nominal`` (nu,) and the robot's ``state`` (x, y, yaw):

        - backing off from a person: the translational part points away from their smoothed
          position at ``min(back_off_speed, back_off_gain * shortfall)``, and vx may reverse
          down to ``-back_off_speed`` (unless the nominal already moves away from them);
        - settled in front of a person: a translational part that approaches them is held (0);
        - otherwise the nominal and its box unchanged.
        """
        if not self.tracks:
            return nominal, low, high
        backing = [t for t in self.tracks.values() if t.phase is Phase.BACK_OFF]
        settled = [t for t in self.tracks.values() if t.phase is Phase.SETTLED]
        if not backing and not settled:
            return nominal, low, high
        c, s = math.cos(float(state[2])), math.sin(float(state[2]))
        lateral = float(nominal[1]) if self.nu == 3 else 0.0
        world = (c * nominal[0] - s * lateral, s * nominal[0] + c * lateral)
        for track in backing:  # a back-off from anyone comes first
            away, distance = _unit(state[:2] - track.position)
            if world[0] * away[0] + world[1] * away[1] > 0.0:
                continue  # the nominal already moves away from them
            shortfall = track.comfortable - distance
            speed = min(self.reverse, self.rules.back_off_gain * max(shortfall, 0.0))
            body = (c * away[0] + s * away[1], -s * away[0] + c * away[1])
            out = np.array(nominal, dtype=float)
            out[0] = speed * body[0]
            if self.nu == 3:
                out[1] = speed * body[1]
            low = np.array(low, dtype=float)
            low[0] = min(low[0], -self.reverse)
            return out, low, high
        for track in settled:
            towards, _ = _unit(track.position - state[:2])
            if world[0] * towards[0] + world[1] * towards[1] > 0.0:
                out = np.array(nominal, dtype=float)
                out[: self.nu - 1] = 0.0  # the translational axes
                return out, low, high
        return nominal, low, high

    # --- what the tick tells it -----------------------------------------------------------------
    def after_tick(
        self, t: float | None, state: NDArray, speed: float, engaged: Sequence[Engaged]
    ) -> None:
        """After a tick at time ``t`` [s] (None: one control period after the last), robot
        ``state`` (x, y, yaw) and translational ``speed`` [m/s]: smooth each engaged person's
        track and move their phase on."""
        now = self._clock.advance(t)
        if not engaged:  # nobody engaged and considered: nothing to remember
            self.tracks.clear()
            return
        rules = self.rules
        robot = np.array(state[:2], dtype=float)
        kept: dict[Hashable, _Track] = {}
        for person in engaged:
            track = self.tracks.get(person.id)
            position = np.array(person.position, dtype=float)
            velocity = np.array(person.velocity, dtype=float)
            if track is None:
                track = _Track(position, velocity, now, person.comfortable)
            else:
                step = max(now - track.t, 0.0)
                gain = 1.0 if rules.smoothing <= 0.0 else -math.expm1(-step / rules.smoothing)
                track.position += gain * (position - track.position)
                track.velocity += gain * (velocity - track.velocity)
                track.t, track.comfortable = now, person.comfortable
            moved = 0.0 if track.robot is None else _norm(robot - track.robot)
            track.robot = robot
            self._advance(track, _norm(robot - track.position), person.margin, speed, moved, now)
            kept[person.id] = track
        self.tracks = kept  # no longer engaged or considered: forgotten

    def _advance(
        self, track: _Track, distance: float, margin: float, speed: float, moved: float, now: float
    ) -> None:
        """One phase step at the smoothed ``distance`` [m] (robot to person)."""
        rules, band = self.rules, self.rules.deadband
        error = distance - track.comfortable
        if track.phase in (Phase.APPROACH, Phase.FOLLOW):
            # arrived: the plan has brought the robot to rest at its stop target, in the band
            if margin <= ARRIVAL_TOLERANCE and speed <= STILL_SPEED and error <= band:
                track.phase, track.beyond_since = Phase.SETTLED, None
                track.settled_at = distance
                if error >= -band:
                    track.backed = 0.0
        elif track.phase is Phase.BACK_OFF:
            track.backed += moved
            if error >= -ARRIVAL_TOLERANCE or track.backed >= rules.back_off_distance:
                track.phase, track.settled_at = Phase.SETTLED, distance
        elif error < -band:  # settled, and they came closer than the band
            track.beyond_since = None
            if self.reverse > 0.0 and track.backed < rules.back_off_distance:
                track.phase = Phase.BACK_OFF
        elif distance > max(track.settled_at, track.comfortable) + band:
            # settled, and they are farther than where it settled: follow after the dwell
            if track.beyond_since is None:
                track.beyond_since = now
            if now - track.beyond_since >= rules.dwell - 1e-9:  # (tick times add up)
                track.phase, track.beyond_since, track.backed = Phase.FOLLOW, None, 0.0
        else:
            track.beyond_since = None
            if error >= -band:
                track.backed = 0.0


def _norm(vector) -> float:
    return math.hypot(float(vector[0]), float(vector[1]))


def _unit(vector) -> tuple[tuple[float, float], float]:
    length = _norm(vector)
    if length < 1e-9:
        return (0.0, 0.0), length
    return (float(vector[0]) / length, float(vector[1]) / length), length


__all__ = [
    "ARRIVAL_HYSTERESIS",
    "ARRIVAL_TOLERANCE",
    "STILL_SPEED",
    "ArrivalHold",
    "Engaged",
    "Equilibrium",
    "EquilibriumRules",
    "Phase",
    "stop_distance",
]
