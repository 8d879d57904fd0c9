"""The robot at an engaged group's boundary turns in place to face the group's o-space centre.

Kendon's F-formation (A. Kendon, *Conducting Interaction*, Cambridge University Press 1990,
chapter 7): the members of a conversation orient their bodies towards a shared space, the
o-space, and whoever joins takes a place on its rim facing into it. The filter approaches a
group that holds the engaged person as a unit and stops at its boundary (docs/groups.md
section 6); this rule, :class:`Facing` (``FilterConfig.facing``, docs/filter.md section 11),
then turns the robot in place until it faces the group's o-space centre:

- it applies while the robot is at rest (translational speed at most
  :data:`~.arrival.STILL_SPEED`) with its footprint within :attr:`FacingRules.boundary` of
  the o-space disc of a conversational group that holds the engaged person, and while the command
  it tracks does not lead away from the group (a translation pointing away from the centre or
  across passes unchanged: the planner is sending the robot elsewhere);
- there the robot holds still and turns in place: the command's translation is 0, its yaw
  rate ``sign(e) min(max_yaw_rate, gain |e|)`` for the heading error ``e`` to the smoothed
  centre while turning and 0 otherwise; a turn starts when ``|e|`` exceeds
  :attr:`FacingRules.deadband` and ends once it is within half of it, so neither the
  tracker's noise nor the planner's own heading controller turns (or moves) a robot that
  faces the group.

It is updated after a tick's groups are found and acts from the next tick, like the rules of
:mod:`.arrival`; it reads only the groups, the robot's state and the tick time (never the wall
clock). It adds no translation and safety does not depend on it: the QP with its hard rows, the
braking monitor and the shaping apply to the turn like to any other command.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .arrival import STILL_SPEED
from .groups import Group
from .rules import TickClock, check_ranges

#: A reported centre farther than this [m] from the remembered one is a different group: the
#: smoothing starts again from it.
NEW_GROUP_DISTANCE = 0.5


@dataclass(frozen=True)
class FacingRules:
    """Settings of the facing rule (:class:`Facing`, docs/filter.md section 11), SI units.

    Attributes:
        max_yaw_rate: largest yaw rate [rad/s] of the turn (0.5: a quarter turn in about 3 s, a
            calm turn next to people; the QP's limits near people are lower bounds on it).
        gain: the turn's yaw rate is ``min(max_yaw_rate, gain * |error|)`` for the heading error
            [rad] to the o-space centre [1/s] (2.0: the last quarter of a radian slows down).
        deadband: the largest heading error [rad] at which the robot counts as facing the
            centre: a turn starts beyond it and ends within half of it (0.10: 5.7 degrees, over
            15 standard deviations of the smoothed centre's bearing under 5 cm tracker noise).
        smoothing: time constant [s] of the first-order low-pass of the o-space centre and
            radius the rule reads (0: the detector's). 1.0: a conversation's o-space stands
            still, but under 5 cm of tracker noise the detector's centre has a standard
            deviation of 6-7 cm per axis and jumps by up to 0.35 m from tick to tick (noise
            drops a member: a pair's centre instead of the three's); smoothed, 6-9 mm, a
            bearing standard deviation of 0.2-0.4 degrees from where the robot stands.
        boundary: the robot is at the group's boundary while its footprint is within this [m]
            of the o-space disc (1.0: the members' ring, the p-space, two body radii of
            :attr:`~.groups.GroupRules.body_radius` wide, and as much again outside it, where
            a member's safety distance or the engaged member's personalized distance stops the
            robot first: 0.36-0.42 m in scenario ``approach-group-near``, up to 0.63 m under
            5 cm of tracker noise).
    """

    max_yaw_rate: float = 0.5
    gain: float = 2.0
    deadband: float = 0.10
    smoothing: float = 1.0
    boundary: float = 1.0

    def __post_init__(self) -> None:
        bounds = {
            "max_yaw_rate": (0.0, 4.0),
            "gain": (0.0, 20.0),
            "deadband": (0.0, 0.5),
            "smoothing": (0.0, 5.0),
            "boundary": (0.0, 3.0),
        }
        check_ranges(self, bounds, positive=("max_yaw_rate", "gain", "deadband"))


class Facing:
    """The facing rule for one robot (see the module docstring and docs/filter.md).

    Args:
        rules: its settings. nu: command axes (2: unicycle vx, wz; 3: holonomic vx, vy, wz).
        reach: the footprint's farthest corner from the reference point [m] (as the group rows).
        dt: control period [s], the tick time step when the filter gets no time.
    """

    def __init__(self, rules: FacingRules, nu: int, reach: float, dt: float) -> None:
        self.rules = rules
        self.nu = nu
        self.reach = float(reach)
        self._clock = TickClock(dt)
        self.reset()

    def reset(self) -> None:
        """Forget the group."""
        self.centre: tuple[float, float] | None = None  # smoothed o-space centre (x, y) [m]
        self.radius = 0.0  # its smoothed o-space radius [m]
        self.ready = False  # at rest at the group's boundary: the rule sets the command
        self.turning = False  # turning towards the centre
        self._clock.reset()

    def error(self, state: NDArray) -> float:
        """Heading error [rad] in (-pi, pi] from the robot ``state`` (x, y, yaw) to the centre."""
        assert self.centre is not None
        x, y, yaw = state.tolist()
        bearing = math.atan2(self.centre[1] - y, self.centre[0] - x)
        return math.remainder(bearing - yaw, math.tau)

    def reference(
        self, reference: NDArray[np.float64], state: NDArray
    ) -> tuple[NDArray[np.float64], bool]:
        """The command the QP tracks from ``reference`` (nu,) and the robot ``state`` (x, y,
        yaw), and whether the rule replaced it: at rest at the group's boundary, a
        ``reference`` that does not lead away from the group is replaced by the turn in place
        (no translation; the turn's yaw rate, 0 between turns); otherwise ``reference``
        unchanged."""
        if not self.ready or self.centre is None:
            return reference, False
        x, y, yaw = state.tolist()
        forward = float(reference[0])
        lateral = float(reference[1]) if self.nu == 3 else 0.0
        c, s = math.cos(yaw), math.sin(yaw)
        world = (c * forward - s * lateral, s * forward + c * lateral)
        if world != (0.0, 0.0):
            towards = (self.centre[0] - x, self.centre[1] - y)
            if world[0] * towards[0] + world[1] * towards[1] <= 0.0:
                return reference, False  # the planner leads away from the group
        out = np.zeros(self.nu)
        if self.turning:
            error = self.error(state)
            rate = min(self.rules.max_yaw_rate, self.rules.gain * abs(error))
            out[-1] = math.copysign(rate, error)
        return out, True

    def after_tick(
        self, t: float | None, state: NDArray, speed: float, groups: Sequence[Group]
    ) -> None:
        """After a tick at time ``t`` [s] (None: one control period after the last), robot
        ``state`` (x, y, yaw), translational ``speed`` [m/s] and the tick's ``groups``: smooth
        the nearest engaged conversation's centre, decide whether the rule applies and whether
        the robot turns."""
        previous = self._clock.last
        now = self._clock.advance(t)
        step = 0.0 if previous is None else max(now - previous, 0.0)
        x, y = float(state[0]), float(state[1])
        engaged = [g for g in groups if g.engaged and g.kind == "conversation"]
        if engaged:
            group = min(engaged, key=lambda g: math.hypot(g.centre[0] - x, g.centre[1] - y))
            cx, cy = group.centre
            old = self.centre
            if old is None or math.hypot(cx - old[0], cy - old[1]) > NEW_GROUP_DISTANCE:
                self.centre, self.radius = (cx, cy), group.radius
            else:
                tau = self.rules.smoothing
                gain = 1.0 if tau <= 0.0 else -math.expm1(-step / tau)
                self.centre = (old[0] + gain * (cx - old[0]), old[1] + gain * (cy - old[1]))
                self.radius += gain * (group.radius - self.radius)
        else:  # gone (the filter's group memory already keeps a group missed for a moment)
            self.centre = None
        self.ready = False
        if self.centre is not None:
            distance = math.hypot(self.centre[0] - x, self.centre[1] - y)
            gap = distance - self.radius - self.reach
            self.ready = speed <= STILL_SPEED and gap <= self.rules.boundary
        if not self.ready:
            self.turning = False
            return
        error = abs(self.error(state))
        if error > self.rules.deadband:
            self.turning = True
        elif error <= self.rules.deadband / 2:
            self.turning = False


__all__ = ["NEW_GROUP_DISTANCE", "Facing", "FacingRules"]
