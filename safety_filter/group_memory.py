"""The groups kept out of: each tick's detected groups, and those detected shortly before.

Group detection (:func:`~safety_filter.groups.find_groups`) reads one tick's tracks. Under tracker
noise a group can fail its test on a tick (a member's vote lands outside the o-space, a walker's
speed differs for a moment), and on that tick its keep-out rows would be gone: a slow approach
then creeps into the o-space one tick at a time. :class:`GroupMemory` keeps every group for
:attr:`~safety_filter.groups.GroupRules.hold` seconds after the detector last reported it
(docs/groups.md section 6):

- a group is identified by its kind and its members' ids; one reported again replaces the one
  remembered;
- a remembered group that is not reported on this tick is kept, as last reported, a walking one
  moved on with its velocity, until ``hold`` has passed since it was last reported;
- a group that loses or gains a member is a new group; the old one is kept beside it until its
  hold ends (the union of the two discs is kept out: never less than either).

It depends only on the tick time (or the count of ticks), never the wall clock.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from .groups import Group
from .rules import TickClock

#: A group's identity: (kind, member ids).
_Key = tuple[str, tuple[int | str, ...]]


class GroupMemory:
    """The groups reported within the last ``hold`` seconds.

    Args:
        hold: how long [s] a group the detector no longer reports is kept (0: this tick's only).
        dt: control period [s], the time step of ticks that come without a time.
    """

    def __init__(self, hold: float, dt: float) -> None:
        self.hold = float(hold)
        self._seen: dict[_Key, tuple[float, Group]] = {}
        self._clock = TickClock(dt)

    def reset(self) -> None:
        """Forget every group."""
        self._seen.clear()
        self._clock.reset()

    def update(self, t: float | None, found: Sequence[Group]) -> list[Group]:
        """This tick's ``found`` groups at time ``t`` [s] (None: one period after the last
        tick), then the remembered ones not among them (in the order first reported), each as
        last reported; a walking group's centre moved on by its velocity since then."""
        now = self._clock.advance(t)
        for group in found:
            self._seen[(group.kind, group.members)] = (now, group)
        reported = {(group.kind, group.members) for group in found}
        kept = list(found)
        for key, (seen, group) in list(self._seen.items()):
            age = now - seen
            if age > self.hold + 1e-9:  # (tick times add up)
                del self._seen[key]
            elif key not in reported:
                vx, vy = group.velocity
                centre = (group.centre[0] + vx * age, group.centre[1] + vy * age)
                kept.append(replace(group, centre=centre))
        return kept


__all__ = ["GroupMemory"]
