"""The filter's per-tick model (casadi, :mod:`safety_filter.prediction`) and the proxemic model
(numpy, :mod:`safety_filter.proxemics`) give the same safety distance (Eq. 1 with its direction
factor) for people all around the robot: the two copies of the equations cannot drift apart."""

from __future__ import annotations

import math

import numpy as np
import pytest

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter
from safety_filter.proxemics.speed_field import PeopleArrays, person_fields


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_the_filters_safety_distance_is_the_models(robot):
    rng = np.random.default_rng(11)
    filt = SafetyFilter(FilterConfig(robot=robot, native="off", time_limit=None))
    compared = 0
    for _ in range(40):
        people = []
        for pid in range(5):
            distance, bearing = rng.uniform(0.8, 4.0), rng.uniform(-math.pi, math.pi)
            speed, heading = rng.uniform(0.0, 1.8), rng.uniform(-math.pi, math.pi)
            people.append(
                Person(
                    pid,
                    (distance * math.cos(bearing), distance * math.sin(bearing)),
                    (speed * math.cos(heading), speed * math.sin(heading)),
                )
            )
        filt.reset()
        result = filt.step(Command(0.0), RobotState(yaw=rng.uniform(-3, 3)), people, t=0.0)
        _, _, d_safety = person_fields(
            np.zeros(2), PeopleArrays.from_people(people, filt.params), filt.params
        )
        for entry in result.diagnostics["people"]:
            assert entry["d_safety"] == pytest.approx(d_safety[entry["id"]], abs=1e-9)
            compared += 1
    assert compared > 150
