"""Safety distance (paper Eq. 1, Algorithm 1), golden-ratio zones (Eq. 2), direction dependence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from safety_filter.exceptions import InvalidInputError
from safety_filter.proxemics import (
    GOLDEN_RATIO,
    PAPER_ROBOT_SIZE,
    ZONE_NAMES,
    ProxemicParams,
    classify_zone,
    comfort_zones,
    direction_factor,
    directional_safety_distance,
    safety_distance,
    zone_index,
)


def test_golden_ratio():
    assert GOLDEN_RATIO == pytest.approx(1.6180339887)
    assert GOLDEN_RATIO**2 == pytest.approx(GOLDEN_RATIO + 1)


def test_paper_zone_boundaries_at_rest():
    # Eq. 2 at d_safety = 0.45 m: 0.45 phi^i = 0.45, 0.728, 1.178, 1.906, 3.084.
    d = safety_distance(0.0)
    assert d == pytest.approx(0.45)
    np.testing.assert_allclose(comfort_zones(d), [0.45, 0.728, 1.178, 1.906, 3.084], atol=5e-4)
    # The paper's rounded figures 0.72, 1.17, 1.9, 3.08 are the truncations of these.
    assert [math.floor(b * 100) / 100 for b in comfort_zones(d)[1:]] == [0.72, 1.17, 1.90, 3.08]
    assert len(comfort_zones(d, count=3)) == 3
    assert comfort_zones(d, phi=1.618)[4] == pytest.approx(0.45 * 1.618**4)


def test_safety_distance_eq1():
    # d = v f_v (t1 + t2) + max(r_p, r_bbox) + robot_size.
    # v = 1 m/s: 1 * 1.15 + 0.45 = 1.6 m.
    assert safety_distance(1.0) == pytest.approx(1.6)
    # Scout Mini robot_size 0.2 m: 0.45 + 0.2 = 0.65 m at rest; Go1 0.15 -> 0.6 m.
    assert safety_distance(0.0, robot_size=PAPER_ROBOT_SIZE["scout_mini"]) == pytest.approx(0.65)
    assert safety_distance(0.0, robot_size=PAPER_ROBOT_SIZE["go1"]) == pytest.approx(0.60)
    # Bounding box radius 0.6 > 0.45 replaces r_p (Algorithm 1): 0.5 * 1.15 + 0.6 + 0.2 = 1.375.
    assert safety_distance(0.5, r_bbox=0.6, robot_size=0.2) == pytest.approx(1.375)
    # A smaller bounding box keeps r_p.
    assert safety_distance(0.0, r_bbox=0.3) == pytest.approx(0.45)
    # f_v = 0.5 halves the velocity term: 0.5 * 2 * 1.15 + 0.45 = 1.6.
    assert safety_distance(2.0, f_v=0.5) == pytest.approx(1.6)
    # Negative closing speed (moving away) counts as 0.
    assert safety_distance(-1.0) == pytest.approx(0.45)
    # Vectorised.
    np.testing.assert_allclose(safety_distance(np.array([0.0, 1.0])), [0.45, 1.6])


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"v_rel": math.nan}, "v_rel"),
        ({"v_rel": math.inf}, "v_rel"),
        ({"v_rel": 0.0, "robot_size": -0.1}, "robot_size"),
        ({"v_rel": 0.0, "r_p": -0.45}, "r_p"),
        ({"v_rel": 0.0, "f_v": 1.5}, "f_v"),
    ],
)
def test_safety_distance_bad_input(kwargs, field):
    with pytest.raises(InvalidInputError) as info:
        safety_distance(**kwargs)
    assert info.value.field == field


def test_comfort_zones_bad_input():
    for bad in (-0.1, math.nan):
        with pytest.raises(InvalidInputError):
            comfort_zones(bad)
    with pytest.raises(InvalidInputError):
        comfort_zones(0.45, count=0)
    for phi in (1.0, 0.5, math.nan):
        with pytest.raises(InvalidInputError) as info:
            comfort_zones(0.45, phi=phi)
        assert info.value.field == "phi"


def test_classify_zone():
    d = 0.45
    assert classify_zone(0.2, d) == "safety"
    assert classify_zone(0.45, d) == "safety"  # a boundary belongs to the inner zone
    assert classify_zone(0.6, d) == "physical_interaction"
    assert classify_zone(1.0, d) == "near_social"
    assert classify_zone(1.5, d) == "middle_social"
    assert classify_zone(2.5, d) == "distant_social"
    assert classify_zone(10.0, d) == "public"
    names = classify_zone(np.array([0.1, 0.7, 5.0]), d)
    assert list(names) == ["safety", "physical_interaction", "public"]
    assert ZONE_NAMES[zone_index(1.5, d)] == "middle_social"
    with pytest.raises(InvalidInputError):
        classify_zone(math.nan, d)


def test_direction_factor():
    # 1 ahead, f_lateral abeam, f_rear behind, symmetric, periodic.
    assert direction_factor(0.0) == pytest.approx(1.0)
    assert direction_factor(math.pi / 2) == pytest.approx(0.2)
    assert direction_factor(-math.pi / 2) == pytest.approx(0.2)
    assert direction_factor(math.pi) == pytest.approx(0.0)
    assert direction_factor(2 * math.pi) == pytest.approx(1.0)
    assert direction_factor(math.pi, f_rear=0.1) == pytest.approx(0.1)
    # Behind the lateral: linear from 0.2 to 0: at 135 deg, 0.1.
    assert direction_factor(3 * math.pi / 4) == pytest.approx(0.1)


@given(st.floats(-10.0, 10.0))
def test_direction_factor_covers_the_closing_speed(alpha):
    k = direction_factor(alpha)
    assert max(math.cos(alpha), 0.0) - 1e-12 <= k <= 1.0 + 1e-12


def test_zones_stretch_ahead_of_a_moving_person():
    params = ProxemicParams()
    # Walking at 1 m/s: ahead 1 * 1 * 1.15 + 0.45 = 1.6 m; abeam 0.2 * 1.15 + 0.45 = 0.68 m;
    # behind 0.45 m.
    ahead = directional_safety_distance(1.0, 0.0, params)
    abeam = directional_safety_distance(1.0, math.pi / 2, params)
    behind = directional_safety_distance(1.0, math.pi, params)
    assert (ahead, abeam, behind) == pytest.approx((1.6, 0.68, 0.45))
    # A point 1.2 m away: ahead 1.2 <= 1.6, the safety zone; abeam 0.68 phi = 1.100 < 1.2 <=
    # 0.68 phi^2 = 1.780, near social; behind 0.45 phi^2 = 1.178 < 1.2, middle social.
    assert classify_zone(1.2, ahead) == "safety"
    assert classify_zone(1.2, abeam) == "near_social"
    assert classify_zone(1.2, behind) == "middle_social"
    # Bounding box radius, NaN = unknown.
    both = directional_safety_distance(0.0, 0.0, params, np.array([0.7, np.nan]))
    np.testing.assert_allclose(both, [0.7, 0.45])


def test_params_presets_and_validation():
    from safety_filter.exceptions import ConfigError

    assert ProxemicParams.paper("go1").robot_size == 0.15
    assert ProxemicParams.paper().robot_size == 0.20
    with pytest.raises(ConfigError):
        ProxemicParams.paper("roomba")
    with pytest.raises(ConfigError):
        ProxemicParams(sigma_0=math.nan)
    with pytest.raises(ConfigError):
        ProxemicParams(f_v=2.0)
    with pytest.raises(ConfigError):
        ProxemicParams().with_(sigma=1.0)
    assert ProxemicParams().with_(amplitude=0.5).amplitude == 0.5
