"""The facing rule (safety_filter/facing.py, docs/filter.md section 11): at rest at an engaged
group's boundary the robot turns in place to face the o-space centre; off, the heading is the
planner's."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from safety_filter import ConfigError, FacingRules, FilterConfig, SafetyFilter
from safety_filter.arrival import STILL_SPEED
from safety_filter.facing import Facing
from safety_filter.groups import Group
from safety_filter.sim.group_facing import group_facing
from safety_filter.sim.perception import PerceptionSettings, default_latency
from safety_filter.sim.scenarios import STEP_NOISE, run_scenario

RULES = FacingRules()
DT = 0.05
REACH = 0.5
#: An engaged conversation, o-space centre (2, 0), radius 0.7: a robot at the origin stands
#: 0.8 m from its disc, within the boundary.
GROUP = Group("conversation", (1, 2, 3), (2.0, 0.0), 0.7, engaged=True)


def rule(nu: int = 2) -> Facing:
    return Facing(RULES, nu, REACH, DT)


def at_rest(facing: Facing, yaw: float, groups=(GROUP,), ticks: int = 1, t0: float = 0.0):
    state = np.array([0.0, 0.0, yaw])
    for k in range(ticks):
        facing.after_tick(t0 + k * DT, state, 0.0, list(groups))
    return state


@pytest.mark.parametrize("nu", [2, 3])
def test_a_robot_at_rest_off_the_centre_turns_in_place_towards_it(nu):
    facing = rule(nu)
    state = at_rest(facing, yaw=0.6)  # the centre is 0.6 rad to its right
    nominal = np.array([0.8, 0.0, 0.3][:2] if nu == 2 else [0.8, 0.1, 0.3])
    out, applied = facing.reference(nominal, state)
    assert applied
    np.testing.assert_array_equal(out[:-1], 0.0)  # no translation
    assert out[-1] == -RULES.max_yaw_rate  # bounded, towards the centre
    state[2] = 0.1  # nearly there: proportional
    out, _ = facing.reference(nominal, state)
    assert out[-1] == pytest.approx(-RULES.gain * 0.1)


def test_a_turn_starts_beyond_the_deadband_and_ends_within_half_of_it():
    facing = rule()
    nominal = np.array([0.5, 0.0])
    state = at_rest(facing, yaw=0.8 * RULES.deadband)  # within the band: held, not turned
    out, applied = facing.reference(nominal, state)
    assert applied and out.tolist() == [0.0, 0.0]
    state = at_rest(facing, yaw=1.2 * RULES.deadband)
    assert facing.turning
    state = at_rest(facing, yaw=0.6 * RULES.deadband)  # still turning inside the band
    assert facing.turning and facing.reference(nominal, state)[0][-1] < 0.0
    state = at_rest(facing, yaw=0.4 * RULES.deadband)
    assert not facing.turning
    assert facing.reference(nominal, state)[0].tolist() == [0.0, 0.0]


def test_the_rule_does_not_apply_when_moving_away_or_without_an_engaged_conversation():
    facing = rule(3)
    state = at_rest(facing, yaw=0.6)
    for away in ([-0.3, 0.0, 0.0], [0.0, 0.4, 0.0]):  # the planner leads elsewhere
        nominal = np.array(away)
        out, applied = facing.reference(nominal, state)
        assert not applied and out is nominal
    moving = rule()
    moving.after_tick(0.0, np.array([0.0, 0.0, 0.6]), 2 * STILL_SPEED, [GROUP])
    assert not moving.reference(np.array([0.5, 0.0]), state)[1]
    for other in (replace(GROUP, engaged=False), replace(GROUP, kind="walking")):
        idle = rule()
        at_rest(idle, yaw=0.6, groups=(other,))
        assert not idle.reference(np.array([0.5, 0.0]), state)[1]
    far = rule()
    far.after_tick(0.0, np.array([-RULES.boundary - 0.1, 0.0, 0.6]), 0.0, [GROUP])
    assert not far.reference(np.array([0.5, 0.0]), state)[1]


def test_a_group_no_longer_listed_is_forgotten():
    """The filter's GroupMemory keeps a group missed for a moment in the list the rule reads;
    a group gone from that list is gone for the rule."""
    facing = rule()
    at_rest(facing, yaw=0.6, ticks=5)
    assert facing.ready and facing.centre is not None
    at_rest(facing, yaw=0.6, groups=(), ticks=1, t0=5 * DT)
    assert not facing.ready and facing.centre is None


def test_the_rule_reads_tick_time_not_the_wall_clock():
    timed, counted = rule(), rule()
    moved = replace(GROUP, centre=(2.0, 0.3))
    for k in range(30):
        group = GROUP if k < 10 else moved
        state = np.array([0.0, 0.0, 0.02 * k])
        timed.after_tick(k * DT, state, 0.0, [group])
        counted.after_tick(None, state, 0.0, [group])
        assert timed.centre is not None and counted.centre is not None
        np.testing.assert_allclose(timed.centre, counted.centre, rtol=0, atol=1e-12)
        assert timed.turning == counted.turning


def test_rules_are_validated_and_configured(tmp_path):
    bad = ({"deadband": 0.0}, {"max_yaw_rate": -1.0}, {"gain": math.inf}, {"boundary": "x"})
    for values in bad:
        with pytest.raises(ConfigError, match="FacingRules"):
            FacingRules(**values)  # type: ignore[arg-type]
    assert FilterConfig().facing == RULES  # on by default
    assert FilterConfig.from_dict({"facing": False}).facing is None
    assert FilterConfig.from_dict({"facing": {"deadband": 0.2}}).facing == FacingRules(deadband=0.2)
    for wrong in ({"facing": {"band": 0.2}}, {"facing": True}, {"facing": 1.0}):
        with pytest.raises(ConfigError, match=r"(?i)facing"):
            FilterConfig.from_dict(wrong)
    for config in (FilterConfig(), FilterConfig(facing=None), FilterConfig(facing=RULES)):
        path = tmp_path / "config.toml"
        config.to_toml(path)
        assert FilterConfig.from_toml(path).facing == config.facing
    assert SafetyFilter(FilterConfig(facing=None)).facing is None
    assert SafetyFilter(FilterConfig(groups=None)).facing is None  # nothing to face


def _facing(result, robot: str):
    config = FilterConfig(robot=robot)
    return group_facing(result.log, config.profile.footprint_radius, RULES.deadband)


def _noisy(robot: str) -> PerceptionSettings:
    config = FilterConfig(robot=robot)
    return PerceptionSettings(default_latency(config.profile.t1, config.dt), *STEP_NOISE)


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_at_an_engaged_group_the_robot_turns_in_place_to_face_the_o_space(robot):
    """Sent to the member beside the gap, the robot stops about 35 degrees off the centre: it
    turns in place (differential drive and holonomic alike) to within the deadband, never into
    the o-space, never towards anyone; with the rule off it keeps the planner's heading."""
    result = run_scenario("approach-group-near", robot=robot)
    found = _facing(result, robot)
    assert abs(found.final_error) <= RULES.deadband / 2
    assert found.time_to_turn is not None and 0.5 < found.time_to_turn < 3.0
    assert found.o_space_gap >= -1e-6
    assert found.travel_while_facing < 0.01  # the last of the deceleration
    assert found.approach_while_facing <= STILL_SPEED
    assert found.yaw_reversals == 0
    assert result.metrics.min_separation > 0.0
    log = result.log
    commands = log.commands()
    turning = np.flatnonzero(np.abs(commands[:, -1]) > 0.9 * RULES.max_yaw_rate)
    assert len(turning) > 0
    translation = commands[turning[0] :, :2]
    np.testing.assert_allclose(translation, 0.0, rtol=0, atol=1e-9)  # in place, from the turn on
    off = run_scenario(
        "approach-group-near", robot=robot, config=FilterConfig(robot=robot, facing=None)
    )
    unchanged = _facing(off, robot)
    assert unchanged.facing_ticks == 0
    assert abs(unchanged.final_error) > math.radians(30.0)


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_approached_across_the_o_space_the_robot_already_faces_it(robot):
    """Sent to the member across the o-space, the robot arrives facing the centre: the rule
    holds it there (no turn), outside the o-space; off, the run is the planner's heading."""
    result = run_scenario("approach-group", robot=robot)
    found = _facing(result, robot)
    assert abs(found.final_error) <= RULES.deadband
    assert found.time_to_turn == 0.0 and found.facing_ticks > 0
    assert found.o_space_gap >= -1e-6
    off = run_scenario("approach-group", robot=robot, config=FilterConfig(robot=robot, facing=None))
    assert _facing(off, robot).facing_ticks == 0
    assert abs(_facing(off, robot).final_error) <= RULES.deadband


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
@pytest.mark.parametrize("scenario", ["approach-group", "approach-group-near"])
def test_tracker_noise_does_not_make_the_robot_twitch_at_the_group(robot, scenario):
    """Through the step scenarios' tracker noise (5 cm, 0.15 m/s) and no change in the group,
    for 20 s: once facing the group, the commanded yaw rate never changes sign and the heading
    stays within the deadband."""
    result = run_scenario(
        scenario, robot=robot, duration=20.0, settle=False, perception=_noisy(robot)
    )
    found = _facing(result, robot)
    assert found.faced is not None and found.faced < 15.0
    assert found.yaw_reversals == 0
    assert abs(found.final_error) <= RULES.deadband
    assert found.o_space_gap >= -1e-6
