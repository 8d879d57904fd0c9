"""Perception: latency, noise, dropout, determinism."""

from __future__ import annotations

import pytest

from safety_filter.exceptions import InvalidInputError
from safety_filter.sim import ConstantVelocity, Perception, PerceptionSettings


def observe_walk(perception: Perception, ticks: int, dt: float = 0.05):
    model = ConstantVelocity(1, (0.0, 0.0), (1.0, 0.0))
    return [perception.observe(k * dt, model.people(k * dt)) for k in range(ticks)]


def test_latency_delays_what_is_seen():
    seen = observe_walk(Perception(PerceptionSettings(latency=0.15)), 20)
    # Nothing 0.15 s old yet: the start of the run is seen (the tracker ran before).
    assert seen[0][0].position == seen[2][0].position == (0.0, 0.0)
    assert seen[3][0].position == pytest.approx((0.0, 0.0))  # at t = 0.15 the t = 0 snapshot
    assert seen[19][0].position == pytest.approx((0.8, 0.0))  # t = 0.95 sees t = 0.80


def test_zero_latency_sees_the_present():
    seen = observe_walk(Perception(PerceptionSettings(latency=0.0)), 5)
    assert seen[4][0].position == pytest.approx((0.2, 0.0))


def test_noise_and_dropout_are_seeded():
    settings = PerceptionSettings(latency=0.0, position_noise=0.05, velocity_noise=0.1, dropout=0.3)
    a = observe_walk(Perception(settings, seed=7), 200)
    b = observe_walk(Perception(settings, seed=7), 200)
    c = observe_walk(Perception(settings, seed=8), 200)
    assert a == b and a != c
    missing = sum(not tick for tick in a)
    assert 30 < missing < 90  # about 30 % of 200
    errors = [tick[0].position[1] for tick in a if tick]
    assert 0.02 < (sum(e * e for e in errors) / len(errors)) ** 0.5 < 0.08


@pytest.mark.parametrize(
    "kwargs", [{"latency": -0.1}, {"dropout": 1.0}, {"position_noise": float("nan")}]
)
def test_bad_settings_rejected(kwargs):
    with pytest.raises(InvalidInputError):
        PerceptionSettings(**kwargs)
