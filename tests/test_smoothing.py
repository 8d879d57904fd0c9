"""ruckig shaping: acceleration and jerk limits, emergency stop, proposals vs commits."""

from __future__ import annotations

import numpy as np
import pytest

from safety_filter.config import RobotProfile
from safety_filter.smoothing import CommandSmoother

DT = 0.05


@pytest.mark.parametrize("name", ["scout_mini", "go1"])
@pytest.mark.parametrize("side", [1.0, -1.0])
def test_normal_shaping_respects_acceleration_and_jerk(name, side):
    """Targets on one side of zero per axis: ruckig's own profile, never cut."""
    profile = RobotProfile.preset(name)
    smoother = CommandSmoother(profile, DT)
    rng = np.random.default_rng(8)
    acc_limit, jerk_limit = np.array(profile.max_acceleration), np.array(profile.max_jerk)
    previous_accel = smoother.acceleration.copy()
    previous_velocity = smoother.velocity.copy()
    limit = np.array(profile.max_velocity if side > 0 else profile.min_velocity)
    for tick in range(600):
        if tick % 15 == 0:
            target = rng.uniform(0.2, 1.0, profile.nu) * limit
        proposal = smoother.propose(target)
        smoother.commit(proposal)
        assert proposal.ok
        assert np.all(np.abs(proposal.acceleration) <= acc_limit + 1e-9)
        assert np.all(np.abs(proposal.acceleration - previous_accel) <= jerk_limit * DT + 1e-9)
        assert np.all(np.abs(proposal.velocity - previous_velocity) <= acc_limit * DT + 1e-9)
        previous_accel, previous_velocity = proposal.acceleration, proposal.velocity


@pytest.mark.parametrize("name", ["scout_mini", "go1"])
def test_emergency_stop_reaches_rest_within_its_limits(name):
    profile = RobotProfile.preset(name)
    smoother = CommandSmoother(profile, DT)
    for _ in range(60):
        smoother.commit(smoother.propose(np.array(profile.max_velocity) * 0.8))
    limit = np.array(profile.emergency_deceleration)
    for _ in range(100):
        proposal = smoother.propose_stop()
        assert np.all(np.abs(proposal.acceleration) <= limit + 1e-9)
        smoother.commit(proposal)
    np.testing.assert_allclose(smoother.velocity, 0.0, atol=1e-9)


def test_proposal_is_not_executed_until_committed():
    smoother = CommandSmoother(RobotProfile.preset("scout_mini"), DT)
    proposal = smoother.propose(np.array([1.0, 0.0]))
    assert proposal.velocity[0] > 0
    np.testing.assert_array_equal(smoother.velocity, 0.0)
    smoother.commit(proposal)
    np.testing.assert_array_equal(smoother.velocity, proposal.velocity)
    smoother.reset()
    np.testing.assert_array_equal(smoother.velocity, 0.0)


def test_leaving_an_emergency_stop_does_not_overshoot():
    """Interrupting the emergency stop by a normal target of zero: the emergency limits carry
    on until the normal jerk can take over, so the velocity never crosses zero."""
    profile = RobotProfile.preset("scout_mini")
    smoother = CommandSmoother(profile, DT)
    for _ in range(40):
        smoother.commit(smoother.propose(np.array([0.3, 0.0])))
    for _ in range(5):
        smoother.commit(smoother.propose_stop())
    for _ in range(40):
        proposal = smoother.propose(np.zeros(2))
        smoother.commit(proposal)
        assert proposal.velocity[0] >= -1e-9
    np.testing.assert_allclose(smoother.velocity, 0.0, atol=1e-9)


def _driven(profile, velocity, steps=40):
    smoother = CommandSmoother(profile, DT)
    for _ in range(steps):
        smoother.commit(smoother.propose(np.asarray(velocity, float)))
    return smoother


@pytest.mark.parametrize("name", ["scout_mini", "go1"])
def test_emergency_stop_only_slows_down_on_every_axis(name):
    """Issue 13 item 7: stopping while accelerating never speeds up, never reverses."""
    profile = RobotProfile.preset(name)
    for signs in ([1, 1, 1], [1, -1, -1], [-1, 1, 1]):
        start = np.array(profile.max_velocity) * np.array(signs[: profile.nu]) * 0.7
        smoother = _driven(profile, start, steps=3)  # still accelerating
        assert np.all(np.abs(smoother.acceleration) > 0)
        for _ in range(80):
            before = smoother.velocity.copy()
            proposal = smoother.propose_stop()
            smoother.commit(proposal)
            assert np.all(np.abs(proposal.velocity) <= np.abs(before) + 1e-12)
            assert np.all(proposal.velocity * before >= 0.0)
        np.testing.assert_allclose(smoother.velocity, 0.0, atol=1e-9)


def test_leaving_an_emergency_stop_uses_the_normal_limits():
    """Issue 13 item 6: after a stop at the emergency limits the next commands stay within the
    normal acceleration and the velocity range (Go1 yaw: +2 rad/s, stop, then -2 rad/s)."""
    profile = RobotProfile.preset("go1")
    smoother = _driven(profile, [0.0, 0.0, 2.0], steps=10)
    for _ in range(6):
        smoother.commit(smoother.propose_stop())
    normal = np.array(profile.max_acceleration)
    for _ in range(60):
        proposal = smoother.propose(np.array([0.0, 0.0, -2.0]))
        smoother.commit(proposal)
        assert np.all(np.abs(proposal.acceleration) <= normal + 1e-9)
        assert np.all(proposal.velocity >= np.array(profile.min_velocity) - 1e-12)
    np.testing.assert_allclose(smoother.velocity[2], -2.0, atol=1e-9)


def test_a_reversed_target_is_followed_within_the_normal_limits():
    """The target turns negative while the command accelerates forward: the planner asked for
    the reversal, so it is followed jerk-limited (no cut)."""
    profile = RobotProfile.preset("scout_mini")
    smoother = _driven(profile, [1.0, 0.0], steps=4)
    accel, jerk = np.array(profile.max_acceleration), np.array(profile.max_jerk)
    for _ in range(60):
        before = smoother.acceleration.copy()
        proposal = smoother.propose(np.array([-0.5, 0.0]))
        smoother.commit(proposal)
        assert np.all(np.abs(proposal.acceleration) <= accel + 1e-9)
        assert np.all(np.abs(proposal.acceleration - before) <= jerk * DT + 1e-9)
    np.testing.assert_allclose(smoother.velocity[0], -0.5, atol=1e-9)


def test_a_target_of_zero_never_reverses_through_zero():
    """Braking at full deceleration (towards a reverse target) when the target becomes zero
    near standstill: ruckig alone would overshoot to about -0.02 m/s; the command stops at
    zero instead."""
    profile = RobotProfile.preset("scout_mini")
    smoother = _driven(profile, [1.5, 0.0], steps=60)
    while smoother.velocity[0] > 0.1:
        smoother.commit(smoother.propose(np.array([-1.0, 0.0])))
    assert smoother.acceleration[0] == pytest.approx(-1.0)
    for _ in range(40):
        smoother.commit(smoother.propose(np.zeros(2)))
        assert smoother.velocity[0] >= 0.0


def test_start_beyond_the_velocity_range_is_clipped():
    profile = RobotProfile.preset("scout_mini")
    smoother = CommandSmoother(profile, DT)
    assert smoother.reset(np.array([5.0, 50.0])) == pytest.approx(48.0)
    np.testing.assert_array_equal(smoother.velocity, profile.max_velocity)
    assert smoother.reset(np.array([0.5, 0.1])) == 0.0


def test_a_ruckig_failure_falls_back_to_clipped_arithmetic(monkeypatch):
    """If ruckig raises (it did on absurd states), the step is an acceleration-limited move."""
    profile = RobotProfile.preset("go1")
    smoother = _driven(profile, [1.0, 0.0, 0.0], steps=30)

    def refuse(*_args):
        raise ValueError("-101 is not a valid Result")

    monkeypatch.setattr(smoother, "_otg", type("Refusing", (), {"update": refuse})())
    before = smoother.velocity.copy()
    proposal = smoother.propose_stop()
    assert not proposal.ok
    step = np.array(profile.emergency_deceleration) * DT
    np.testing.assert_allclose(proposal.velocity, np.maximum(before - step, 0.0), atol=1e-12)
