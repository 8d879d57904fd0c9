"""The tick's people as the per-tick function's input: the nearest K that matter, packed in slots.

:class:`PeopleSlots` pre-selects the people who may lie inside their public zone (an upper bound
of its boundary: Eq. 1 head-on, where the direction factor is largest, times phi^4, plus the
footprint's widest reach), keeps the nearest K in order of distance, and writes them into the
(K, len(PersonColumn)) input of :mod:`.model`; unused slots are far away and inactive. The
engaged person's stop target comes from the rubber-sheet model
(:func:`~.proxemics.personalization.stop_distance_terms`), applied to the safety distance
inside the per-tick function.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Collection, Hashable, Sequence

import numpy as np
from numpy.typing import NDArray

from .config import RobotProfile
from .groups import Group
from .proxemics.params import ProxemicParams
from .proxemics.personalization import RubberSheet, stop_distance_terms
from .proxemics.zones import direction_factor_abs, safety_distance_closing
from .types import Person

#: Distance of an empty slot's placeholder from the robot [m] (beyond any public zone).
EMPTY_SLOT_DISTANCE = 1e3


class PersonColumn(enum.IntEnum):
    """Columns of the per-tick function's person input (one row per slot), world frame."""

    X = 0  # position [m]
    Y = 1
    VX = 2  # velocity [m/s]
    VY = 3
    BODY_GIVEN = 4  # a body heading is given (0/1)
    BODY_HEADING = 5  # [rad]
    RADIUS = 6  # body radius max(r_p, r_bbox) [m]
    USED = 7  # the slot holds a person (0/1)
    ENGAGED = 8  # the robot is sent to this person (0/1)
    STOP_OFFSET = 9  # the stop target is max(offset + factor d_safety, ...) [m]
    STOP_FACTOR = 10  # [1]
    HOLDING = 11  # holding at the reached target (0/1; the target raised, :mod:`.arrival`)
    COMFORT_SCALE = 12  # habituation scale of the comfort terms (1: the paper's, .habituation)
    AT_REST = 13  # the stop distance is the one standing (0/1; the equilibrium rule, .arrival)


class TableColumn(enum.IntEnum):
    """Columns of :meth:`PeopleSlots.select`'s rows beyond a person's own columns of the person
    input (:class:`PersonColumn` X to ENGAGED, the same indices)."""

    DISTANCE = PersonColumn.ENGAGED + 1  # from the robot's reference point [m]
    SPEED = PersonColumn.ENGAGED + 2  # [m/s]
    HEADING = PersonColumn.ENGAGED + 3  # body heading [rad], NaN: unknown


#: A person's own columns of the person input: :class:`PersonColumn` X to ENGAGED.
OWN_COLUMNS = PersonColumn.ENGAGED + 1
#: Columns of :meth:`PeopleSlots.select`'s rows: the own columns, then :class:`TableColumn`.
ROW_COLUMNS = OWN_COLUMNS + len(TableColumn)

# The columns the hot paths index, as plain ints and slices (cheaper than enum lookups).
_MOTION = slice(int(PersonColumn.X), int(PersonColumn.VY) + 1)  # x, y, vx, vy
_POSITION = slice(int(PersonColumn.X), int(PersonColumn.Y) + 1)
_OWN = slice(0, int(OWN_COLUMNS))
_DISTANCE, _SPEED = int(TableColumn.DISTANCE), int(TableColumn.SPEED)
_DISTANCE_SPEED = slice(_DISTANCE, _SPEED + 1)
_ENGAGED = int(PersonColumn.ENGAGED)

_NOBODY: NDArray[np.int_] = np.zeros(0, dtype=int)
_NO_ROWS: NDArray[np.float64] = np.zeros((0, ROW_COLUMNS))
_NOBODY.flags.writeable = False
_NO_ROWS.flags.writeable = False


class GroupColumn(enum.IntEnum):
    """Columns of the per-tick function's group input (one row per group slot), world frame."""

    CX = 0  # centre of the keep-out disc now [m]
    CY = 1
    VX = 2  # its velocity [m/s]
    VY = 3
    RADIUS = 4  # its radius [m]
    USED = 5  # the slot holds a group to keep out of (0/1)


def engaged_stop_terms(
    person: Person,
    robot_position: NDArray[np.float64],
    params: ProxemicParams,
    model: RubberSheet | None = None,
) -> tuple[float, float]:
    """Where the robot stops for the engaged ``person``, as (offset [m], factor [1]) of
    :func:`~.proxemics.personalization.stop_distance_terms`: the rubber-sheet comfortable
    distance when the person's attributes allow it (or ``model``), else the middle of the
    physical-interaction zone (reference point to centroid). The per-tick function applies it
    to the safety distance and never stops inside it (:mod:`.model`).

    The robot's bearing is taken in the person's facing frame: their body heading, else their
    motion heading, else the person is assumed to face the robot (bearing 0).
    """
    dx = float(robot_position[0]) - person.position[0]
    dy = float(robot_position[1]) - person.position[1]
    facing = person.heading
    if facing is None and person.speed > params.heading_speed_threshold:
        facing = math.atan2(person.velocity[1], person.velocity[0])
    bearing = 0.0 if facing is None else math.atan2(dy, dx) - facing
    return stop_distance_terms(person, bearing, model=model, phi=params.phi, warn=False)


class PeopleSlots:
    """Selection and packing of the K person slots, for one (profile, params, K)."""

    def __init__(
        self,
        profile: RobotProfile,
        params: ProxemicParams,
        slots: int,
        stop_model: RubberSheet | None = None,
    ) -> None:
        self.params = params
        self.slots = slots
        self.stop_model = stop_model
        #: the footprint's widest reach beyond robot_size [m]
        self._reach = max(profile.footprint_radius - params.robot_size, 0.0)
        #: the direction factor head-on, k(0) [1]: where a person's zones reach farthest
        self._head_on = float(direction_factor_abs(0.0, params.f_lateral, params.f_rear))
        #: a person's row of the table but for their position and velocity: no body heading,
        #: radius r_p, used, not engaged
        self._row = np.zeros(ROW_COLUMNS)
        self._row[PersonColumn.RADIUS] = params.r_p
        self._row[PersonColumn.USED] = 1.0
        self._row[TableColumn.HEADING] = math.nan
        self._origin = np.zeros(4)  # (px, py, 0, 0): the robot's position [m], no velocity
        #: an empty slot's row, but for its position: inactive, radius r_p, comfort scale 1
        self._empty_slot = np.zeros(len(PersonColumn))
        self._empty_slot[PersonColumn.RADIUS] = params.r_p
        self._empty_slot[PersonColumn.COMFORT_SCALE] = 1.0

    def select(
        self, people: Sequence[Person], position: NDArray[np.float64]
    ) -> tuple[NDArray[np.int_], NDArray[np.float64]]:
        """Indices into ``people`` of the slots (nearest first) and their rows, in slot order:
        each person's own columns of the person input (:class:`PersonColumn` X to ENGAGED),
        then their distance, speed and body heading (:class:`TableColumn`)."""
        if not people:
            return _NOBODY, _NO_ROWS
        motion: list[float] = []  # x, y, vx, vy of everybody; one flat list converts fastest
        extend = motion.extend
        special = []  # who has a body heading, a bounding-box radius or is engaged: few
        for index, p in enumerate(people):
            extend(p.position)
            extend(p.velocity)
            if p.heading is not None or p.radius is not None or p.engaged:
                special.append(index)
        count, col = len(people), PersonColumn
        table = np.empty((count, ROW_COLUMNS))
        table[:] = self._row
        moving = np.array(motion).reshape(count, 4)
        table[:, _MOTION] = moving
        r_p = self.params.r_p
        r_min: float | NDArray[np.float64] = r_p  # max(r_p, r_bbox) of everybody
        for index in special:
            p = people[index]
            heading, radius = p.heading, p.radius
            row = table[index]
            if heading is not None:
                row[col.BODY_GIVEN] = 1.0
                row[col.BODY_HEADING] = row[TableColumn.HEADING] = heading
            if radius is not None and radius > r_p:
                row[col.RADIUS] = radius
                r_min = table[:, col.RADIUS]
            row[col.ENGAGED] = float(p.engaged)
        # distance and speed with one hypot: of (x - px, vx) and (y - py, vy)
        self._origin[:2] = position
        moving -= self._origin
        np.hypot(moving[:, 0::2], moving[:, 1::2], out=table[:, _DISTANCE_SPEED])
        distance, speed = table[:, _DISTANCE], table[:, _SPEED]
        head_on = safety_distance_closing(speed * self._head_on, r_min, self.params)
        candidates = (distance <= head_on * self.params.phi**4 + self._reach).nonzero()[0]
        chosen = candidates[distance[candidates].argsort(kind="stable")][: self.slots]
        return chosen, table[chosen]

    def pack(
        self,
        out: NDArray[np.float64],
        people: Sequence[Person],
        chosen: NDArray[np.int_],
        rows: NDArray[np.float64],
        position: NDArray[np.float64],
        holding: Collection[Hashable] = (),
        comfort_scale: Callable[[Hashable], float] | None = None,
        at_rest: Collection[Hashable] = (),
    ) -> None:
        """Write the slots into ``out`` (K, len(PersonColumn)) in full: ``chosen`` and ``rows``
        from :meth:`select`, ``holding`` the ids of engaged people whose stop target is raised
        (:class:`~.arrival.ArrivalHold`), ``comfort_scale`` each person's habituation scale by
        id (None: 1 for everybody), ``at_rest`` the ids of engaged people whose stop distance is
        the one standing (:class:`~.arrival.Equilibrium`)."""
        col, used = PersonColumn, len(chosen)
        out[:] = self._empty_slot
        out[:used, _OWN] = rows[:, _OWN]
        out[used:, _POSITION] = position + EMPTY_SLOT_DISTANCE
        if comfort_scale is not None:
            for row, index in enumerate(chosen.tolist()):
                out[row, col.COMFORT_SCALE] = comfort_scale(people[index].id)
        for slot in rows[:, _ENGAGED].nonzero()[0].tolist():
            person = people[chosen[slot]]
            offset, factor = engaged_stop_terms(person, position, self.params, self.stop_model)
            out[slot, col.STOP_OFFSET] = offset
            out[slot, col.STOP_FACTOR] = factor
            out[slot, col.HOLDING] = float(person.id in holding)
            out[slot, col.AT_REST] = float(person.id in at_rest)


def pack_groups(
    out: NDArray[np.float64], groups: Sequence[Group], position: NDArray[np.float64]
) -> list[Group]:
    """Write the nearest groups to keep out of into ``out`` (G, len(GroupColumn)) in full; returns
    the groups written, in slot order. A group that holds the engaged person is kept out of too:
    the robot approaches it as a unit, stopping at the engaged member's personalized distance or
    at the group's o-space boundary, whichever it meets first."""
    out[:] = 0.0
    if not groups:
        return []
    x, y = float(position[0]), float(position[1])
    kept = sorted(groups, key=lambda g: math.hypot(g.centre[0] - x, g.centre[1] - y))[: len(out)]
    # one assignment of every row, in GroupColumn order (CX, CY, VX, VY, RADIUS, USED)
    out[: len(kept)] = [(*g.centre, *g.velocity, g.radius, 1.0) for g in kept]
    return kept


__all__ = [
    "EMPTY_SLOT_DISTANCE",
    "PeopleSlots",
    "PersonColumn",
    "TableColumn",
    "engaged_stop_terms",
    "pack_groups",
]
