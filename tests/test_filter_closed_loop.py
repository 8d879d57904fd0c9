"""Closed loop with a tiny kinematic robot: it stops outside the safety distance of a standing
person it is driven at, within the physical-interaction zone when the person is engaged, and is
never trapped by someone who walked up to it (it may leave, never approach).

Distances are judged against the model (paper Eq. 1 and the robot's footprint, recomputed in
tests/model_oracle.py from the true poses), not against the filter's own diagnostics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from model_oracle import eq1_safety_distance, footprint_reach

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter

DT = 0.05
#: Solve-time limit [s]: what the filter decides must not depend on machine load (the default
#: 20 ms wall-clock limit flags late solves as stops on a busy machine, issue 14 item 1).
TIME_LIMIT = 10.0


def requirement(filt, pose, person_xy, closing=0.0):
    """Eq. 1 for a person closing in at ``closing`` plus the footprint beyond robot_size
    towards them, from the robot's true ``pose`` [m]."""
    profile = filt.profile
    bearing = math.atan2(person_xy[1] - pose[1], person_xy[0] - pose[0]) - pose[2]
    beyond = max(footprint_reach(profile, bearing) - profile.robot_size, 0.0)
    return eq1_safety_distance(closing, filt.params, profile.robot_size) + beyond


def run(robot, people, nominal, ticks=300, start=(0.0, 0.0, 0.0)):
    """Drive the robot with the filter's output; returns poses, outputs and results."""
    filt = SafetyFilter(FilterConfig(robot=robot, time_limit=TIME_LIMIT))
    pose = np.array(start, dtype=float)
    poses, results = [], []
    for k in range(ticks):
        body = filt.smoother.velocity
        vx, vy, w = (body[0], 0.0, body[1]) if filt.profile.nu == 2 else body
        c, s = math.cos(pose[2]), math.sin(pose[2])
        state = RobotState(tuple(pose[:2]), pose[2], (c * vx - s * vy, s * vx + c * vy), w)
        result = filt.step(nominal, state, people, t=k * DT)
        cmd = result.command
        mid = pose[2] + cmd.wz * DT / 2
        pose = pose + DT * np.array(
            [
                math.cos(mid) * cmd.vx - math.sin(mid) * cmd.vy,
                math.sin(mid) * cmd.vx + math.cos(mid) * cmd.vy,
                cmd.wz,
            ]
        )
        poses.append(pose.copy())
        results.append(result)
    run.filter = filt
    return np.array(poses), results


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
@pytest.mark.parametrize("offset", [0.0, 0.3])
def test_driven_at_a_standing_person_it_stops_outside_the_safety_distance(robot, offset):
    person = Person(1, (6.0, offset))
    poses, results = run(robot, [person], Command(1.2))
    distance = np.hypot(poses[:, 0] - 6.0, poses[:, 1] - offset)
    filt = run.filter
    d_safety = eq1_safety_distance(0.0, filt.params, filt.profile.robot_size)
    assert d_safety == pytest.approx(0.45 + {"go1": 0.15, "scout_mini": 0.20}[robot])
    required = np.array([requirement(filt, pose, (6.0, offset)) for pose in poses])
    assert distance.min() >= d_safety
    assert np.min(distance - required) >= -1e-6
    if offset == 0.0:
        assert abs(results[-1].command.vx) < 1e-3  # it has come to rest
    assert all(r.status != "invalid_input" for r in results)


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_engaged_person_robot_stops_in_the_physical_interaction_zone(robot):
    person = Person(1, (6.0, 0.0), engaged=True)
    poses, results = run(robot, [person], Command(1.2))
    final = math.hypot(poses[-1, 0] - 6.0, poses[-1, 1])
    d_safety = eq1_safety_distance(0.0, run.filter.params, run.filter.profile.robot_size)
    phi = (1 + math.sqrt(5)) / 2
    assert d_safety < final <= d_safety * phi  # the physical-interaction zone (Eq. 2)
    assert results[-1].diagnostics["people"][0]["zone"] == "physical_interaction"
    assert abs(results[-1].command.vx) < 1e-3


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_noisy_positions_at_the_stop_target_never_trip_an_emergency_stop(robot):
    """The tracked position of an engaged standing person jitters (2 cm): the robot still
    settles in the physical-interaction zone, without a flagged stop (the monitor checks the
    safety requirement, the stop target is the plan's), and never inside the safety distance."""
    rng = np.random.default_rng(3)
    filt = SafetyFilter(FilterConfig(robot=robot, time_limit=TIME_LIMIT))
    pose, statuses, distances = np.zeros(3), [], []
    for k in range(400):
        body = filt.smoother.velocity
        vx, vy, w = (body[0], 0.0, body[1]) if filt.profile.nu == 2 else body
        seen = Person(1, tuple(np.array([6.0, 0.0]) + rng.normal(0.0, 0.02, 2)), engaged=True)
        state = RobotState(tuple(pose[:2]), pose[2], (vx, vy), w)
        result = filt.step(Command(1.0), state, [seen], t=k * DT)
        pose += DT * np.array([result.command.vx, result.command.vy, 0.0])
        statuses.append(str(result.status))
        distances.append(math.hypot(pose[0] - 6.0, pose[1]))
    d_safety = eq1_safety_distance(0.0, filt.params, filt.profile.robot_size)
    phi = (1 + math.sqrt(5)) / 2
    assert "stop" not in statuses
    assert min(distances) > d_safety + 0.05  # the 2 cm noise never pushed it near the edge
    assert d_safety < distances[-1] <= d_safety * phi


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_person_inside_the_robot_never_approaches_and_can_leave(robot):
    person = Person(1, (0.4, 0.0))  # walked up to the robot: well inside the safety distance
    # commanded towards the person: it must not move closer
    poses, results = run(robot, [person], Command(0.8), ticks=40)
    distance = np.hypot(poses[:, 0] - 0.4, poses[:, 1])
    assert np.all(distance >= 0.4 - 1e-9)
    assert all(r.command.vx <= 1e-9 for r in results)
    # commanded away: it is not trapped
    poses, results = run(robot, [person], Command(-0.5), ticks=60)
    assert math.hypot(poses[-1, 0] - 0.4, poses[-1, 1]) > 0.4 + 0.5
    assert results[-1].status in ("constrained", "free")


def test_person_crossing_in_front_of_the_go1_is_never_reached():
    person_start = np.array([3.0, -3.0])
    velocity = np.array([0.0, 1.0])
    filt = SafetyFilter(FilterConfig(robot="go1", time_limit=TIME_LIMIT))
    pose = np.zeros(3)
    min_gap = math.inf
    for k in range(200):
        q = person_start + velocity * k * DT
        body = filt.smoother.velocity
        state = RobotState(tuple(pose[:2]), pose[2], (body[0], body[1]), body[2])
        result = filt.step(Command(1.0), state, [Person(1, tuple(q), tuple(velocity))], t=k * DT)
        cmd = result.command
        pose = pose + DT * np.array([cmd.vx, cmd.vy, cmd.wz])  # yaw stays ~0: world = body
        min_gap = min(min_gap, math.hypot(*(q - pose[:2])))
    # never inside the body radius plus the robot's front (the moving person's zone may be
    # entered by the person walking into it; the robot then brakes)
    assert min_gap >= 0.45 + 0.15 - 1e-6


def test_person_walking_at_the_go1_is_never_approached_inside_the_safety_distance():
    """A person walking straight at the robot consumes the margin while the robot brakes: the
    braking bound must leave room for their travel (the robot is at rest, or backing away, by the
    time they reach the safety distance)."""
    from safety_filter.sim import ConstantVelocity, GoToGoal, Simulation, make_filter

    metrics = (
        Simulation(
            make_filter("go1"),
            robot=RobotState(),
            people=[ConstantVelocity(1, (12.0, 0.0), (-1.4, 0.0))],
            planner=GoToGoal((12.0, 0.0), 1.0, True),
            duration=6.0,
        )
        .run()
        .metrics
    )
    assert metrics.ticks_inside_safety_moving_towards == 0


@pytest.mark.parametrize("robot", ["go1", "scout_mini"])
def test_person_overtaking_close_beside_is_never_approached_once_ahead(robot):
    """A person walks past the robot from behind, 0.25 m to its left, faster than it drives: their
    bearing sweeps from behind to ahead within the robot's stop. The braking rows must cover the
    bearings they take meanwhile, so the robot never moves towards them while they are inside
    its required distance (margin <= 0), in particular once they are ahead."""
    filt = SafetyFilter(FilterConfig(robot=robot, time_limit=TIME_LIMIT))
    velocity = np.array([1.5, 0.0])
    start = np.array([-2.0, 0.25])
    pose = np.zeros(3)
    worst = -math.inf
    for k in range(100):
        q = start + velocity * k * DT
        body = filt.smoother.velocity
        vx, vy, w = (body[0], 0.0, body[1]) if filt.profile.nu == 2 else body
        c, s = math.cos(pose[2]), math.sin(pose[2])
        world = np.array([c * vx - s * vy, s * vx + c * vy])
        state = RobotState(tuple(pose[:2]), pose[2], tuple(world), w)
        offset = q - pose[:2]
        result = filt.step(Command(0.8), state, [Person(1, tuple(q), tuple(velocity))], t=k * DT)
        closing = max(-float(velocity @ offset) / float(np.linalg.norm(offset)), 0.0)
        if np.linalg.norm(offset) <= requirement(filt, pose, q, closing):
            worst = max(worst, float(world @ offset) / float(np.linalg.norm(offset)))
        cmd = result.command
        mid = pose[2] + cmd.wz * DT / 2
        pose = pose + DT * np.array(
            [
                math.cos(mid) * cmd.vx - math.sin(mid) * cmd.vy,
                math.sin(mid) * cmd.vx + math.cos(mid) * cmd.vy,
                cmd.wz,
            ]
        )
    assert worst > -math.inf  # they were inside the requirement on some ticks
    assert worst <= 0.02  # m/s towards the person while they are inside
