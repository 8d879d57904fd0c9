"""The robot never drives through a group: the group-space rows, closed loop in the scenarios."""

from __future__ import annotations

import math

import numpy as np
import pytest

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter
from safety_filter.config import RobotProfile
from safety_filter.groups import find_groups
from safety_filter.sim.scenarios import run_scenario


def _deepest_entry(log, robot: str) -> float:
    """Smallest distance [m] from the robot's footprint (its farthest corner around the
    reference point) to any detected group's keep-out disc over the run (< 0: inside)."""
    reach = max(math.hypot(*c) for c in RobotProfile.preset(robot).footprint_corners)
    worst = math.inf
    for tick in log.ticks:
        people = [
            Person(p["id"], (p["x"], p["y"]), (p["vx"], p["vy"]), p["heading"])
            for p in tick["people"]
        ]
        x, y = tick["robot"]["x"], tick["robot"]["y"]
        for group in find_groups(people):
            gap = math.hypot(x - group.centre[0], y - group.centre[1]) - group.radius - reach
            worst = min(worst, gap)
    return worst


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_the_robot_never_enters_a_conversations_o_space(robot):
    """Three people talking on the robot's path with 1.2 m between their bodies: wide enough
    for the separation rows alone (the robot enters the o-space without the group rows), never
    entered with them."""
    with_groups = run_scenario("conversation", robot=robot, duration=15.0, settle=False)
    assert _deepest_entry(with_groups.log, robot) >= -1e-6
    assert with_groups.metrics.min_separation > 0.0
    config = FilterConfig(robot=robot, time_limit=None, groups=None)
    without = run_scenario("conversation", robot=robot, duration=15.0, config=config, settle=False)
    assert _deepest_entry(without.log, robot) < -0.2


def test_groups_are_kept_out_of_and_can_be_turned_off():
    people = [
        Person(1, (3.0, 0.6), heading=-math.pi / 2),
        Person(2, (3.0, -0.6), heading=math.pi / 2, engaged=True),  # an engaged group too
    ]
    safety = SafetyFilter(FilterConfig(time_limit=None))
    result = safety.step(Command(0.8), RobotState(), people, t=0.0)
    assert [g["members"] for g in result.diagnostics["groups"]] == [[1, 2]]
    rows = safety.model.slices["group_space"]
    assert np.any(safety.last_problem.h[rows] < 1e5)  # a real row
    off = SafetyFilter(FilterConfig(time_limit=None, groups=None))
    empty = off.model.slices["group_space"]
    assert empty.start == empty.stop


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_an_engaged_group_is_approached_as_a_unit(robot):
    """Sent to the member across the o-space: the robot stops at the group's boundary (never
    inside the o-space), not at the member's personalized distance through the gap."""
    with_groups = run_scenario("approach-group", robot=robot)
    assert _deepest_entry(with_groups.log, robot) >= -1e-6
    config = FilterConfig(robot=robot, time_limit=None, groups=None)
    without = run_scenario("approach-group", robot=robot, config=config)
    assert _deepest_entry(without.log, robot) < -0.2


def test_walking_group_scenario_overtakes_around_the_pair():
    """The pair 1.0 m apart: the robot passes around them, far from the space between."""
    result = run_scenario("walking-group", robot="scout_mini")  # ends once settled at the goal
    assert _deepest_entry(result.log, "scout_mini") > 0.5
    assert result.metrics.min_separation > 0.5


def _noisy_approach(robot: str, config: FilterConfig, seed: int):
    """approach-group seen through the step scenarios' 5 cm / 0.15 m/s tracker noise, 25 s."""
    from safety_filter.sim.perception import PerceptionSettings, default_latency
    from safety_filter.sim.scenarios import STEP_NOISE

    latency = default_latency(config.profile.t1, config.dt)
    perception = PerceptionSettings(latency, *STEP_NOISE)
    return run_scenario(
        "approach-group",
        robot=robot,
        seed=seed,
        duration=25.0,
        config=config,
        perception=perception,
        settle=False,
    )


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_tracker_noise_does_not_let_a_slow_approach_creep_into_the_o_space(robot):
    """With the facing rule off (nothing else holds the robot at the boundary) and 5 cm of
    tracker noise, the detected disc jumps and the group is missed on some ticks. The rows of a
    robot already inside the detected disc keep it from going deeper, and GroupMemory keeps a
    missed group: the robot stays within the detection's own noise of the true o-space
    (it went 0.23-0.42 m in when violated rows were dropped and missed groups forgotten)."""
    config = FilterConfig(robot=robot, time_limit=None, facing=None)
    result = _noisy_approach(robot, config, seed=0)
    assert _deepest_entry(result.log, robot) >= -0.10
    assert result.metrics.min_separation > 0.0


def test_pack_groups_writes_the_nearest_groups_by_column():
    """pack_groups keeps the nearest len(out) groups, nearest first, each row in GroupColumn
    order, and zeroes the slots it does not use."""
    from safety_filter.groups import Group
    from safety_filter.people import GroupColumn, pack_groups

    far = Group("walking", (1, 2), (9.0, 0.0), 0.4, (0.5, -0.25))
    near = Group("conversation", (3, 4, 5), (2.0, 1.0), 0.6)
    middle = Group("walking", (6, 7), (0.0, -5.0), 0.3, (0.0, 1.0))
    out = np.full((2, len(GroupColumn)), 7.0)
    kept = pack_groups(out, [far, near, middle], np.array([1.0, 1.0]))
    assert kept == [near, middle]
    col = GroupColumn
    for row, group in zip(out, kept, strict=True):
        assert (row[col.CX], row[col.CY]) == group.centre
        assert (row[col.VX], row[col.VY]) == group.velocity
        assert row[col.RADIUS] == group.radius and row[col.USED] == 1.0
    wide = np.full((4, len(GroupColumn)), 7.0)
    pack_groups(wide, [far], np.zeros(2))
    assert (wide[1:] == 0.0).all() and wide[0, col.USED] == 1.0
