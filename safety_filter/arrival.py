"""Holding at a reached stop target: tracking noise must not ratchet the robot towards a person.

The plan approaches the engaged person while the margin to their stop target is positive and
never backs away when it is negative. With a noisy tracked position the margin crosses zero in
both directions at the target, so each positive sample lets the robot creep a little closer:
with 2 cm of position noise the Scout Mini crept 5-6 cm past its target within 20 s, onto the
safety requirement (where the monitor stops it). Once the robot has arrived (margin at most
:data:`ARRIVAL_TOLERANCE`, robot nearly still) it holds: the person's stop target is raised by
:data:`ARRIVAL_HYSTERESIS` until their distance exceeds that raised target (they stepped back),
then the robot approaches the normal target again. Safety does not depend on it: the braking
monitor checks the safety requirement on every tick.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable

#: Margin to the stop target [m] within which a still robot counts as arrived.
ARRIVAL_TOLERANCE = 0.02
#: How much the stop target is raised while holding [m] (about 5 standard deviations of a
#: 2 cm position noise).
ARRIVAL_HYSTERESIS = 0.10
#: Largest translational speed [m/s] of a robot that counts as still.
STILL_SPEED = 0.05


class ArrivalHold:
    """The engaged people the robot holds in front of (by id)."""

    def __init__(self) -> None:
        self.held: set[Hashable] = set()

    def reset(self) -> None:
        """Hold nobody."""
        self.held.clear()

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


__all__ = ["ARRIVAL_HYSTERESIS", "ARRIVAL_TOLERANCE", "STILL_SPEED", "ArrivalHold"]
