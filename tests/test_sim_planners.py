"""Nominal planners: go-to-goal (point or engaged person), waypoint follower."""

from __future__ import annotations

import math

import pytest

from safety_filter.sim import ENGAGED, GoToGoal, Observation, WaypointFollower
from safety_filter.types import Person, RobotState


def obs(robot: RobotState, people=()):
    return Observation(0.0, robot, tuple(people), 0.05)


def test_go_to_goal_unicycle_turns_before_driving():
    planner = GoToGoal((0.0, 5.0), cruise_speed=1.0)
    cmd = planner(obs(RobotState()))  # goal 90 degrees left
    assert cmd.vx == pytest.approx(0.0, abs=1e-12) and cmd.wz > 0 and cmd.vy == 0.0
    ahead = planner(obs(RobotState(yaw=math.pi / 2)))
    assert ahead.vx == pytest.approx(1.0) and ahead.wz == pytest.approx(0.0, abs=1e-12)


def test_go_to_goal_holonomic_translates_directly():
    cmd = GoToGoal((0.0, 5.0), cruise_speed=1.0, holonomic=True)(obs(RobotState()))
    assert cmd.vx == pytest.approx(0.0, abs=1e-12) and cmd.vy == pytest.approx(1.0)


def test_go_to_goal_slows_and_stops_at_goal():
    planner = GoToGoal((1.0, 0.0), cruise_speed=1.0, slow_radius=1.0, tolerance=0.1)
    assert planner(obs(RobotState((0.5, 0.0)))).vx == pytest.approx(0.5)
    assert planner(obs(RobotState((0.95, 0.0)))).vx == 0.0


def test_go_to_engaged_person_remembers_last_seen():
    planner = GoToGoal(ENGAGED, cruise_speed=0.8, slow_radius=0.0, tolerance=0.0)
    assert planner(obs(RobotState())).vx == 0.0  # nobody seen yet
    target = Person(1, (0.0, 4.0), engaged=True)
    other = Person(2, (4.0, 0.0))
    assert planner(obs(RobotState(), [other, target])).wz > 0
    # Engaged person not seen this tick: keep heading for where they were.
    assert planner(obs(RobotState(yaw=math.pi / 2), [other])).vx == pytest.approx(0.8)


def test_waypoint_follower_switches_waypoints():
    planner = WaypointFollower([(2.0, 0.0), (2.0, 2.0)], cruise_speed=1.0, switch_radius=0.5)
    assert planner(obs(RobotState())).vx == pytest.approx(1.0)
    assert planner.index == 0
    cmd = planner(obs(RobotState((1.8, 0.0))))
    assert planner.index == 1 and cmd.wz > 0
    assert planner(obs(RobotState((2.0, 1.98), math.pi / 2))).vx == 0.0  # final goal reached
