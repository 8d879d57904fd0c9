"""Seeded random properties of SafetyFilter.step over thousands of ticks.

Every output is finite and within the velocity limits; it changes no faster than the emergency
deceleration allows; unless it is the emergency stop, it is never faster towards a person than
the braking requirement allows, judged by the tests' own oracle (tests/model_oracle.py: the
paper's Eq. 1 with the closing speed, the footprint and ruckig's stop with the heading still
turning, on the true states; no diagnostics of the filter are read); with nobody near it equals
the nominal command once shaped and clamped to the velocity limits.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from model_oracle import body_to_world, braking_shortfall

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter

DT = 0.05
#: Solve-time limit [s]: what the filter decides must not depend on machine load (the default
#: 20 ms wall-clock limit flags late solves as stops on a busy machine, issue 14 item 1).
TIME_LIMIT = 10.0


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


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_random_ticks_respect_limits_and_braking(robot):
    rng = np.random.default_rng(12 if robot == "go1" else 13)
    filt = SafetyFilter(FilterConfig(robot=robot, time_limit=TIME_LIMIT))
    profile, params = filt.profile, filt.params
    nu = profile.nu
    lower, upper = np.array(profile.min_velocity), np.array(profile.max_velocity)
    decel = np.array(profile.emergency_deceleration)
    ticks, stops, approaching, tight = 0, 0, 0, 0
    worst = -math.inf
    for _case in range(150):
        filt.reset()
        pose = np.array([*rng.uniform(-5, 5, 2), rng.uniform(-math.pi, math.pi)])
        people = random_people(rng, int(rng.integers(0, 8)), pose[:2])
        # nominal commands up to twice the limits: the output must stay within them
        nominal = Command(
            float(rng.uniform(2 * lower[0], 2 * upper[0])),
            float(rng.uniform(2 * lower[1], 2 * upper[1])) if nu == 3 else 0.0,
            float(rng.uniform(-1.0, 1.0)),
        )
        # half the cases start with the robot already moving (the filter starts from it)
        previous = np.zeros(nu)
        if rng.random() < 0.5:
            previous[0] = rng.uniform(0.0, upper[0])
            if nu == 3:
                previous[1] = rng.uniform(lower[1], upper[1]) / 2
        for k in range(10):
            velocity = body_to_world(previous, pose[2], nu)
            state = RobotState(tuple(pose[:2]), pose[2], tuple(velocity), previous[-1])
            result = filt.step(nominal, state, people, t=k * DT)
            ticks += 1
            out = np.array([result.command.vx, result.command.vy, result.command.wz])
            assert out[1] == 0.0 or nu == 3
            out = out[[0, 2]] if nu == 2 else out
            assert np.all(np.isfinite(out))
            assert np.all(out >= lower - 1e-9) and np.all(out <= upper + 1e-9)
            assert np.all(np.abs(out - previous) <= decel * DT + 1e-9)
            if result.status == "stop":
                stops += 1
                assert result.reason
            else:
                # the tests' own oracle on the true states: every person given, considered
                # by the filter or not, no diagnostics read
                velocity = body_to_world(out, pose[2], nu)
                accel = body_to_world(filt.smoother.acceleration, pose[2], nu)
                turning = dict(yaw_rate=out[-1], yaw_accel=filt.smoother.acceleration[-1])
                for person in people:
                    short = braking_shortfall(
                        profile, params, pose, velocity, accel, person, **turning
                    )
                    assert short <= 1e-6, (robot, person, out, short)
                    if short > -math.inf:
                        approaching += 1
                        tight += short > -0.2
                        worst = max(worst, short)
            previous = out
            # move the robot with its own command (a tiny kinematic loop)
            mid = pose[2] + out[-1] * DT / 2
            pose = pose + DT * np.array([*body_to_world(out, mid, nu), out[-1]])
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
    assert ticks == 1500
    # the oracle had work to do: many approaching ticks, some of them close to the requirement
    assert approaching > 1000 and tight >= 10, (approaching, tight, worst)
    assert stops < ticks * 0.2


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_output_equals_nominal_when_nobody_is_near(robot):
    rng = np.random.default_rng(14)
    filt = SafetyFilter(FilterConfig(robot=robot, time_limit=TIME_LIMIT))
    profile = filt.profile
    lower, upper = np.array(profile.min_velocity), np.array(profile.max_velocity)
    for _case in range(100):
        filt.reset()
        # up to twice the limits: what comes out is the nominal clamped to them
        nominal = rng.uniform(2 * lower, 2 * upper)
        command = Command(
            float(nominal[0]), float(nominal[1]) if profile.nu == 3 else 0.0, float(nominal[-1])
        )
        clamped = np.clip(nominal, lower, upper)
        far = [Person(i, tuple(rng.uniform(30, 60, 2) * rng.choice([-1, 1], 2))) for i in range(3)]
        for k in range(60):
            result = filt.step(command, RobotState(), far, t=k * DT)
            inside = np.all((nominal >= lower) & (nominal <= upper))
            assert result.status == ("free" if inside else "constrained")
        got = np.array([result.command.vx, result.command.vy, result.command.wz])
        want = np.array([clamped[0], clamped[1] if profile.nu == 3 else 0.0, clamped[-1]])
        np.testing.assert_allclose(got, want, atol=1e-9)
