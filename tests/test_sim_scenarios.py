"""Every scenario through the real SafetyFilter, both robots: the safety invariant and the paper.

Done-when checks of the simulation issue: in approach-standing the robot stops inside the
physical-interaction zone of the standing person (paper Fig. 9c), and no scenario has a tick
inside a safety distance while the robot moves towards that person. Every scenario runs with
the paper's speed rule (the default); the approach scenarios and a close pass also with the
closing-speed rule (``FilterConfig.speed_rule = "closing"``, docs/filter.md section 13)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from model_oracle import eq1_safety_distance, footprint_reach

from safety_filter import FilterConfig
from safety_filter.config import SPEED_RULES
from safety_filter.exceptions import ConfigError, TrajectoryFormatError
from safety_filter.sim import (
    ROBOTS,
    SCENARIOS,
    PerceptionSettings,
    RunLog,
    Simulation,
    make_filter,
    run_scenario,
)
from safety_filter.sim.metrics import MOVING_TOWARDS, commanded_approach_inside
from safety_filter.sim.scenarios import default_crowd_file
from safety_filter.types import Command, RobotState

#: Scenarios run to the end (each ends early once settled: at rest at its goal or by the
#: engaged person). crowd-replay is tested separately below.
SCRIPTED = (
    "approach-standing",
    "approach-walking",
    "crossing",
    "passing",
    "overtaking",
    "group",
    "conversation",
    "walking-group",
    "approach-from-behind",
    "approach-group",
    "approach-group-near",
    "step-closer",
    "step-back",
)
#: Runs with the closing-speed rule too: the paper's stops, and a person passing close by (few:
#: each run costs about half a second; benchmarks/crowd.py measures the rest).
CLOSING = [
    (name, robot, "closing")
    for name in ("approach-standing", "approach-walking")
    for robot in ROBOTS
] + [("passing", "scout_mini", "closing")]
#: (scenario, robot, speed rule) of every run.
RUNS = [(name, robot, "paper") for name in SCRIPTED for robot in ROBOTS] + CLOSING
APPROACHES = [
    (name, robot, rule)
    for name in ("approach-standing", "approach-walking")
    for robot in ROBOTS
    for rule in SPEED_RULES
]
#: Scenarios in which a person steps inside their own safety distance of a robot at rest (the
#: filter cannot prevent that; it must not move towards them, and the robot backs off).
PERSON_STEPS_IN = ("step-closer",)


@pytest.fixture(scope="module")
def runs():
    return {
        (name, robot, rule): run_scenario(
            name, robot=robot, config=FilterConfig(robot=robot, speed_rule=rule)
        )
        for name, robot, rule in RUNS
    }


def test_every_scenario_is_covered():
    assert {*SCRIPTED, "crowd-replay"} == set(SCENARIOS)


@pytest.mark.parametrize("name, robot, rule", RUNS)
def test_never_inside_a_safety_distance_while_approaching(runs, name, robot, rule):
    m = runs[(name, robot, rule)].metrics
    assert m.ticks_inside_safety_moving_towards == 0
    if name in PERSON_STEPS_IN:  # 0.4 m closer: inside 0.65 m; the robot backs out of it
        assert m.ticks_inside_safety > 0
    else:
        assert m.min_safety_margin > 0
    assert m.invalid_input_count == 0


@pytest.mark.parametrize("name, robot, rule", RUNS)
def test_true_states_never_inside_the_eq1_requirement_while_approaching(runs, name, robot, rule):
    """Recomputed from the log's true states with the tests' own formulas (paper Eq. 1 with
    the person's closing speed, plus the footprint beyond robot_size towards them), not from
    the filter's or the metrics' own: no tick has the robot inside a person's requirement while
    it moves towards them."""
    from safety_filter.config import RobotProfile

    log = runs[(name, robot, rule)].log
    profile, params = RobotProfile.preset(robot), log.params
    position, velocity, yaw = log.robot_position, log.robot_velocity, log.robot("yaw")
    checked = 0
    for k, tick in enumerate(log.ticks):
        checked += len(tick["people"])
        for person in tick["people"]:
            rel = np.array([person["x"], person["y"]]) - position[k]
            distance = float(np.hypot(*rel))
            unit = rel / distance
            closing = max(-float(np.array([person["vx"], person["vy"]]) @ unit), 0.0)
            bearing = math.atan2(unit[1], unit[0]) - yaw[k]
            beyond = max(footprint_reach(profile, bearing) - profile.robot_size, 0.0)
            radius = person.get("radius")
            required = eq1_safety_distance(closing, params, profile.robot_size, radius) + beyond
            towards = float(velocity[k] @ unit)
            assert not (distance < required and towards > MOVING_TOWARDS), (k, person)
    assert checked > 0


@pytest.mark.parametrize("name, robot, rule", APPROACHES)
def test_approach_stops_in_the_physical_interaction_zone(runs, name, robot, rule):
    m = runs[(name, robot, rule)].metrics
    assert m.stop_zone == "physical_interaction"  # paper Fig. 9c
    robot_size = {"go1": 0.15, "scout_mini": 0.20}[robot]
    d_safety = 0.45 + robot_size  # the person stands at the end: no human speed term
    assert d_safety < m.stop_distance <= d_safety * (1 + math.sqrt(5)) / 2
    assert m.end_reason == "settled"
    assert m.fallback_count == 0


@pytest.mark.parametrize("rule", SPEED_RULES)
@pytest.mark.parametrize("robot", ROBOTS)
def test_approach_standing_slows_smoothly_like_fig_9(runs, robot, rule):
    log = runs[("approach-standing", robot, rule)].log
    speed = np.hypot(*log.robot_velocity.T)
    distance = 10.0 - log.robot_position[:, 0]
    assert speed.max() == pytest.approx(1.0, abs=0.02)  # full speed (A = 1 m/s) in the open
    public = (distance > 4.6) & (distance < 8.5)  # beyond 0.65 m * phi^4, after speeding up
    assert np.all(speed[public] > 0.97)
    inside = (distance < 3.0) & (distance > 1.2)
    assert np.all(np.diff(speed[inside]) <= 1e-6)  # slowing continuously, never speeding up


@pytest.mark.parametrize(
    "name, robot, rule",
    [(n, r, "paper") for n in ("crossing", "passing", "overtaking", "group") for r in ROBOTS]
    + [("passing", "scout_mini", "closing")],
)
def test_goal_scenarios_get_past_the_people(runs, name, robot, rule):
    m = runs[(name, robot, rule)].metrics
    assert m.time_to_goal is not None
    assert m.min_separation > 1.0  # nobody was brushed past


def test_go1_uses_its_lateral_axis_and_scout_does_not(runs):
    go1 = runs[("passing", "go1", "paper")].log.commands()
    scout = runs[("passing", "scout_mini", "paper")].log.commands()
    assert np.all(scout[:, 1] == 0.0)
    assert np.abs(go1[:, 1]).max() > 0.05  # the Go1 side-steps the person it passes


@pytest.mark.parametrize(
    "robot, rule", [(robot, "paper") for robot in ROBOTS] + [("scout_mini", "closing")]
)
def test_crowd_replay_filter_never_commands_an_approach_inside(robot, rule):
    # Replayed people do not react to the robot and walk into it (see the module docstring of
    # metrics: the invariant counts such ticks too). What the filter controls, with a tracker
    # without latency: it never commands a faster approach towards anyone inside their safety
    # distance.
    result = run_scenario(
        "crowd-replay",
        robot=robot,
        duration=8.0,
        perception=PerceptionSettings(latency=0.0),
        config=FilterConfig(robot=robot, speed_rule=rule),
    )
    assert result.log.header["people_file"] == str(default_crowd_file())
    assert max(len(t["people"]) for t in result.log.ticks) >= 5
    assert commanded_approach_inside(result.log) == 0


def test_crowd_replay_with_a_people_file(tmp_path):
    path = tmp_path / "two.csv"
    path.write_text("t,id,x,y\n0,1,4,0.2\n10,1,4,0.2\n0,2,0,3\n10,2,8,3\n")
    result = run_scenario("crowd-replay", robot="scout_mini", duration=3.0, people_file=path)
    assert result.log.header["people_file"] == str(path)
    assert {p["id"] for p in result.log.ticks[0]["people"]} == {1, 2}


def test_same_seed_same_run_and_noise_changes_it():
    noisy = PerceptionSettings(latency=0.15, position_noise=0.05, dropout=0.1)

    def trace(seed):
        log = run_scenario(
            "crossing", robot="scout_mini", seed=seed, duration=6.0, perception=noisy
        ).log
        return [(t["robot"], t["command"], t["seen"]) for t in log.ticks]

    assert trace(3) == trace(3)
    assert trace(3) != trace(4)


def test_log_is_written_incrementally_and_survives_an_interrupt(tmp_path):
    path = tmp_path / "run.jsonl"
    calls = []

    def planner(obs):
        calls.append(obs.t)
        if len(calls) == 40:
            raise KeyboardInterrupt
        return Command(0.5)

    sim = Simulation(
        make_filter("scout_mini"),
        robot=RobotState(),
        people=[],
        planner=planner,
        duration=10.0,
        log_path=path,
        metadata={"scenario": "interrupt"},
    )
    with pytest.raises(KeyboardInterrupt):
        sim.run()
    log = RunLog.read(path)
    assert len(log.ticks) == 39 and log.end["reason"] == "interrupted"
    # A line cut off mid-write (power loss) is ignored; everything before it is kept.
    with path.open("a") as f:
        f.write('{"type": "tick", "t": 9')
    assert len(RunLog.read(path).ticks) == 39
    header = json.loads(path.read_text().splitlines()[0])
    assert header["scenario"] == "interrupt" and header["dt"] == 0.05


def test_on_tick_sees_every_filter_result_of_a_given_filter():
    safety = make_filter("go1")
    seen = []
    result = run_scenario(
        "crossing",
        robot="go1",
        duration=2.0,
        safety_filter=safety,
        on_tick=lambda record, res: seen.append((record["t"], res.status, safety.last_problem)),
    )
    assert len(seen) == len(result.log.ticks) == 41
    assert [t for t, _, _ in seen] == [tick["t"] for tick in result.log.ticks]


def test_default_perception_latency_is_t1_minus_dt():
    header = run_scenario("passing", robot="scout_mini", duration=0.5).log.header
    assert header["perception"]["latency"] == pytest.approx(0.15 - 0.05)


def test_planner_must_return_a_command():
    sim = Simulation(
        make_filter("go1"),
        robot=RobotState(),
        people=[],
        planner=lambda obs: (1, 0, 0),
        duration=1.0,
    )
    with pytest.raises(Exception, match="must return a Command"):
        sim.run()


def test_errors():
    with pytest.raises(ConfigError, match="unknown scenario"):
        run_scenario("moonwalk")
    with pytest.raises(ConfigError, match="unknown robot"):
        run_scenario("crossing", robot="r2d2")
    with pytest.raises(TrajectoryFormatError, match="no such file"):
        run_scenario("crowd-replay", people_file="/nonexistent/people.txt")
