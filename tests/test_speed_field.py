"""The speed-limit field (paper Eq. 3-5, Algorithm 2) and its analytic gradient."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safety_filter.exceptions import InvalidInputError
from safety_filter.proxemics import PeopleArrays, ProxemicParams, person_fields, speed_limit
from safety_filter.types import Person

PARAMS = ProxemicParams()


def walker(x=0.0, y=0.0, vx=1.0, vy=0.0, **kwargs):
    return Person(1, (x, y), velocity=(vx, vy), **kwargs)


def test_zero_at_the_person_and_inside_the_safety_zone():
    person = Person(1, (1.0, 2.0))
    assert speed_limit([1.0, 2.0], [person]) == 0.0
    # d_safety = 0.45 at rest: 0.44 m away is inside, 0.46 m is not (and then positive).
    assert speed_limit([1.44, 2.0], [person]) == 0.0
    assert speed_limit([1.46, 2.0], [person]) > 0.0


def test_value_formula_for_a_still_person():
    # No heading: isotropic with sigma = sigma_0 = 1.4: f = A (1 - exp(-r^2 / (2 * 1.96))).
    # r = 2: 1 - exp(-4 / 3.92) = 0.639552.
    value = speed_limit([2.0, 0.0], [Person(1, (0.0, 0.0))])
    assert value == pytest.approx(0.639552211402179)


def test_approaches_the_amplitude_far_away():
    params = PARAMS.with_(amplitude=1.5)
    value = speed_limit([[20.0, 0.0], [0.0, -30.0]], [walker()], params)
    np.testing.assert_allclose(value, 1.5, atol=1e-9)


def test_nobody_gives_the_amplitude_everywhere():
    value, gradient = speed_limit(np.zeros((3, 4, 2)), [], PARAMS, return_gradient=True)
    assert value.shape == (3, 4) and np.all(value == PARAMS.amplitude)
    assert gradient.shape == (3, 4, 2) and not gradient.any()


def test_larger_slowdown_ahead_of_a_walking_person():
    person = walker(vx=1.2)
    ahead, behind = speed_limit([[2.5, 0.0], [-2.5, 0.0]], [person])
    assert ahead < behind
    left, right = speed_limit([[0.0, 2.5], [0.0, -2.5]], [person])
    assert left == pytest.approx(right)  # symmetric across the motion
    assert ahead < left


def test_heading_from_body_orientation_when_still():
    # Below the 0.1 m/s threshold the tracked body heading is used, above it the velocity
    # direction; with neither the heading is undefined (NaN: isotropic field).
    person = Person(1, (0.0, 0.0), velocity=(0.0, -0.05), heading=0.0)
    arrays = PeopleArrays.from_people([person], PARAMS)
    assert arrays.heading[0] == 0.0
    moving = PeopleArrays.from_people([walker(vx=0.0, vy=0.5)], PARAMS)
    assert moving.heading[0] == pytest.approx(math.pi / 2)
    unknown = PeopleArrays.from_people([Person(1, (0.0, 0.0))], PARAMS)
    assert math.isnan(unknown.heading[0])


def test_isotropic_without_heading():
    person = Person(1, (0.5, -0.5))
    angles = np.linspace(0, 2 * np.pi, 13)
    points = np.stack([0.5 + 2 * np.cos(angles), -0.5 + 2 * np.sin(angles)], axis=-1)
    values = speed_limit(points, [person])
    np.testing.assert_allclose(values, values[0], rtol=1e-12)


def test_minimum_over_people():
    a, b = Person(1, (0.0, 0.0)), walker(x=3.0, vx=-1.0)
    points = np.random.default_rng(0).uniform(-4, 6, size=(50, 2))
    both = speed_limit(points, [a, b])
    each = np.minimum(speed_limit(points, [a]), speed_limit(points, [b]))
    np.testing.assert_allclose(both, each)


def test_direction_dependent_safety_zone():
    # Walking at 1 m/s along +x: zero within 1.6 m ahead, but only 0.45 m behind.
    person = walker()
    assert speed_limit([1.5, 0.0], [person]) == 0.0
    assert speed_limit([-0.6, 0.0], [person]) > 0.0


def test_bounding_box_radius_enlarges_the_safety_zone():
    person = Person(1, (0.0, 0.0), radius=0.8)
    assert speed_limit([0.75, 0.0], [person]) == 0.0
    assert speed_limit([0.75, 0.0], [Person(1, (0.0, 0.0))]) > 0.0


def _away_from_kinks(points, people, params, margin=0.08):
    """Points whose bearing is >= margin rad from 0 and +-pi/2 for every moving person, and
    outside every safety zone by a margin."""
    arrays = PeopleArrays.from_people(people, params)
    keep = np.ones(len(points), dtype=bool)
    for q, psi in zip(arrays.position, arrays.heading, strict=True):
        d = points - q
        keep &= np.hypot(*d.T) > 0.3
        if np.isfinite(psi):
            alpha = np.arctan2(d[:, 1], d[:, 0]) - psi
            alpha = np.abs(np.angle(np.exp(1j * alpha)))
            keep &= (
                (alpha > margin) & (np.abs(alpha - np.pi / 2) > margin) & (alpha < np.pi - margin)
            )
    _, _, d_safety = person_fields(points, arrays, params)
    distance = np.hypot(
        points[:, None, 0] - arrays.position[:, 0], points[:, None, 1] - arrays.position[:, 1]
    )
    keep &= np.all(distance > d_safety + 0.05, axis=-1)
    # Away from the kink of the minimum where the binding person changes.
    values = np.sort(person_fields(points, arrays, params)[0], axis=-1)
    keep &= values[:, 1] - values[:, 0] > 1e-3
    return points[keep]


@pytest.mark.parametrize("seed", range(4))
def test_gradient_matches_finite_differences(seed):
    rng = np.random.default_rng(seed)
    people = [
        Person(i, rng.uniform(-3, 3, 2), velocity=rng.uniform(-1.2, 1.2, 2), radius=0.5)
        for i in range(3)
    ] + [Person(9, (0.5, 0.5))]
    params = PARAMS.with_(amplitude=1.2, f_v=0.8)
    points = _away_from_kinks(rng.uniform(-6, 6, size=(400, 2)), people, params)
    assert len(points) > 50
    value, gradient = speed_limit(points, people, params, return_gradient=True)
    h = 1e-6
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = h
        numeric = (
            speed_limit(points + step, people, params) - speed_limit(points - step, people, params)
        ) / (2 * h)
        np.testing.assert_allclose(gradient[:, axis], numeric, atol=1e-6, rtol=1e-5)
    assert np.all(value > 0)


def test_gradient_is_zero_inside_the_safety_zone():
    value, gradient = speed_limit([[0.1, 0.0]], [Person(1, (0.0, 0.0))], return_gradient=True)
    assert value[0] == 0.0 and not gradient.any()


def test_bad_points():
    with pytest.raises(InvalidInputError) as info:
        speed_limit([[math.nan, 0.0]], [Person(1, (0.0, 0.0))])
    assert info.value.field == "points"
    with pytest.raises(InvalidInputError):
        speed_limit([[0.0, 0.0, 0.0]], [Person(1, (0.0, 0.0))])


@settings(max_examples=60, deadline=None)
@given(
    person=st.tuples(
        st.floats(-3, 3), st.floats(-3, 3), st.floats(-1.5, 1.5), st.floats(-1.5, 1.5)
    ),
    point=st.tuples(st.floats(-8, 8), st.floats(-8, 8)),
)
def test_value_is_between_zero_and_the_amplitude(person, point):
    x, y, vx, vy = person
    value = speed_limit(point, [Person(1, (x, y), velocity=(vx, vy))])
    assert 0.0 <= value <= PARAMS.amplitude
    # Farther along the same ray from a still person never lowers the limit.
    still = Person(2, (x, y))
    near = speed_limit(point, [still])
    far = speed_limit((x + 1.5 * (point[0] - x), y + 1.5 * (point[1] - y)), [still])
    assert far >= near - 1e-12
