"""The filter judged by the tests' own oracle (tests/model_oracle.py), never by its diagnostics.

A tiny closed loop: the robot executes every command exactly, people walk with constant
velocity, the filter is given the true states. On every tick that is not a flagged emergency
stop, braking now (ruckig, reaction time t1) must leave the robot outside each person's Eq. 1
requirement (closing speed included) plus its footprint; and the robot never touches anyone.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from model_oracle import body_to_world, braking_shortfall, eq1_safety_distance

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter

DT = 0.05
ROBOTS = ["scout_mini", "go1"]


def closed_loop(robot, people, nominal, *, speed=0.0, ticks=120, appear=0):
    """Run the loop; ``people`` (Person at t = 0, walking with their velocity), seen from tick
    ``appear`` on (before: nobody). Returns (filter, worst oracle shortfall [m] over the
    non-stop ticks, smallest distance to a person [m], statuses)."""
    filt = SafetyFilter(FilterConfig(robot=robot))
    profile, params = filt.profile, filt.params
    nu = profile.nu
    pose = np.zeros(3)
    velocity = np.array([speed, 0.0])  # world frame, heading along x
    yaw_rate = 0.0
    worst, closest, statuses = -math.inf, math.inf, []
    for k in range(ticks):
        t = k * DT
        true = [
            Person(
                p.id,
                (p.position[0] + p.velocity[0] * t, p.position[1] + p.velocity[1] * t),
                p.velocity,
                radius=p.radius,
                engaged=p.engaged,
            )
            for p in people
        ]
        state = RobotState(tuple(pose[:2]), pose[2], tuple(velocity), yaw_rate)
        seen = true if k >= appear else []
        result = filt.step(nominal, state, seen, t=t)
        statuses.append(str(result.status))
        command = np.array(result.command.as_tuple())
        command = command[[0, 2]] if nu == 2 else command
        velocity = body_to_world(command, pose[2], nu)
        accel = body_to_world(filt.smoother.acceleration, pose[2], nu)
        if result.status != "stop":
            for person in seen:
                worst = max(
                    worst, braking_shortfall(profile, params, pose, velocity, accel, person)
                )
        for person in true:
            closest = min(closest, math.dist(person.position, pose[:2]))
        yaw_rate = float(command[-1])
        mid = pose[2] + yaw_rate * DT / 2
        body = body_to_world(command, mid, nu)
        pose = pose + DT * np.array([body[0], body[1], yaw_rate])
    return filt, worst, closest, statuses


@pytest.mark.parametrize("robot", ROBOTS)
def test_person_walking_head_on_at_the_robot(robot):
    """Closing speed 1.2 m/s: the braking requirement must budget the person's travel."""
    person = Person(1, (7.0, 0.0), (-1.2, 0.0))
    _, worst, _, statuses = closed_loop(robot, [person], Command(1.2), speed=1.0, ticks=60)
    assert worst <= 1e-6, worst
    assert statuses.count("stop") < len(statuses) // 4


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("lateral", [0.0, 0.35])
def test_person_appearing_inside_the_stopping_distance(robot, lateral):
    """A standing person is first seen 1.3 m ahead of a robot driving at 1.4 m/s: the shaped
    command cannot follow the braking bound at the normal deceleration, so the filter must
    brake harder or stop; no command it lets through unflagged may overrun the requirement."""
    person = Person(1, (0.05 * 10 * 1.4 + 1.3, lateral))
    filt, worst, closest, statuses = closed_loop(
        robot, [person], Command(1.4), speed=1.4, ticks=60, appear=10
    )
    assert worst <= 1e-6, worst
    assert "stop" in statuses or "constrained" in statuses
    body = eq1_safety_distance(0.0, filt.params, 0.0)  # r_p: never touch the person's body
    assert closest > body


@pytest.mark.parametrize("robot", ROBOTS)
def test_person_walking_obliquely_into_the_path(robot):
    """A person walks at 1.3 m/s towards the robot's path at 45 degrees: their closing speed is
    speed * cos(angle), which the direction-dependent safety distance must cover."""
    speed = 1.3
    heading = math.radians(135.0)  # towards -x and +y: into the path, towards the robot
    person = Person(1, (5.0, -3.0), (speed * math.cos(heading), speed * math.sin(heading)))
    _, worst, _, statuses = closed_loop(robot, [person], Command(1.3), speed=1.0, ticks=70)
    assert worst <= 1e-6, worst
    assert statuses.count("stop") < len(statuses) // 4


@pytest.mark.parametrize("robot", ROBOTS)
def test_nearest_people_are_the_ones_considered(robot):
    """With more people than slots, the nearest must be the ones constrained: a crowd far
    behind and one person ahead in the path."""
    crowd = [Person(100 + i, (-4.0 - 0.3 * i, 2.5 + 0.2 * i)) for i in range(30)]
    ahead = Person(1, (4.0, 0.0))
    filt, worst, closest, _ = closed_loop(robot, [*crowd, ahead], Command(1.2), speed=1.0)
    assert len(crowd) + 1 > filt.config.max_people
    assert worst <= 1e-6, worst
    assert closest > eq1_safety_distance(0.0, filt.params, filt.profile.robot_size)
