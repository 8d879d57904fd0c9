"""ruckig shaping: acceleration and jerk limits, emergency stop, proposals vs commits."""

from __future__ import annotations

import numpy as np
import pytest

from safety_filter.config import RobotProfile
from safety_filter.smoothing import CommandSmoother

DT = 0.05


@pytest.mark.parametrize("name", ["scout_mini", "go1"])
def test_normal_shaping_respects_acceleration_and_jerk(name):
    profile = RobotProfile.preset(name)
    smoother = CommandSmoother(profile, DT)
    rng = np.random.default_rng(8)
    acc_limit, jerk_limit = np.array(profile.max_acceleration), np.array(profile.max_jerk)
    previous_accel = smoother.acceleration.copy()
    previous_velocity = smoother.velocity.copy()
    for tick in range(600):
        if tick % 15 == 0:
            target = rng.uniform(profile.min_velocity, profile.max_velocity)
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
