"""The filter's contract at the edges (issue 13 items 1-9): step never raises, rejects what is
finite but meaningless, never exceeds the velocity limits, stops only slow down, never reverses
against the nominal, and judges people where they are now."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter
from safety_filter.exceptions import InvalidInputError

DT = 0.05


def fresh(robot: str = "scout_mini", **settings) -> SafetyFilter:
    """A filter without a wall-clock limit: outcomes never depend on machine load."""
    settings.setdefault("time_limit", None)
    return SafetyFilter(FilterConfig(robot=robot, native="off", **settings))


def behind_the_back(value, **fields):
    """``value`` with ``fields`` set past the frozen dataclass's validation."""
    for name, item in fields.items():
        object.__setattr__(value, name, item)
    return value


def within_limits(filt: SafetyFilter, command: Command) -> bool:
    axes = np.array(command.as_tuple())[[0, 2] if filt.profile.nu == 2 else [0, 1, 2]]
    return bool(
        np.all(axes <= np.array(filt.profile.max_velocity) + 1e-12)
        and np.all(axes >= np.array(filt.profile.min_velocity) - 1e-12)
    )


# --- item 1: it raises -------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: Command(vx=10**400), "Command.vx"),
        (lambda: Person(1, position=(10**400, 0)), "Person.position[0]"),
        (lambda: RobotState(yaw=10**400), "RobotState.yaw"),
    ],
)
def test_constructors_reject_bignums_naming_the_field(make, field):
    with pytest.raises(InvalidInputError, match=re_escape(field)):
        make()


def re_escape(text: str) -> str:
    import re

    return re.escape(text)


@pytest.mark.parametrize(
    ("nominal", "people", "t", "field"),
    [
        (Command(0.5), [], 10**400, "t"),
        (behind_the_back(Command(0.5), vx=10**400), [], 0.0, "nominal.vx"),
        (
            Command(0.5),
            [behind_the_back(Person(1, (2.0, 0.0)), position=(10**400, 0))],
            0.0,
            "people[0].position",
        ),
    ],
)
def test_bignums_behind_the_constructor_are_invalid_input(nominal, people, t, field):
    result = fresh().step(nominal, RobotState(), people, t=t)
    assert result.status == "invalid_input" and result.reason.startswith(field)


@pytest.mark.parametrize(("robot", "speed"), [("go1", 1e5), ("scout_mini", 1e4)])
def test_absurd_measured_velocity_is_invalid_and_later_ticks_recover(robot, speed):
    filt = fresh(robot)
    result = filt.step(Command(0.3), RobotState(velocity=(speed, 0.0)), t=0.0)
    assert result.status == "invalid_input" and result.reason.startswith("robot.velocity")
    assert within_limits(filt, result.command)
    for k in range(1, 40):
        result = filt.step(Command(0.3), RobotState(velocity=(0.0, 0.0)), t=k * DT)
        assert result.status in ("free", "constrained"), result.reason
    assert result.command.vx > 0.2


def test_warnings_as_errors_never_become_the_loops_exceptions():
    """An engaged person outside the rubber sheet's height domain (clamped): no DomainWarning
    escapes step, and the tick is not a stop."""
    filt = fresh()
    person = Person(1, (3.0, 0.0), height_cm=200, engaged=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for k in range(5):
            result = filt.step(Command(0.5), RobotState(), [person], t=k * DT)
            assert result.status in ("free", "constrained"), result.reason


def test_any_fault_inside_the_tick_is_a_flagged_stop(monkeypatch):
    filt = fresh("go1")
    filt.step(Command(0.8), RobotState(), [Person(1, (3.0, 1.0))], t=0.0)

    def broken(*_args, **_kwargs):
        raise LookupError("a bug")

    monkeypatch.setattr(filt.builder, "build", broken)
    result = filt.step(Command(0.8), RobotState(), [Person(1, (3.0, 1.0))], t=DT)
    assert result.status == "stop" and "LookupError" in result.reason


def test_the_emergency_path_itself_cannot_raise(monkeypatch):
    """If shaping the stop fails too, a plain deceleration at the emergency limits is sent and
    the next clean tick recovers."""
    filt = fresh("go1")
    for k in range(20):
        filt.step(Command(1.0), RobotState(), t=k * DT)
    speed = filt.smoother.velocity[0]

    def broken():
        raise RuntimeError("ruckig")

    monkeypatch.setattr(filt.smoother, "propose_stop", broken)
    result = filt.step(behind_the_back(Command(1.0), vx=math.nan), RobotState(), t=20 * DT)
    assert result.status == "invalid_input"
    decel = filt.profile.emergency_deceleration[0]
    assert result.command.vx == pytest.approx(max(speed - decel * DT, 0.0))
    monkeypatch.undo()
    assert filt.step(Command(1.0), RobotState(), t=21 * DT).status in ("free", "constrained")


# --- item 2: meaningless magnitudes ------------------------------------------------------------
@pytest.mark.parametrize(
    ("robot_state", "people", "field"),
    [
        (RobotState(yaw=1e16), [Person(1, (0.6, 0.0))], "robot.yaw"),
        (RobotState(position=(2e6, 0.0)), [], "robot.position"),
        (RobotState(velocity=(16.0, 0.0)), [], "robot.velocity"),  # > 10 x 1.5 m/s
        (RobotState(yaw_rate=25.0), [], "robot.yaw_rate"),  # > 10 x 2 rad/s
        (RobotState(), [Person(1, (2e6, 0.0))], "people[0].position"),
        (RobotState(), [Person(1, (2.0, 0.0), heading=1e16)], "people[0].heading"),
        (RobotState(), [Person(1, (2.0, 0.0), velocity=(40.0, 0.0))], "people[0].velocity"),
        (RobotState(), [Person(1, (2.0, 0.0), radius=50.0)], "people[0].radius"),
    ],
)
def test_finite_but_meaningless_values_are_invalid_input(robot_state, people, field):
    result = fresh().step(Command(0.8), robot_state, people, t=0.0)
    assert result.status == "invalid_input" and result.reason.startswith(field), result.reason
    assert result.command.vx == 0.0


def test_huge_yaw_no_longer_drives_at_a_person():
    """Issue 13 item 2: with yaw 1e16 the bearings collapsed and the robot drove at a person
    0.6 m ahead; now every such tick is an emergency stop."""
    filt = fresh("go1")
    for k in range(40):
        result = filt.step(Command(1.0), RobotState(yaw=1e16), [Person(1, (0.6, 0.0))], t=k * DT)
        assert result.status == "invalid_input" and result.command.vx == 0.0


# --- item 3: fields step did not check --------------------------------------------------------
@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("height_cm", math.nan),
        ("height_cm", "tall"),
        ("age", math.nan),
        ("age", -3.0),
        ("gender", "robot"),
        ("gender", 7),
    ],
)
def test_garbage_attributes_are_invalid_input_naming_the_field(field, value):
    filt = fresh()
    person = behind_the_back(Person(1, (2.0, 0.0), engaged=True), **{field: value})
    result = filt.step(Command(0.5), RobotState(), [person], t=0.0)
    assert result.status == "invalid_input" and result.reason.startswith(f"people[0].{field}")
    # the garbage person was never accepted, so the track hold does not keep it
    assert filt.step(Command(0.5), RobotState(), [], t=DT).status == "free"


# --- item 4: t = None after times -------------------------------------------------------------
def test_none_time_after_timed_ticks_is_invalid_until_reset():
    filt = fresh()
    assert filt.step(Command(0.2), RobotState(), t=10.0).status == "free"
    result = filt.step(Command(0.2), RobotState(), t=None)
    assert result.status == "invalid_input" and result.reason.startswith("t:")
    assert filt.step(Command(0.2), RobotState(), t=5.0).status == "invalid_input"
    filt.reset()
    assert filt.step(Command(0.2), RobotState(), t=None).status == "free"


# --- item 5: never above the velocity limits ----------------------------------------------------
def test_first_tick_from_a_measured_velocity_beyond_the_limits_is_a_flagged_stop():
    filt = fresh()
    result = filt.step(Command(1.0), RobotState(velocity=(5.0, 0.0), yaw_rate=10.0), t=0.0)
    assert result.status == "stop" and "beyond the robot's limits" in result.reason
    assert within_limits(filt, result.command)
    assert result.command.vx <= 1.5 and result.command.wz <= 2.0


def test_odometry_noise_just_beyond_the_limits_is_only_clipped():
    filt = fresh()
    result = filt.step(Command(1.5), RobotState(velocity=(1.52, 0.0)), t=0.0)
    assert result.status in ("free", "constrained") and result.command.vx <= 1.5


def test_nominal_above_the_limits_is_clamped():
    filt = fresh()
    for k in range(80):
        result = filt.step(Command(3.0, 0.0, -9.0), RobotState(), t=k * DT)
        assert within_limits(filt, result.command)
        assert result.status == "constrained"
    assert result.command.vx == pytest.approx(1.5) and result.command.wz == pytest.approx(-2.0)


# --- item 6: recovery after an emergency stop ---------------------------------------------------
def test_recovery_after_an_emergency_stop_uses_the_normal_limits():
    filt = fresh("go1")
    bad = behind_the_back(Command(0.0, 0.0, 2.0), wz=math.nan)
    sequence = [Command(0.0, 0.0, 2.0)] * 10 + [bad] * 6 + [Command(0.0, 0.0, -2.0)] * 40
    previous, stopped = 0.0, False
    normal = filt.profile.max_acceleration[2] * DT + 1e-9
    for k, nominal in enumerate(sequence):
        result = filt.step(nominal, RobotState(), t=k * DT)
        wz = result.command.wz
        assert abs(wz) <= 2.0 + 1e-12
        if stopped and result.status != "invalid_input":
            assert abs(wz - previous) <= normal
        stopped = stopped or result.status == "invalid_input"
        previous = wz
    assert previous == pytest.approx(-2.0)


# --- item 7: an emergency stop only slows down -------------------------------------------------
def test_an_emergency_stop_never_speeds_up():
    filt = fresh()
    previous = 0.0
    for k in range(5):
        previous = filt.step(Command(1.5), RobotState(), t=k * DT).command.vx
    bad = behind_the_back(Command(1.5), vx=math.nan)
    for k in range(5, 40):
        vx = filt.step(bad, RobotState(), t=k * DT).command.vx
        assert 0.0 <= vx <= previous
        previous = vx


def test_an_emergency_stop_never_reverses_through_zero():
    """Go1 driving forward, then commanded reverse, invalid input just before zero."""
    filt = fresh("go1")
    k = 0
    for k in range(30):
        filt.step(Command(1.0), RobotState(), t=k * DT)
    vx = 1.0
    while vx > 0.1:
        k += 1
        vx = filt.step(Command(-1.0), RobotState(), t=k * DT).command.vx
    assert vx > 0.0
    bad = behind_the_back(Command(-1.0), vx=math.inf)
    for tick in range(k + 1, k + 20):
        result = filt.step(bad, RobotState(), t=tick * DT)
        assert result.status == "invalid_input" and result.command.vx >= 0.0


# --- item 8: no reversing the planner did not ask for -----------------------------------------
@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_no_reverse_against_a_forward_nominal_when_a_person_walks_at_the_robot(robot):
    filt = fresh(robot)
    for k in range(160):
        t = k * DT
        person = Person(1, (6.0 - 1.0 * t, 0.05), velocity=(-1.0, 0.0))
        result = filt.step(Command(0.8), RobotState(), [person], t=t)
        assert result.command.vx >= 0.0
        assert within_limits(filt, result.command)


def test_only_vx_keeps_the_nominals_direction_sideways_and_yaw_are_free():
    filt = fresh("go1")
    low, high = filt._command_box(np.array([0.0, -0.1, 0.3]))
    np.testing.assert_array_equal(low, [0.0, -0.6, -2.0])
    np.testing.assert_array_equal(high, [1.5, 0.6, 2.0])
    low, high = filt._command_box(np.array([-0.5, 0.2, 0.3]))
    np.testing.assert_array_equal(low, [-1.0, -0.6, -2.0])
    np.testing.assert_array_equal(high, [0.0, 0.6, 2.0])
    permissive = fresh("go1", allow_reverse=True)._command_box(np.array([0.5, 0.0, 0.0]))
    np.testing.assert_array_equal(permissive[0], [-1.0, -0.6, -2.0])


# --- item 9: people judged where they are now --------------------------------------------------
def test_declared_perception_latency_predicts_people_to_the_tick_time():
    person = Person(1, (3.0, 0.0), velocity=(-1.0, 0.0))
    plain = fresh("go1").step(Command(0.0), RobotState(), [person], t=0.0)
    late = fresh("go1", perception_latency=0.2).step(Command(0.0), RobotState(), [person], t=0.0)
    (seen,) = plain.diagnostics["people"]
    (now,) = late.diagnostics["people"]
    assert seen["distance"] == pytest.approx(3.0)
    assert now["distance"] == pytest.approx(2.8)
