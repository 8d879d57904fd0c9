"""The filter judged by the tests' own oracle (tests/model_oracle.py), never by its diagnostics.

A tiny closed loop: the robot executes every command exactly, people walk with constant
velocity, the filter is given the true states. On every tick that is not a flagged emergency
stop, braking now (ruckig, reaction time t1) must leave the robot outside each person's Eq. 1
requirement (closing speed included) plus its footprint; and the robot never touches anyone.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from model_oracle import body_to_world, braking_shortfall, eq1_safety_distance

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter

DT = 0.05
#: Solve-time limit [s]: what the filter decides must not depend on machine load (the default
#: 20 ms wall-clock limit flags late solves as stops on a busy machine, issue 14 item 1).
TIME_LIMIT = 10.0
ROBOTS = ["scout_mini", "go1"]


def closed_loop(robot, people, nominal, *, speed=0.0, ticks=120, appear=0, turning=False):
    """Run the loop; ``people`` (Person at t = 0, walking with their velocity, or a function of
    the time giving the people then), seen from tick ``appear`` on (before: nobody). Returns
    (filter, worst oracle shortfall [m] over the non-stop ticks, smallest distance to a person
    [m], statuses). ``turning``: the oracle
    integrates the stop with the heading still turning at the commanded yaw rate."""
    filt = SafetyFilter(FilterConfig(robot=robot, time_limit=TIME_LIMIT))
    profile, params = filt.profile, filt.params
    nu = profile.nu
    pose = np.zeros(3)
    velocity = np.array([speed, 0.0])  # world frame, heading along x
    yaw_rate = 0.0
    worst, closest, statuses = -math.inf, math.inf, []
    for k in range(ticks):
        t = k * DT
        true = (
            people(t)
            if callable(people)
            else [
                Person(
                    p.id,
                    (p.position[0] + p.velocity[0] * t, p.position[1] + p.velocity[1] * t),
                    p.velocity,
                    radius=p.radius,
                    engaged=p.engaged,
                )
                for p in people
            ]
        )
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
                extra = {}
                if turning:
                    extra = dict(yaw_rate=command[-1], yaw_accel=filt.smoother.acceleration[-1])
                short = braking_shortfall(profile, params, pose, velocity, accel, person, **extra)
                worst = max(worst, short)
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
    """More people inside their public zones than the filter has slots: a crowd behind the
    robot, and the nearest person ahead in its path, 1.2 m from a robot at 1.4 m/s. The nearest
    must be among those constrained."""
    crowd = [
        Person(100 + i, (r * math.cos(a), r * math.sin(a)))
        for i, (r, a) in enumerate(
            (1.4 + 0.25 * (i % 5), math.radians(130.0 + 20.0 * (i // 5))) for i in range(25)
        )
    ]
    ahead = Person(1, (1.2, 0.0))
    filt, worst, closest, _ = closed_loop(robot, [*crowd, ahead], Command(1.4), speed=1.4, ticks=40)
    assert len(crowd) + 1 > filt.config.max_people
    assert worst <= 1e-6, worst
    assert closest > eq1_safety_distance(0.0, filt.params, 0.0)


@pytest.mark.parametrize("robot", ROBOTS)
def test_turning_towards_a_person_who_appears_beside_the_path(robot):
    """The robot drives at 1.2 m/s turning left at up to 2 rad/s when a person is first seen
    1.1 m away, 69 degrees to its left: its approach component is small now, but its path keeps
    turning towards them while it reacts and brakes, which the braking check must allow for
    (the oracle integrates the turning stop)."""
    person = Person(1, (0.6 + 1.1 * math.cos(1.2), 1.1 * math.sin(1.2)))
    filt, worst, closest, _ = closed_loop(
        robot, [person], Command(1.2, 0.0, 2.0), speed=1.2, ticks=25, appear=10, turning=True
    )
    assert worst <= 1e-6, worst
    assert closest > eq1_safety_distance(0.0, filt.params, 0.0)


#: The ETH/UCY pedestrian files, when the checkout sits beside them (skipped otherwise).
PEDESTRIANS = [
    base / "shared" / "data" / "pedestrians" / "crowds_zara01.txt"
    for base in Path(__file__).resolve().parents[2:4]
]


@pytest.mark.skipif(
    not any(path.is_file() for path in PEDESTRIANS), reason="pedestrian data not present"
)
@pytest.mark.parametrize("robot", ROBOTS)
def test_real_pedestrians_crossing_the_robot_path(robot):
    """Recorded pedestrians (UCY Zara, replayed: they do not react to the robot) around a robot
    driving across the street: the oracle holds on every tick with their true states."""
    from safety_filter.sim.trajectories import read_tracks

    tracks = read_tracks(next(path for path in PEDESTRIANS if path.is_file()))
    start = tracks.start + 60.0
    offset = (-6.0, -6.0)  # the street's middle near the robot's start

    def people(t):
        return tracks.people(start + t, offset=offset)

    assert max(len(people(k * DT)) for k in range(0, 200, 20)) >= 3
    _, worst, _, statuses = closed_loop(robot, people, Command(1.0), speed=0.0, ticks=200)
    assert -0.6 < worst <= 1e-6, worst  # it did drive towards people, close to the requirement
    assert statuses.count("invalid_input") == 0
