"""The simulated base: acceleration limits, unicycle vs holonomic, integration."""

from __future__ import annotations

import math

import pytest

from safety_filter.exceptions import ConfigError
from safety_filter.sim import BaseLimits, SimulatedBase
from safety_filter.types import Command, RobotState

UNICYCLE = BaseLimits(
    "unicycle", (1.5, 0.0, 2.0), (-1.0, 0.0, -2.0), (1.0, 0.0, 2.0), (2.5, 0.0, 5.0)
)
HOLONOMIC = BaseLimits(
    "holonomic", (1.5, 0.6, 2.0), (-1.0, -0.6, -2.0), (1.5, 1.0, 3.0), (3.0, 2.0, 6.0)
)


def test_acceleration_and_deceleration_limits():
    base = SimulatedBase(UNICYCLE, RobotState())
    speeds = [base.step(Command(1.0), 0.05).body_velocity()[0] for _ in range(30)]
    assert speeds[0] == pytest.approx(0.05)  # 1.0 m/s^2 * 0.05 s
    assert speeds[-1] == pytest.approx(1.0)  # reached after 1 s, then held
    slowing = [base.step(Command.zero(), 0.05).body_velocity()[0] for _ in range(10)]
    assert slowing[0] == pytest.approx(1.0 - 2.5 * 0.05)
    assert slowing[-1] == 0.0


def test_velocity_range_is_enforced():
    base = SimulatedBase(UNICYCLE, RobotState())
    for _ in range(200):
        state = base.step(Command(5.0, 0.0, -9.0), 0.05)
    assert state.body_velocity()[0] == pytest.approx(1.5)
    assert state.yaw_rate == pytest.approx(-2.0)


def test_unicycle_ignores_lateral_command():
    base = SimulatedBase(UNICYCLE, RobotState(yaw=math.pi / 2))
    for _ in range(40):
        state = base.step(Command(0.5, 0.5, 0.0), 0.05)
    assert state.position[0] == pytest.approx(0.0, abs=1e-12)
    assert state.position[1] > 0.5
    assert state.body_velocity()[1] == pytest.approx(0.0, abs=1e-12)


def test_holonomic_moves_sideways():
    base = SimulatedBase(HOLONOMIC, RobotState())
    for _ in range(40):
        state = base.step(Command(0.0, 0.5, 0.0), 0.05)
    assert state.velocity == pytest.approx((0.0, 0.5))
    assert state.position[1] > 0.7 and state.position[0] == pytest.approx(0.0)


def test_constant_turn_follows_a_circle():
    # Start already at (v, w) = (1, 1): a circle of radius 1 about (0, 1).
    base = SimulatedBase(UNICYCLE, RobotState((0.0, 0.0), 0.0, (1.0, 0.0), 1.0))
    for _ in range(round(math.pi / 0.01)):
        state = base.step(Command(1.0, 0.0, 1.0), 0.01)
    assert state.position == pytest.approx((0.0, 2.0), abs=2e-3)


def test_bad_limits_rejected():
    with pytest.raises(ConfigError):
        BaseLimits("tracked", (1, 0, 1), (-1, 0, -1), (1, 0, 1), (1, 0, 1))
    with pytest.raises(ConfigError):
        BaseLimits("unicycle", (1, 0, 1), (-1, 0, -1), (-1, 0, 1), (1, 0, 1))


def test_reversing_brakes_to_zero_then_accelerates():
    base = SimulatedBase(UNICYCLE, RobotState((0.0, 0.0), 0.0, (0.1, 0.0), 0.0))
    first = base.step(Command(-1.0), 0.05).body_velocity()[0]
    assert first == 0.0  # braking at 2.5 m/s^2 would overshoot 0: stops there this tick
    second = base.step(Command(-1.0), 0.05).body_velocity()[0]
    assert second == pytest.approx(-0.05)  # then reverse at the 1.0 m/s^2 acceleration limit
