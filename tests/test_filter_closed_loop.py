"""Closed loop with a tiny kinematic robot: it stops outside the safety distance of a standing
person it is driven at, within the physical-interaction zone when the person is engaged, and is
never trapped by someone who walked up to it (it may leave, never approach)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter

DT = 0.05


def run(robot, people, nominal, ticks=300, start=(0.0, 0.0, 0.0)):
    """Drive the robot with the filter's output; returns poses, outputs and results."""
    filt = SafetyFilter(FilterConfig(robot=robot))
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
    return np.array(poses), results


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
@pytest.mark.parametrize("offset", [0.0, 0.3])
def test_driven_at_a_standing_person_it_stops_outside_the_safety_distance(robot, offset):
    person = Person(1, (6.0, offset))
    poses, results = run(robot, [person], Command(1.2))
    distance = np.hypot(poses[:, 0] - 6.0, poses[:, 1] - offset)
    d_safety = results[-1].diagnostics["people"][0]["d_safety"]
    required = min(
        r.diagnostics["people"][0]["required"] for r in results if r.diagnostics["people"]
    )
    assert distance.min() >= d_safety
    assert distance.min() >= required - 1e-6
    if offset == 0.0:
        assert abs(results[-1].command.vx) < 1e-3  # it has come to rest
    assert all(r.status != "invalid_input" for r in results)


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_engaged_person_robot_stops_in_the_physical_interaction_zone(robot):
    person = Person(1, (6.0, 0.0), engaged=True)
    poses, results = run(robot, [person], Command(1.2))
    final = math.hypot(poses[-1, 0] - 6.0, poses[-1, 1])
    diag = results[-1].diagnostics["people"][0]
    phi = (1 + math.sqrt(5)) / 2
    assert diag["d_safety"] < final <= diag["d_safety"] * phi
    assert diag["zone"] == "physical_interaction"
    assert abs(results[-1].command.vx) < 1e-3


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_noisy_positions_at_the_stop_target_never_trip_an_emergency_stop(robot):
    """The tracked position of an engaged standing person jitters (2 cm): the robot still
    settles in the physical-interaction zone, without a flagged stop (the monitor checks the
    safety requirement, the stop target is the plan's), and never inside the safety distance."""
    rng = np.random.default_rng(3)
    filt = SafetyFilter(FilterConfig(robot=robot))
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
    diag = result.diagnostics["people"][0]
    phi = (1 + math.sqrt(5)) / 2
    assert "stop" not in statuses
    assert min(distances) > diag["d_safety"]
    assert diag["d_safety"] < distances[-1] <= diag["d_safety"] * phi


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
    filt = SafetyFilter(FilterConfig(robot="go1"))
    pose = np.zeros(3)
    min_gap = math.inf
    for k in range(200):
        q = person_start + velocity * k * DT
        body = filt.smoother.velocity
        state = RobotState(tuple(pose[:2]), pose[2], (body[0], body[1]), body[2])
        result = filt.step(Command(1.0), state, [Person(1, tuple(q), tuple(velocity))], t=k * DT)
        cmd = result.command
        pose = pose + DT * np.array([cmd.vx, cmd.vy, cmd.wz])  # yaw stays ~0: world = body
        diag = result.diagnostics["people"]
        if diag:
            min_gap = min(min_gap, math.hypot(*(q - pose[:2])) - diag[0]["d_safety"] + 0.45 + 0.15)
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
    filt = SafetyFilter(FilterConfig(robot=robot))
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
        inside = [p for p in result.diagnostics["people"] if p["margin"] <= 0.0]
        if inside:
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
    assert worst <= 0.02  # m/s towards the person while they are inside
