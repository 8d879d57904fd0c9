"""Seeded random properties of SafetyFilter.step over thousands of ticks.

Every output is finite and within the velocity limits; it changes no faster than the emergency
deceleration allows; unless it is the emergency stop, it is never faster towards a person than
the braking bound allows (checked here independently from the per-person margins the filter
reports); with nobody near it equals the nominal command once shaped.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter
from safety_filter.stopping import oblique_approach_speed, rotation_during_stop

DT = 0.05


def random_people(rng, count, center):
    people = []
    for i in range(count):
        position = center + rng.uniform(-3.0, 3.0, 2)
        velocity = rng.uniform(-1.2, 1.2, 2) if rng.random() < 0.6 else np.zeros(2)
        heading = float(rng.uniform(-math.pi, math.pi)) if rng.random() < 0.3 else None
        people.append(
            Person(
                i,
                tuple(position),
                tuple(velocity),
                heading=heading,
                engaged=bool(rng.random() < 0.1),
            )
        )
    return people


def approach_excess(profile, velocity, accel, yaw_rate, person_bearing, margin):
    """Independent recomputation of the braking check for one person [m/s] (<= 0 safe)."""
    nu = profile.nu
    speed = abs(velocity[0]) if nu == 2 else math.hypot(velocity[0], velocity[1])
    heading = (
        (0.0 if velocity[0] >= 0 else math.pi) if nu == 2 else math.atan2(velocity[1], velocity[0])
    )
    if nu == 2:
        moving = abs(velocity[0]) > 1e-6
        a0 = max(accel[0] * math.copysign(1, velocity[0]), 0.0) if moving else abs(accel[0])
    else:
        v, a = np.asarray(velocity[:2]), np.asarray(accel[:2])
        if speed < 1e-6:
            a0 = float(np.hypot(*a))
        else:
            along = float(a @ v) / speed
            a0 = max(along, 0.0) + float(np.hypot(*(a - along * v / speed)))
    dpsi = rotation_during_stop(
        yaw_rate,
        decel=profile.emergency_deceleration[-1],
        jerk=profile.emergency_jerk[-1],
        reaction_time=profile.t1,
    )
    bound = float(
        oblique_approach_speed(
            margin,
            speed,
            decel=profile.brake_deceleration,
            jerk=profile.brake_jerk,
            reaction_time=profile.t1,
            accel=a0,
        )
    )
    worst = max(
        speed * math.cos(heading - person_bearing + d) for d in np.linspace(-dpsi, dpsi, 41)
    )
    return worst - bound


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_random_ticks_respect_limits_and_braking(robot):
    rng = np.random.default_rng(12 if robot == "go1" else 13)
    filt = SafetyFilter(FilterConfig(robot=robot))
    profile = filt.profile
    lower, upper = np.array(profile.min_velocity), np.array(profile.max_velocity)
    decel = np.array(profile.emergency_deceleration)
    ticks, stops, checked = 0, 0, 0
    for _case in range(150):
        filt.reset()
        pose = np.array([*rng.uniform(-5, 5, 2), rng.uniform(-math.pi, math.pi)])
        people = random_people(rng, int(rng.integers(0, 8)), pose[:2])
        nominal = Command(
            float(rng.uniform(-0.5, 1.5)),
            float(rng.uniform(-0.5, 0.5)) if robot == "go1" else 0.0,
            float(rng.uniform(-1.0, 1.0)),
        )
        previous = np.zeros(profile.nu)
        for k in range(10):
            body = filt.smoother.velocity
            c, s = math.cos(pose[2]), math.sin(pose[2])
            vy = body[1] if profile.nu == 3 else 0.0
            state = RobotState(
                tuple(pose[:2]), pose[2], (c * body[0] - s * vy, s * body[0] + c * vy), body[-1]
            )
            result = filt.step(nominal, state, people, t=k * DT)
            ticks += 1
            out = np.array([result.command.vx, result.command.vy, result.command.wz])
            out = out[[0, 2]] if profile.nu == 2 else out
            assert np.all(np.isfinite(out))
            assert np.all(out >= lower - 1e-9) and np.all(out <= upper + 1e-9)
            assert np.all(np.abs(out - previous) <= decel * DT + 1e-9)
            if result.status == "stop":
                stops += 1
                assert result.reason
            else:
                accel = filt.smoother.acceleration
                for person in result.diagnostics["people"]:
                    index = next(i for i, p in enumerate(people) if p.id == person["id"])
                    q = people[index].position
                    bearing = math.atan2(q[1] - pose[1], q[0] - pose[0]) - pose[2]
                    excess = approach_excess(
                        profile, out, accel, abs(out[-1]), bearing, person["margin"]
                    )
                    assert excess <= 1e-7, (robot, person, out)
                    checked += 1
            previous = out
            # move the robot with its own command (a tiny kinematic loop)
            vx, vy_, w = (out[0], 0.0, out[1]) if profile.nu == 2 else out
            mid = pose[2] + w * DT / 2
            pose = pose + DT * np.array(
                [
                    math.cos(mid) * vx - math.sin(mid) * vy_,
                    math.sin(mid) * vx + math.cos(mid) * vy_,
                    w,
                ]
            )
            people = [
                Person(
                    p.id,
                    (p.position[0] + DT * p.velocity[0], p.position[1] + DT * p.velocity[1]),
                    p.velocity,
                    heading=p.heading,
                    engaged=p.engaged,
                )
                for p in people
            ]
    assert ticks == 1500 and checked > 1000
    assert stops < ticks * 0.2


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_output_equals_nominal_when_nobody_is_near(robot):
    rng = np.random.default_rng(14)
    filt = SafetyFilter(FilterConfig(robot=robot))
    profile = filt.profile
    for _case in range(100):
        filt.reset()
        nominal = np.minimum(
            rng.uniform(profile.min_velocity, profile.max_velocity), profile.max_velocity
        )
        command = Command(
            float(nominal[0]), float(nominal[1]) if profile.nu == 3 else 0.0, float(nominal[-1])
        )
        far = [Person(i, tuple(rng.uniform(30, 60, 2) * rng.choice([-1, 1], 2))) for i in range(3)]
        for k in range(60):
            result = filt.step(command, RobotState(), far, t=k * DT)
            assert result.status == "free"
        got = np.array([result.command.vx, result.command.vy, result.command.wz])
        want = np.array(command.as_tuple())
        np.testing.assert_allclose(got, want, atol=1e-9)
