"""Analytic check of safety_filter.verify: ISO figures worked by hand, the filter's budget, margins.

Hand-worked ruckig stops use the trapezoidal profile, exact for c >= a^2 / j from rest:
T_s = c / a + a / j and S_s = c^2 / (2 a) + c a / (2 j).
"""

from __future__ import annotations

import math

import pytest

from safety_filter.config import FilterConfig, RobotProfile
from safety_filter.exceptions import ConfigError
from safety_filter.iso import iso13855_distance
from safety_filter.verify import IsoSettings, Plant, SweepSettings, analytic_cases, default_plant
from safety_filter.verify.analytic import evaluate_analytic, filter_budget, required_distance
from safety_filter.verify.cases import Case
from safety_filter.verify.requirement import iso13855_requirement, requirement

SCOUT = Plant(reaction_time=0.15, decel=2.5, jerk=15.0, robot_size=0.2)


def _footprint(config: FilterConfig) -> float:
    """The filter's allowance for its footprint beyond robot_size (standing person, head-on)."""
    return required_distance(config, 0.0, 0.0) - config.proxemics.r_p - config.proxemics.robot_size


def test_iso15066_hand_worked_scout_mini():
    # Robot 1.5 m/s, person 1.6 m/s, C = 0.85 m (ISO 13855 body detection), Z = 0.
    # T_s = 1.5/2.5 + 2.5/15 = 0.766667 s; S_s = 2.25/5 + 1.5*2.5/30 = 0.575 m
    # S_h = 1.6 (0.15 + 0.766667) = 1.466667; S_r = 1.5 * 0.15 = 0.225
    # S_p = 1.466667 + 0.225 + 0.575 + 0.85 = 3.116667 m
    need = requirement(1.5, 1.6, SCOUT, IsoSettings(approach="parallel"))
    assert need.terms["T_s"] == pytest.approx(0.766667, abs=1e-5)
    assert need.terms["S_s"] == pytest.approx(0.575, abs=1e-6)
    assert need.terms["S_h"] == pytest.approx(1.466667, abs=1e-5)
    assert need.terms["S_r"] == pytest.approx(0.225)
    assert need.terms["C"] == pytest.approx(0.85)
    assert need.total == pytest.approx(3.116667, abs=1e-5)


def test_iso15066_uncertainties_add():
    iso = IsoSettings(intrusion=0.1, human_uncertainty=0.05, robot_uncertainty=0.02)
    base = requirement(1.0, 1.0, SCOUT, iso.with_(human_uncertainty=0.0, robot_uncertainty=0.0))
    assert requirement(1.0, 1.0, SCOUT, iso).total == pytest.approx(base.total + 0.07)


def test_iso13855_parallel_hand_worked():
    # Parallel approach, H = 0.3 m: C = 1200 - 0.4 * 300 = 1080 mm. Robot at rest: T = T_r.
    # S = 1.6 * 0.15 + 1.08 = 1.32 m; no robot travel.
    iso = IsoSettings(standard="iso13855", approach="parallel", detection_height=0.3)
    need = requirement(0.0, 1.6, SCOUT, iso)
    assert need.total == pytest.approx(1.32)
    # Robot at 1.5 m/s: T = 0.15 + 0.766667 = 0.916667 s, S = 1.6 T + 1.08 = 2.546667 m,
    # plus S_r 0.225 and S_s 0.575 -> 3.346667 m.
    need = requirement(1.5, 1.6, SCOUT, iso)
    assert need.terms["S"] == pytest.approx(2.546667, abs=1e-5)
    assert need.total == pytest.approx(3.346667, abs=1e-5)


@pytest.mark.parametrize("robot_speed", [0.0, 0.3, 1.0, 1.5])
def test_iso13855_human_part_is_the_standard_at_its_own_speed(robot_speed):
    for iso in (
        IsoSettings(standard="iso13855", approach="parallel", detection_height=0.5),
        IsoSettings(standard="iso13855", approach="orthogonal", detection_capability=0.07),
        IsoSettings(standard="iso13855", approach="orthogonal", detection_capability=0.03),
    ):
        need = iso13855_requirement(robot_speed, 1.6, SCOUT, iso)
        big_t = need.terms["T_r"] + need.terms["T_s"]
        expected = iso13855_distance(
            big_t,
            height=iso.detection_height if iso.approach == "parallel" else None,
            detection_capability=iso.detection_capability if iso.approach == "orthogonal" else None,
        )
        if (
            iso.approach == "orthogonal"
            and iso.detection_capability <= 0.04
            and (2.0 * big_t + need.terms["C"] <= 0.5)
        ):
            continue  # the standard keeps K = 2000 mm/s there: the close-range case covers it
        assert need.terms["S"] == pytest.approx(expected)


def test_iso13855_close_range_speed():
    # Orthogonal, d = 14 mm: C = 0. Robot at rest, T = 0.15 s: K = 2000 mm/s gives S = 0.3 m
    # <= 0.5 m, so the 2.0 m/s case applies and equals the standard.
    iso = IsoSettings(standard="iso13855", approach="orthogonal", detection_capability=0.014)
    need = iso13855_requirement(0.0, 2.0, SCOUT, iso, close=True)
    assert need.applicable
    assert (
        need.terms["S"]
        == pytest.approx(0.3)
        == pytest.approx(iso13855_distance(0.15, detection_capability=0.014))
    )
    # Robot at 1.5 m/s: 2.0 (0.15 + 0.766667) > 0.5: outside the close range, not applicable.
    assert not iso13855_requirement(1.5, 2.0, SCOUT, iso, close=True).applicable


def test_filter_budget_hand_worked_scout_mini():
    # Scout Mini defaults: t1 0.15, t2 1.0, r_p 0.45, robot_size 0.2, a_b 2.5, j_b 15.
    # Person 1.6 m/s head-on: d_safety = 1.6 * 1.15 + 0.45 + 0.2 = 2.49 m.
    # Robot 1.5 m/s: braking bound = 1.5 (0.15 + 2.5/30) + 1.5^2 / 5 = 0.35 + 0.45 = 0.8 m.
    # The footprint allowance (the box's corners beyond robot_size) does not depend on speeds.
    config = FilterConfig(robot="scout_mini")
    budget = filter_budget(config, 1.5, 1.6, 0.0)
    footprint = _footprint(config)
    assert 0.0 <= footprint < 0.3
    assert budget["required"] == pytest.approx(2.49 + footprint)
    assert budget["braking"] == pytest.approx(0.8)
    assert budget["total"] == pytest.approx(2.49 + footprint + 0.8)
    # Abeam (90 deg) the direction factor is f_lateral = 0.2: 1.6 * 0.2 * 1.15 + 0.65 = 1.018.
    assert required_distance(config, 1.6, 90.0) == pytest.approx(1.018 + footprint)


def test_margin_hand_worked_scout_mini():
    # Budget 2.49 + footprint + 0.8, requirement 3.116667 + robot_size 0.2 (C = 0.85).
    config = FilterConfig(robot="scout_mini")
    case = Case(
        "analytic",
        "scout_mini",
        {"robot_speed": 1.5, "human_speed": 1.6, "approach_angle_deg": 0.0},
    )
    scanner = IsoSettings(approach="parallel")
    row = evaluate_analytic(case, config, default_plant(config.profile), scanner)
    assert row["margin"] == pytest.approx(3.29 + _footprint(config) - 3.316667, abs=1e-5)


def test_oblique_person_uses_closing_speed():
    config = FilterConfig(robot="go1")
    plant = default_plant(config.profile)
    case = Case(
        "analytic", "go1", {"robot_speed": 0.5, "human_speed": 1.2, "approach_angle_deg": 60.0}
    )
    row = evaluate_analytic(case, config, plant, IsoSettings())
    assert row["human_closing_speed"] == pytest.approx(0.6)
    assert row["terms"]["iso.S_h"] == pytest.approx(0.6 * (0.15 + row["terms"]["iso.T_s"]))


@pytest.mark.parametrize("robot", ["go1", "scout_mini"])
def test_default_filter_margin_is_body_radius_minus_intrusion(robot):
    """The filter's budget exceeds ISO/TS 15066's S_p by at least r_p + footprint allowance - C
    at every grid point (braking bound >= ruckig's stop, t2 >= the real stopping time), with
    equality for a standing person and a robot fast enough for the trapezoidal stop to be exact."""
    config = FilterConfig(robot=robot)
    plant = default_plant(config.profile)
    for intrusion in (0.0, 0.3):
        iso = IsoSettings(intrusion=intrusion)
        rows = [
            evaluate_analytic(c, config, plant, iso)
            for c in analytic_cases(robot, config.profile.max_speed, iso, SweepSettings.quick())
        ]
        applicable = [r for r in rows if r["applicable"]]
        slack = config.proxemics.r_p + _footprint(config) - intrusion
        assert min(r["margin"] for r in applicable) >= slack - 1e-6
        assert min(r["margin"] for r in applicable) == pytest.approx(slack, abs=1e-5)


def test_leg_scanner_intrusion_fails_paper_body_radius():
    """ISO 13855's least intrusion distance for a parallel approach (850 mm) exceeds the paper's
    r_p = 0.45 m: a standing person is 0.4 m short whatever the robot does."""
    scanner = IsoSettings(approach="parallel")
    config = FilterConfig(robot="scout_mini")
    case = Case(
        "analytic",
        "scout_mini",
        {"robot_speed": 0.0, "human_speed": 0.0, "approach_angle_deg": 0.0},
    )
    row = evaluate_analytic(case, config, default_plant(config.profile), scanner)
    assert scanner.intrusion_distance() == pytest.approx(0.85)
    assert row["margin"] == pytest.approx(0.45 + _footprint(config) - 0.85, abs=1e-6)
    assert not row["passed"]


def test_default_declares_a_person_tracker():
    """The default sensor is a 3-D person tracker: C is the paper's body radius."""
    assert IsoSettings().approach == "tracker"
    assert IsoSettings().intrusion_distance() == pytest.approx(0.45)


def test_short_stopping_time_is_caught():
    """t2 = 0.2 s while the Scout Mini needs 0.77 s to stop from 1.5 m/s: the human term falls
    short by 1.6 * (0.77 - 0.2) m at the top speeds."""
    profile = RobotProfile.preset("scout_mini")
    unsafe = FilterConfig(robot=RobotProfile.from_dict({"base": "scout_mini", "t2": 0.2}))
    plant = default_plant(profile)
    iso = IsoSettings(intrusion=0.1)
    cases = analytic_cases("scout_mini", profile.max_speed, iso, SweepSettings.quick())
    rows = [evaluate_analytic(c, unsafe, plant, iso) for c in cases]
    failing = [r for r in rows if not r["passed"]]
    assert failing
    assert all(r["human_closing_speed"] > 0 for r in failing)
    worst = min(failing, key=lambda r: r["margin"])
    assert worst["robot_speed"] == pytest.approx(1.5)
    assert worst["human_closing_speed"] == pytest.approx(1.6)
    safe = [evaluate_analytic(c, FilterConfig(robot="scout_mini"), plant, iso) for c in cases]
    assert all(r["passed"] for r in safe)


def test_case_ids_are_stable_and_distinct():
    iso = IsoSettings()
    a = analytic_cases("go1", 1.6, iso, SweepSettings.quick())
    b = analytic_cases("go1", 1.6, iso, SweepSettings.quick())
    assert [c.id for c in a] == [c.id for c in b]
    assert len({c.id for c in a}) == len(a)
    assert a[0].id.startswith("a-go1-")


def test_bad_iso_settings_raise():
    with pytest.raises(ConfigError):
        IsoSettings(standard="iso9999")
    with pytest.raises(ConfigError):
        IsoSettings().with_(unknown=1.0)
    with pytest.raises(ConfigError):
        IsoSettings(detection_height=2.0)
    with pytest.raises(ConfigError):
        Plant(reaction_time=0.1, decel=0.0, jerk=1.0, robot_size=0.1)
    assert math.isfinite(
        IsoSettings(approach="orthogonal", detection_capability=0.03).intrusion_distance()
    )
