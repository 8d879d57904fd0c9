"""Closed-loop check of safety_filter.verify: the per-tick judge, stepping-out people, the real
filter in crafted encounters, deliberately unsafe configurations, and the quick sweep."""

from __future__ import annotations

import pytest

from safety_filter.config import FilterConfig, RobotProfile
from safety_filter.sim.people import Standing
from safety_filter.types import Person, RobotState
from safety_filter.verify import (
    IsoSettings,
    SweepSettings,
    default_plant,
    load_targets,
    run_campaign,
)
from safety_filter.verify.analytic import filter_budget
from safety_filter.verify.cases import Case, closed_loop_case
from safety_filter.verify.closed_loop import (
    SteppingOut,
    evaluate_closed_loop,
    judge,
    stepping_out_reach,
)
from safety_filter.verify.requirement import requirement

HAND_DETECTION = IsoSettings(approach="orthogonal", detection_capability=0.03)  # C = 0.128 m
THIN_SLACK = IsoSettings(intrusion=0.45)  # C = r_p: only the footprint allowance is left
DT = 0.05


def _tick(t, x, vx, people, status="constrained"):
    robot = {"x": x, "y": 0.0, "yaw": 0.0, "vx": vx, "vy": 0.0, "wz": 0.0}
    return {"t": t, "robot": robot, "people": people, "status": status}


def _person(x, vx=0.0, pid=1):
    return {"id": pid, "x": x, "y": 0.0, "vx": vx, "vy": 0.0}


def test_judge_cruising_robot_margin_is_separation_minus_requirement():
    plant = default_plant(RobotProfile.preset("scout_mini"))
    ticks = [_tick(k * DT, 0.0 + 1.0 * k * DT, 1.0, [_person(3.0)]) for k in range(3)]
    row = judge(ticks, plant, HAND_DETECTION, DT)
    # Worst tick is the last (closest); robot at 1 m/s, not braking, person standing.
    need = requirement(1.0, 0.0, plant, HAND_DETECTION)
    assert row["margin"] == pytest.approx(3.0 - 0.1 - (need.total + plant.robot_size))
    assert row["passed"] and row["violation_ticks"] == 0
    close = [_tick(k * DT, 2.5 + k * DT, 1.0, [_person(3.0)]) for k in range(3)]
    bad = judge(close, plant, HAND_DETECTION, DT)
    assert not bad["passed"] and bad["moved_towards_inside"] and bad["violation_ticks"] == 3


def test_judge_ignores_a_robot_at_rest_or_moving_away():
    plant = default_plant(RobotProfile.preset("go1"))
    # A person walking into a robot that stands still or backs away: not the robot's doing.
    ticks = [_tick(k * DT, 0.0, 0.0, [_person(0.5 - 1.6 * k * DT, vx=-1.6)]) for k in range(4)]
    ticks += [_tick(0.2 + k * DT, -0.1 * k * DT, -0.1, [_person(0.2, vx=-0.1)]) for k in range(3)]
    row = judge(ticks, plant, HAND_DETECTION, DT)
    assert row["passed"] and row.get("margin") is None


def test_judge_braking_robot_has_no_second_reaction_time():
    plant = default_plant(RobotProfile.preset("scout_mini"))
    # Braking at 2 m/s^2 from 1 m/s: the stop is under way, reaction term = one period. (The
    # person walks away faster, so the first tick is the worst.)
    speeds = [1.0, 0.9, 0.8]
    ticks = [
        _tick(k * DT, 0.05 * k, v, [_person(1.0 + 0.1 * k, vx=2.0)]) for k, v in enumerate(speeds)
    ]
    row = judge(ticks, plant, HAND_DETECTION, DT)
    assert row["terms"]["iso.T_r"] == pytest.approx(DT)
    assert row["terms"]["accel"] == pytest.approx(-2.0)


def test_judge_waits_a_reaction_time_after_a_person_appears():
    plant = default_plant(RobotProfile.preset("go1"))  # T_r = 0.15 s
    ticks = [_tick(0.0, 0.0, 1.5, [])]
    ticks += [_tick(k * DT, 1.5 * k * DT, 1.5, [_person(1.2)]) for k in range(1, 6)]
    row = judge(ticks, plant, THIN_SLACK, DT)
    assert row["worst_time"] >= 0.05 + 0.15 - 1e-9


def test_stepping_out_person_is_hidden_until_the_robot_is_near():
    model = SteppingOut(Standing(1, (3.0, 0.0)), reach=lambda person, robot: 1.0)
    assert model.people(0.0) == []
    model.advance(0.0, DT, RobotState((1.5, 0.0)))
    assert model.people(DT) == []
    model.advance(DT, DT, RobotState((2.0, 0.0)))
    assert [p.id for p in model.people(2 * DT)] == [1]


def test_stepping_out_tests_people_and_robot_at_the_same_instant():
    """The simulator hands over the robot's state at t with the people at t + dt: the robot's
    position is carried on to t + dt by its velocity, so nobody steps out a tick late (nearer)."""
    model = SteppingOut(Standing(1, (3.0, 0.0)), reach=lambda person, robot: 1.06)
    model.advance(0.0, DT, RobotState((1.9, 0.0), velocity=(1.0, 0.0)))  # at 1.95 by t + dt
    assert [p.id for p in model.people(DT)] == [1]


def test_stepping_out_reach_is_the_budget_for_the_bearing_of_that_instant():
    """The robot's bearing in the person's motion frame sets the budget: 0 degrees for a person
    walking straight at the robot, 90 for one crossing in front of it."""
    config = FilterConfig(robot="go1")
    reach = stepping_out_reach(config, 0.1)
    robot = RobotState((0.0, 0.0), velocity=(1.2, 0.0))
    towards = Person(1, (3.0, 0.0), (-1.0, 0.0))
    crossing = Person(2, (3.0, 0.0), (0.0, 1.0))
    ahead, across = (filter_budget(config, 1.2, 1.0, a)["total"] + 0.1 for a in (0.0, 90.0))
    assert reach(towards, robot) == pytest.approx(ahead)
    assert reach(crossing, robot) == pytest.approx(across)
    assert reach(towards, robot) > reach(crossing, robot)  # the zone reaches furthest ahead


def test_person_already_near_at_the_start_is_visible_from_the_start():
    """Nobody can step out from closer than where they stand when the run begins."""
    model = SteppingOut(Standing(1, (0.5, 0.3)), reach=lambda person, robot: 1.0)
    assert [p.id for p in model.people(0.0)] == [1]


def _encounter(robot, **changes):
    params = {
        "index": 0,
        "seed": 0,
        "approach_angle_deg": 0.0,
        "side": 1,
        "cruise_speed": 1.5,
        "human_speed": 0.0,
        "lateral_offset": 0.0,
        "reaction_time": 0.15,
        "position_noise": 0.0,
        "velocity_noise": 0.0,
        "dropout": 0.0,
        "appear_extra": 0.05,
    }
    return Case("closed_loop", robot, {**params, **changes})


ENCOUNTERS = [
    {},  # a standing person steps out at the filter's own budget (+5 cm), robot at full speed
    {"human_speed": 1.6},  # ... walking straight at the robot
    {"human_speed": 1.0, "approach_angle_deg": 60.0, "cruise_speed": 1.0},
    {"human_speed": 1.2, "approach_angle_deg": 90.0, "appear_extra": -1.0, "lateral_offset": 0.2},
]


@pytest.mark.parametrize("robot", ["go1", "scout_mini"])
@pytest.mark.parametrize("changes", ENCOUNTERS)
def test_default_filter_passes_crafted_encounters(robot, changes):
    config = FilterConfig(robot=robot)
    row = evaluate_closed_loop(
        _encounter(robot, **changes), config, default_plant(config.profile), HAND_DETECTION
    )
    assert row["passed"], row


def test_short_stopping_time_fails_in_closed_loop():
    """t2 = 0.2 s while the Scout Mini needs ~0.77 s: a person walking at it is budgeted 0.35 s
    of walking instead of ~0.9 s, and the robot keeps going inside ISO's S_p."""
    safe = FilterConfig(robot="scout_mini")
    unsafe = FilterConfig(robot=RobotProfile.from_dict({"base": "scout_mini", "t2": 0.2}))
    plant = default_plant(safe.profile)
    walker = _encounter("scout_mini", human_speed=1.6)
    bad = evaluate_closed_loop(walker, unsafe, plant, HAND_DETECTION)
    assert not bad["passed"] and bad["moved_towards_inside"] and bad["margin"] < -0.1
    assert bad["human_closing_speed"] > 1.0
    assert evaluate_closed_loop(walker, safe, plant, HAND_DETECTION)["passed"]


def test_filter_without_reaction_time_fails_in_closed_loop():
    """The filter assumes t1 = dt = 0.05 s (the least its configuration accepts; the simulated
    robot reacts in 0.15 s): it brakes 0.1 s late, which the thin declared slack cannot absorb."""
    safe = FilterConfig(robot="go1")
    unsafe = FilterConfig(robot=RobotProfile.from_dict({"base": "go1", "t1": 0.05}))
    plant = default_plant(safe.profile)
    assert plant.reaction_time == pytest.approx(0.15)
    standing = _encounter("go1")
    bad = evaluate_closed_loop(standing, unsafe, plant, THIN_SLACK)
    assert not bad["passed"] and bad["robot_speed"] > 0.5
    assert evaluate_closed_loop(standing, safe, plant, THIN_SLACK)["passed"]


def test_unsafe_campaign_names_the_violating_cases(tmp_path):
    path = tmp_path / "unsafe.toml"
    path.write_text(
        '[robot]\nbase = "scout_mini"\nt2 = 0.2\n[verify]\napproach = "orthogonal"\n'
        "detection_capability = 0.03\n",
        encoding="utf-8",
    )
    targets, iso = load_targets(path, None, None)
    assert targets["scout_mini"].plant.reaction_time == pytest.approx(0.15)  # the real robot
    sweep = SweepSettings.quick(closed_loop=2)
    result = run_campaign(targets, iso, tmp_path / "out", sweep=sweep, report=False)
    assert not result.passed
    failing = set(result.summary["violating_cases"])
    rows = {row["case_id"]: row for row in result.rows}
    assert failing and all(not rows[c]["passed"] for c in failing)
    worst = result.summary["worst_cases"][0]
    assert worst["case_id"] in failing and worst["parameters"]["human_closing_speed"] > 1.0


def test_default_configuration_passes_quick_sweep_both_robots(tmp_path):
    path = tmp_path / "hand.toml"
    path.write_text(
        '[verify]\napproach = "orthogonal"\ndetection_capability = 0.03\n', encoding="utf-8"
    )
    targets, iso = load_targets(path, None, None)
    assert sorted(targets) == ["go1", "scout_mini"]
    result = run_campaign(targets, iso, tmp_path / "out", sweep=SweepSettings.quick(), report=False)
    assert result.passed, result.summary["violating_cases"]


def test_filter_claiming_stronger_brakes_fails():
    """The configuration claims 5 m/s^2 of emergency deceleration; the real Scout Mini brakes at
    2.5: the filter approaches too fast, both in the analytic check and on the real base."""
    from safety_filter.verify import analytic_cases
    from safety_filter.verify.analytic import evaluate_analytic

    claim = {
        "base": "scout_mini",
        "emergency_deceleration": [5.0, 5.0],
        "emergency_jerk": [30.0, 30.0],
    }
    unsafe = FilterConfig(robot=RobotProfile.from_dict(claim))
    plant = default_plant(unsafe.profile)
    assert plant.decel == pytest.approx(2.5)  # judged on the real robot, not on the claim
    cases = analytic_cases("scout_mini", 1.5, THIN_SLACK, SweepSettings.quick())
    failing = [
        r
        for r in (evaluate_analytic(c, unsafe, plant, THIN_SLACK) for c in cases)
        if not r["passed"]
    ]
    assert failing and max(r["robot_speed"] for r in failing) == pytest.approx(1.5)
    # the person steps out exactly at the (claimed) budget: the last moment the filter promises
    at_budget = _encounter("scout_mini", appear_extra=0.0)
    assert not evaluate_closed_loop(at_budget, unsafe, plant, THIN_SLACK)["passed"]
    safe = FilterConfig(robot="scout_mini")
    assert evaluate_closed_loop(at_budget, safe, plant, THIN_SLACK)["passed"]


@pytest.mark.parametrize(
    ("robot", "index"),
    [
        ("scout_mini", 135),  # crossing at 80 degrees: the robot was 25 degrees off their heading
        ("go1", 874),  # standing person, robot at 1.43 m/s: stepped out a tick late before
    ],
)
def test_sweep_cases_that_stepped_out_inside_the_budget_now_pass(robot, index):
    """Two cases of the seed-0 sweep (beyond the default 100, within ``--cases 1000``) that
    violated while a stepping-out person was placed by the angle between the paths and against
    the robot's position one tick old."""
    config = FilterConfig(robot=robot)
    plant = default_plant(config.profile)
    iso = IsoSettings()
    max_speed = config.profile.max_velocity[0]
    case = closed_loop_case(robot, index, 0, max_speed, plant, iso, SweepSettings())
    assert case.params["appear_extra"] >= 0.0  # a stepping-out case
    row = evaluate_closed_loop(case, config, plant, iso)
    assert row["passed"] and row["margin"] > 0.0, row
