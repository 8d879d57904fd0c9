"""ISO 13855 and ISO/TS 15066 worked examples (arithmetic in the comments, in mm where ISO is)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from safety_filter.exceptions import InvalidInputError
from safety_filter.iso import (
    intrusion_distance,
    iso13855_distance,
    iso15066_separation,
)
from safety_filter.stopping import stopping_distance


def test_orthogonal_switches_to_k1600_above_500mm():
    # d = 30 mm, T = 0.3 s: C = 8 (30 - 14) = 128 mm; S = 2000 * 0.3 + 128 = 728 mm > 500
    # -> recompute with K = 1600: S = 480 + 128 = 608 mm (>= 500, kept).
    assert iso13855_distance(0.3, detection_capability=0.030) == pytest.approx(0.608)


def test_orthogonal_stays_at_k2000_up_to_500mm():
    # d = 14 mm, T = 0.2 s: C = 0; S = 2000 * 0.2 = 400 mm <= 500 -> 400 mm.
    assert iso13855_distance(0.2, detection_capability=0.014) == pytest.approx(0.400)
    # d = 20 mm, T = 0.225 s: C = 48; S = 450 + 48 = 498 mm <= 500 -> stays K = 2000
    # (with K = 1600 it would be 408 mm, floored to 500).
    assert iso13855_distance(0.225, detection_capability=0.020) == pytest.approx(0.498)


def test_orthogonal_minimums():
    # d = 14 mm, T = 0.03 s: S = 60 mm < 100 -> 100 mm.
    assert iso13855_distance(0.03, detection_capability=0.014) == pytest.approx(0.100)
    # d = 30 mm, T = 0.2 s: S = 400 + 128 = 528 > 500 -> K = 1600: 320 + 128 = 448 < 500 -> 500.
    assert iso13855_distance(0.2, detection_capability=0.030) == pytest.approx(0.500)
    # d = 10 mm: 8 (10 - 14) < 0 -> C = 0; T = 0.1 s -> 200 mm.
    assert iso13855_distance(0.1, detection_capability=0.010) == pytest.approx(0.200)


def test_orthogonal_body_detection():
    # d = 50 mm (> 40): K = 1600, C = 850 mm; T = 0.5 s -> 800 + 850 = 1650 mm.
    assert iso13855_distance(0.5, detection_capability=0.050) == pytest.approx(1.650)


def test_parallel_approach():
    # H = 300 mm: C = 1200 - 0.4 * 300 = 1080 mm; T = 0.5 s: S = 1600 * 0.5 + 1080 = 1880 mm.
    assert iso13855_distance(0.5, height=0.3) == pytest.approx(1.880)
    # H = 1000 mm: C = 1200 - 400 = 800 < 850 -> 850; T = 1.15 s (paper t1 + t2):
    # S = 1840 + 850 = 2690 mm.
    assert iso13855_distance(1.15, height=1.0) == pytest.approx(2.690)
    # Floor-level scanner H = 0: C = 1200; T = 0 -> 1200 mm.
    assert iso13855_distance(0.0, height=0.0) == pytest.approx(1.200)
    assert intrusion_distance(height=0.3) == pytest.approx(1.080)


def test_exactly_one_approach_and_domains():
    for kwargs in ({}, {"detection_capability": 0.03, "height": 0.3}):
        with pytest.raises(InvalidInputError):
            iso13855_distance(0.3, **kwargs)
    with pytest.raises(InvalidInputError) as info:
        iso13855_distance(0.3, height=1.2)
    assert info.value.field == "height"
    with pytest.raises(InvalidInputError) as info:
        iso13855_distance(0.3, detection_capability=0.1)
    assert info.value.field == "detection_capability"
    with pytest.raises(InvalidInputError) as info:
        iso13855_distance(math.nan, height=0.3)
    assert info.value.field == "T"
    with pytest.raises(InvalidInputError):
        iso13855_distance(-0.1, height=0.3)


@given(
    t=st.floats(0.0, 5.0),
    d=st.floats(0.001, 0.070),
)
def test_orthogonal_is_monotone_in_time(t, d):
    assert iso13855_distance(t + 0.01, detection_capability=d) >= iso13855_distance(
        t, detection_capability=d
    )


def test_iso15066_worked_example():
    # Robot at 1.0 m/s, reaction T_r = 0.1 s, braking a = 2 m/s^2, jerk j = 10 m/s^3.
    # Jerk-limited stop (v >= a^2/j = 0.4): ramp a/j = 0.2 s, constant (1 - 2*0.2)/2 = 0.3 s,
    # ramp 0.2 s -> T_s = 0.7 s; S_s = v a/(2j) + v^2/(2a) = 0.1 + 0.25 = 0.35 m.
    # S_h = 1.6 * (0.1 + 0.7) = 1.28 m; S_r = 1.0 * 0.1 = 0.1 m;
    # C = 8 (30 - 14) mm = 0.128 m (30 mm detection); Z_d = 0.05 m, Z_r = 0.02 m.
    # S_p = 1.28 + 0.1 + 0.35 + 0.128 + 0.05 + 0.02 = 1.928 m.
    result = iso15066_separation(
        robot_speed=1.0,
        reaction_time=0.1,
        decel=2.0,
        jerk=10.0,
        intrusion=intrusion_distance(detection_capability=0.030),
        human_uncertainty=0.05,
        robot_uncertainty=0.02,
    )
    assert result.stopping_time == pytest.approx(0.7, abs=1e-9)
    assert result.human_travel == pytest.approx(1.28, abs=1e-9)
    assert result.robot_reaction_travel == pytest.approx(0.1)
    assert result.robot_stopping_distance == pytest.approx(0.35, abs=1e-6)
    assert result.intrusion == pytest.approx(0.128)
    assert result.total == pytest.approx(1.928, abs=1e-6)
    assert result.as_dict()["total"] == result.total


def test_iso15066_short_stop_and_given_stopping_time():
    # 0.2 m/s < a^2/j = 0.4 m/s: no constant-deceleration phase; ruckig's exact distance.
    result = iso15066_separation(robot_speed=0.2, reaction_time=0.0, decel=2.0, jerk=10.0)
    assert result.robot_stopping_distance == pytest.approx(
        stopping_distance(0.2, decel=2.0, jerk=10.0)
    )
    # Triangular profile: peak a_p = sqrt(v j) = sqrt(2), T_s = 2 a_p / j = 0.28284 s,
    # distance = v T_s / 2 = 0.028284 m (symmetric deceleration profile).
    assert result.stopping_time == pytest.approx(2 * math.sqrt(2.0) / 10.0, rel=1e-6)
    assert result.robot_stopping_distance == pytest.approx(0.2 * math.sqrt(2.0) / 10.0, rel=1e-6)
    # A measured stopping time overrides ruckig's for S_h; a robot moving away counts as still.
    fixed = iso15066_separation(
        robot_speed=-0.5, reaction_time=0.2, decel=2.0, jerk=10.0, stopping_time=0.5
    )
    assert fixed.human_travel == pytest.approx(1.6 * 0.7)
    assert fixed.robot_reaction_travel == 0.0 and fixed.robot_stopping_distance == 0.0


def test_iso15066_bad_input():
    base = {"robot_speed": 1.0, "reaction_time": 0.1, "decel": 2.0, "jerk": 10.0}
    for name, value in (
        ("robot_speed", math.nan),
        ("reaction_time", -1.0),
        ("decel", 0.0),
        ("jerk", math.inf),
        ("human_speed", -1.6),
        ("intrusion", math.nan),
    ):
        with pytest.raises(InvalidInputError) as info:
            iso15066_separation(**{**base, name: value})
        assert info.value.field == name
