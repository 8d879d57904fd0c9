"""The equilibrium rule (safety_filter.arrival.Equilibrium, docs/filter.md section 11): the rule
alone, in the filter (the one reversal it allows), and the step scenarios in closed loop with a
noisy tracker, both robots."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter
from safety_filter.arrival import (
    ARRIVAL_TOLERANCE,
    STILL_SPEED,
    ArrivalHold,
    Engaged,
    Equilibrium,
    EquilibriumRules,
    Phase,
)
from safety_filter.exceptions import ConfigError
from safety_filter.sim import ROBOTS, PerceptionSettings, run_scenario
from safety_filter.sim.interaction import TOLERANCE, blocked_fraction, interaction
from safety_filter.sim.perception import default_latency
from safety_filter.sim.scenarios import STEP_NOISE, make_filter

RULES = EquilibriumRules()
DT = 0.05
COMFORTABLE = 0.85  # [m]


def seen(x: float, y: float = 0.0, margin: float = 0.0, velocity=(0.0, 0.0)) -> list[Engaged]:
    return [Engaged(1, margin, (x, y), velocity, COMFORTABLE)]


def settled_rule(nu: int = 2) -> Equilibrium:
    """A rule settled in front of a person 0.85 m ahead of a robot at the origin facing +x."""
    rule = Equilibrium(RULES, nu, -1.0, DT)
    rule.after_tick(0.0, np.zeros(3), 0.0, seen(COMFORTABLE))
    assert rule.phase(1) is Phase.SETTLED
    return rule


# --- the rule alone -----------------------------------------------------------------------------
def test_settles_only_when_arrived_still_and_in_the_band():
    rule = Equilibrium(RULES, 2, -1.0, DT)
    state = np.zeros(3)
    rule.after_tick(0.0, state, 2 * STILL_SPEED, seen(COMFORTABLE))  # still moving
    assert rule.phase(1) is Phase.APPROACH and not rule.held
    rule.after_tick(0.05, state, 0.0, seen(COMFORTABLE, margin=0.1))  # the plan not there yet
    assert rule.phase(1) is Phase.APPROACH
    far = COMFORTABLE + RULES.deadband + 0.2  # stopped (say by the braking rows) beyond the band
    fresh = Equilibrium(RULES, 2, -1.0, DT)
    fresh.after_tick(0.0, state, 0.0, seen(far, margin=ARRIVAL_TOLERANCE))
    assert fresh.phase(1) is Phase.APPROACH
    rule.after_tick(0.1, state, 0.0, seen(COMFORTABLE, margin=ARRIVAL_TOLERANCE))
    assert rule.phase(1) is Phase.SETTLED and rule.held == {1}
    assert not rule.raised  # a settled robot holds by its command, not by a raised target
    rule.after_tick(0.15, state, 0.0, [])  # no longer engaged or considered: forgotten
    assert rule.phase(1) is None and not rule.held


@pytest.mark.parametrize("seed", range(5))
def test_tracker_noise_never_moves_a_settled_robot(seed):
    """5 cm / 0.15 m/s of white tracker noise for 60 s: always settled, always standing."""
    rng = np.random.default_rng(seed)
    rule = settled_rule()
    for k in range(1, 1200):
        x, y = rng.normal(COMFORTABLE, STEP_NOISE[0]), rng.normal(0.0, STEP_NOISE[0])
        velocity = tuple(rng.normal(0.0, STEP_NOISE[1], 2))
        rule.after_tick(k * DT, np.zeros(3), 0.0, seen(x, y, rng.normal(0.0, 0.05), velocity))
        assert rule.phase(1) is Phase.SETTLED
        assert rule.at_rest == {1}


def test_follows_only_after_the_dwell_beyond_the_band():
    rule = settled_rule()
    far = COMFORTABLE + RULES.deadband + 0.15
    t = 0.0
    for _ in range(40):  # the smoothed position catches up, then a little under the dwell
        t += DT
        rule.after_tick(t, np.zeros(3), 0.0, seen(far))
        if rule.phase(1) is not Phase.SETTLED:
            break
    beyond = t
    assert rule.phase(1) is Phase.FOLLOW
    # beyond the band for the dwell (plus the smoothing's lag), not before
    assert RULES.dwell <= beyond <= RULES.dwell + 4 * RULES.smoothing
    # back in the band before the dwell ends: the clock restarts
    rule = settled_rule()
    for k in range(1, 200):
        x = far if (k // 10) % 2 else COMFORTABLE  # 0.5 s out, 0.5 s back
        rule.after_tick(k * DT, np.zeros(3), 0.0, seen(x))
    assert rule.phase(1) is Phase.SETTLED


@pytest.mark.parametrize("nu", [2, 3])
def test_backs_off_slowly_to_the_comfortable_distance_then_holds(nu):
    """The person steps 0.4 m closer; the robot (integrating the reference command) backs off
    at most back_off_speed, straight away from them, and settles at the comfortable distance."""
    rule = settled_rule(nu)
    person = COMFORTABLE - 0.4
    pose, t, speeds = np.zeros(3), 0.0, []
    nominal = np.array([1.0, 0.0]) if nu == 2 else np.array([1.0, 0.0, 0.0])
    box = (np.array([0.0, -2.0]), np.array([1.5, 2.0]))
    if nu == 3:
        box = (np.array([0.0, -0.6, -2.0]), np.array([1.5, 0.6, 2.0]))
    for _ in range(200):
        t += DT
        command, low, high = rule.reference(nominal, *box, pose)
        command = np.minimum(np.maximum(command, low), high)
        assert low[0] >= -RULES.back_off_speed and command[0] <= 1e-12
        if nu == 3:
            assert abs(command[1]) < 1e-12  # straight away from a person straight ahead
        pose[0] += command[0] * DT
        speeds.append(-command[0])
        rule.after_tick(t, pose, abs(command[0]), seen(person))
    assert rule.phase(1) is Phase.SETTLED
    assert max(speeds) == pytest.approx(RULES.back_off_speed)
    assert person - pose[0] == pytest.approx(COMFORTABLE, abs=ARRIVAL_TOLERANCE + 0.01)


def test_a_back_off_is_short_and_a_settled_hold_lets_the_planner_leave():
    rule = settled_rule()
    person, pose, t = 0.2, np.zeros(3), 0.0  # far too close: more than back_off_distance short
    for _ in range(400):
        t += DT
        command, low, _ = rule.reference(np.array([0.0, 0.0]), np.zeros(2), np.ones(2), pose)
        pose[0] += max(command[0], low[0]) * DT
        rule.after_tick(t, pose, abs(command[0]), seen(person))
    assert -pose[0] == pytest.approx(RULES.back_off_distance, abs=0.02)
    assert rule.phase(1) is Phase.SETTLED  # and it stays: the budget is spent
    # settled: a nominal towards the person is held, one away from them is the planner's
    forward, _, _ = rule.reference(np.array([0.8, 0.3]), np.zeros(2), np.ones(2), pose)
    np.testing.assert_array_equal(forward, [0.0, 0.3])
    away = np.array([0.8, 0.0])
    turned = np.array([pose[0], pose[1], math.pi])  # facing away from the person
    np.testing.assert_array_equal(rule.reference(away, np.zeros(2), np.ones(2), turned)[0], away)


def test_the_rule_reads_tick_time_not_the_wall_clock():
    """The same inputs give the same phases whether the ticks are timed or counted."""
    timed, counted = settled_rule(), Equilibrium(RULES, 2, -1.0, DT)
    counted.after_tick(None, np.zeros(3), 0.0, seen(COMFORTABLE))
    far = COMFORTABLE + 0.4
    for k in range(1, 40):
        timed.after_tick(k * DT, np.zeros(3), 0.0, seen(far))
        counted.after_tick(None, np.zeros(3), 0.0, seen(far))
        assert timed.phase(1) is counted.phase(1)


def test_rules_are_validated_and_configured():
    for bad in ({"deadband": 0.0}, {"back_off_speed": 0.8}, {"dwell": -1.0}, {"smoothing": "x"}):
        with pytest.raises(ConfigError):
            EquilibriumRules(**bad)  # type: ignore[arg-type]
    assert FilterConfig().equilibrium == EquilibriumRules()
    off = FilterConfig(equilibrium=None)
    assert FilterConfig.from_dict({"equilibrium": False}).equilibrium is None
    custom = FilterConfig.from_dict({"equilibrium": {"deadband": 0.15}})
    assert custom.equilibrium == EquilibriumRules(deadband=0.15)
    with pytest.raises(ConfigError):
        FilterConfig.from_dict({"equilibrium": {"band": 0.15}})
    assert isinstance(SafetyFilter(off).arrival, ArrivalHold)
    assert isinstance(SafetyFilter(FilterConfig()).arrival, Equilibrium)


def test_toml_round_trip(tmp_path):
    for config in (FilterConfig(), FilterConfig(equilibrium=None)):
        path = tmp_path / "config.toml"
        config.to_toml(path)
        assert FilterConfig.from_toml(path).equilibrium == config.equilibrium


# --- in the filter: the one reversal ------------------------------------------------------------
def _closer(robot: str, **config) -> tuple[list[float], list[Phase | None], SafetyFilter]:
    """A forward nominal at an engaged person who steps 0.4 m closer once the robot rests."""
    filt = SafetyFilter(FilterConfig(robot=robot, time_limit=None, **config))
    pose, vx, phases = np.zeros(3), [], []
    where, rested = 6.0, 0
    for k in range(600):
        if rested >= 40 and where == 6.0:
            where = 5.6
        body = filt.smoother.velocity
        velocity = (body[0], 0.0) if filt.profile.nu == 2 else (body[0], body[1])
        person = Person(1, (where, 0.0), heading=math.pi, engaged=True)
        before = filt.arrival.phase(1) if isinstance(filt.arrival, Equilibrium) else None
        result = filt.step(
            Command(1.0), RobotState(tuple(pose[:2]), 0.0, velocity), [person], t=k * DT
        )
        assert result.status != "stop", result.reason
        pose[:2] += DT * np.array([result.command.vx, result.command.vy])
        rested = rested + 1 if abs(result.command.vx) < 1e-9 and k > 100 else 0
        vx.append(result.command.vx)
        phases.append(filt.arrival.phase(1) if isinstance(filt.arrival, Equilibrium) else None)
        # the filter declares every tick on which vx may oppose the nominal (the phase the
        # tick started in decides its command)
        assert result.diagnostics["backing_off"] == (before is Phase.BACK_OFF), k
    return vx, phases, filt


@pytest.mark.parametrize("robot", ROBOTS)
def test_vx_reverses_against_the_nominal_only_to_back_off_slowly(robot):
    vx, phases, filt = _closer(robot)
    backing = [v for v in vx if v < 0.0]
    assert backing, "the robot never backed off"
    bound = filt.config.equilibrium.back_off_speed
    assert min(backing) >= -bound - 1e-9
    # every reversing command is a back-off, or the shaped deceleration at its end (0.5 s)
    for k, v in enumerate(vx):
        if v < -1e-9:
            assert Phase.BACK_OFF in phases[max(k - 10, 0) : k + 1], k
    # without the rule: the arrival hold, never a reversal
    vx, _, filt = _closer(robot, equilibrium=None)
    assert min(vx) >= 0.0
    assert isinstance(filt.arrival, ArrivalHold)


# --- the step scenarios, closed loop, noisy tracker -----------------------------------------------
def _run(name: str, robot: str, seed: int, noise: tuple[float, float] | None = None):
    filt = make_filter(robot)
    settings = None
    if noise is not None:
        settings = PerceptionSettings(default_latency(filt.profile.t1, filt.config.dt), *noise)
    result = run_scenario(
        name,
        robot=robot,
        seed=seed,
        duration=40.0,
        settle=False,
        perception=settings,
        safety_filter=filt,
    )
    return result, interaction(result.log)


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("seed", [0, 1])
def test_step_closer_backs_off_to_the_comfortable_distance_within_3_s(robot, seed):
    """Tracker noise 5 cm / 0.15 m/s (the scenario's): one reversal (the back-off), within
    0.1 m of the comfortable distance within 3 s of the step, never towards the person while
    inside their safety distance, never reversing faster than back_off_speed."""
    result, found = _run("step-closer", robot, seed)
    assert found.step is not None and found.step > found.arrival
    assert found.restore_time is not None and found.restore_time <= 3.0
    assert found.reversals == 1 and found.reversals_after_step == 0
    assert found.fastest_reverse <= RULES.back_off_speed + 1e-6
    assert abs(found.final_distance - found.comfortable) <= TOLERANCE
    assert result.metrics.ticks_inside_safety_moving_towards == 0


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("seed", [0, 1])
def test_step_back_follows_within_3_s_with_position_noise(robot, seed):
    """5 cm of position noise (no velocity noise): no reversal, within 0.1 m within 3 s."""
    _, found = _run("step-back", robot, seed, (STEP_NOISE[0], 0.0))
    assert found.step is not None
    assert found.restore_time is not None and found.restore_time <= 3.0
    assert found.reversals == 0
    assert abs(found.final_distance - found.comfortable) <= TOLERANCE


@pytest.mark.parametrize("robot", ROBOTS)
def test_step_back_with_velocity_noise_follows_without_oscillating(robot):
    """With 0.15 m/s of velocity noise too (the scenario's) the follow is slowed by the braking
    rows and the monitor, which take the noise for a person walking at the robot (docs/filter.md
    section 11): it still never reverses, never comes closer than the band and gets back to
    where it had settled."""
    _, found = _run("step-back", robot, 0)
    assert found.step is not None and found.travel_after_step > 0.3
    assert found.reversals == 0
    assert found.settled_distance is not None
    assert found.final_distance <= found.settled_distance + TOLERANCE
    assert found.final_distance >= found.comfortable - TOLERANCE


def test_velocity_noise_alone_forbids_approaching_a_standing_person_near_the_target():
    """Why the follow is slow with velocity noise (docs/filter.md section 11): 0.10 m short of
    the comfortable distance of a person standing still, exact velocities never block an
    approach, while 0.15 m/s of white velocity noise blocks it on a share of the ticks (Eq. 1
    reads the noise as walking), more than 0.05 m/s does."""
    assert blocked_fraction("scout_mini", 0.0, 0.10, ticks=60) == 0.0
    calm = blocked_fraction("scout_mini", 0.05, 0.10, ticks=300)
    noisy = blocked_fraction("scout_mini", 0.15, 0.10, ticks=300)
    assert noisy > 0.1 and noisy > calm + 0.05


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tracker_noise_without_a_step_never_moves_the_robot_after_arriving(robot, seed):
    """approach-standing seen through 5 cm / 0.15 m/s of tracker noise, 40 s: once at rest in
    front of the person the robot does not move again (the deceleration's last millimetre
    aside) and its commands there are exactly zero."""
    result, found = _run("approach-standing", robot, seed, STEP_NOISE)
    assert found.arrival is not None and found.arrival < 25.0
    assert found.travel_after_arrival <= 0.002
    assert found.reversals == 0
    k = round((found.arrival + 0.5) / result.log.dt)
    commands = result.log.commands()[k:, :2]
    assert np.abs(commands).max() < 1e-9


def test_rules_dataclass_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        RULES.deadband = 0.2  # type: ignore[misc]
