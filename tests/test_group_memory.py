"""GroupMemory: a group the detector stops reporting is kept out of for GroupRules.hold."""

from __future__ import annotations

import pytest

from safety_filter.group_memory import GroupMemory
from safety_filter.groups import Group

TALK = Group("conversation", (1, 2, 3), (4.0, 0.0), 0.5)
PAIR = Group("conversation", (1, 2), (4.1, 0.2), 0.4)
WALK = Group("walking", (7, 8), (0.0, 2.0), 0.2, velocity=(1.0, -0.5))


def test_a_missed_group_is_kept_as_last_reported_until_the_hold_ends():
    memory = GroupMemory(hold=0.5, dt=0.05)
    assert memory.update(0.0, [TALK]) == [TALK]
    assert memory.update(0.25, []) == [TALK]
    assert memory.update(0.5, []) == [TALK]  # exactly the hold: still kept
    assert memory.update(0.55, []) == []
    assert memory.update(0.6, []) == []  # forgotten, not revived


def test_a_reported_group_restarts_its_hold_and_is_listed_once():
    memory = GroupMemory(hold=0.5, dt=0.05)
    memory.update(0.0, [TALK])
    assert memory.update(0.4, [TALK]) == [TALK]
    assert memory.update(0.85, []) == [TALK]


def test_a_group_that_loses_a_member_is_a_new_group_kept_beside_the_old_one():
    memory = GroupMemory(hold=0.5, dt=0.05)
    memory.update(0.0, [TALK])
    assert memory.update(0.05, [PAIR]) == [PAIR, TALK]
    assert memory.update(0.6, [PAIR]) == [PAIR]


def test_a_held_walking_group_moves_on_with_its_velocity():
    memory = GroupMemory(hold=0.5, dt=0.05)
    memory.update(1.0, [WALK])
    (held,) = memory.update(1.4, [])
    assert held.centre == pytest.approx((0.4, 1.8))
    assert (held.members, held.radius, held.velocity) == (WALK.members, 0.2, (1.0, -0.5))


def test_untimed_ticks_count_control_periods_and_reset_forgets():
    memory = GroupMemory(hold=0.1, dt=0.05)
    memory.update(None, [TALK])
    assert memory.update(None, []) == [TALK]
    assert memory.update(None, []) == [TALK]
    assert memory.update(None, []) == []
    memory.update(None, [TALK])
    memory.reset()
    assert memory.update(None, []) == []


def test_no_hold_keeps_only_this_ticks_groups():
    memory = GroupMemory(hold=0.0, dt=0.05)
    memory.update(0.0, [TALK])
    assert memory.update(0.05, []) == []


def test_the_filter_keeps_a_pair_out_of_when_one_member_is_left_in_view():
    """With one person in the slots the filter runs no group search, but the memory still ages
    and keeps the pair it saw a tick ago (moved on with its velocity) until the hold ends."""
    from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter

    filt = SafetyFilter(FilterConfig(robot="scout_mini", native="off", track_hold=0.0))
    robot = RobotState((0.0, 0.0), 0.0, (0.0, 0.0), 0.0)
    pair = [Person(1, (3.0, 0.4), (-1.0, 0.0)), Person(2, (3.0, -0.4), (-1.0, 0.0))]

    def groups(people, t):
        found = filt.step(Command(0.5), robot, people, t=t).diagnostics["groups"]
        return [(g["kind"], g["members"], g["centre"]) for g in found]

    assert groups(pair, 0.0) == [("walking", [1, 2], [3.0, 0.0])]
    assert groups(pair[:1], 0.05) == [("walking", [1, 2], [pytest.approx(2.95), 0.0])]
    assert groups(pair[:1], 0.6) == []  # 0.6 s after it was last seen: past the 0.5 s hold
