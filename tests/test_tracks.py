"""Track hold: a person missing from one tick's input is still considered (predicted, flagged)."""

from __future__ import annotations

import pytest

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter
from safety_filter.exceptions import ConfigError
from safety_filter.tracks import TrackHold


def test_vanished_person_is_held_at_the_constant_velocity_prediction_until_the_hold_ends():
    tracks = TrackHold(0.5)
    walker = Person(7, (2.0, 0.0), (-1.0, 0.5))
    assert tracks.update([walker], 0.0) == ([walker], [])
    people, held = tracks.update([], 0.2)
    assert held == [7] and people[0].position == pytest.approx((1.8, 0.1))
    assert people[0].velocity == walker.velocity
    assert tracks.update([], 0.6) == ([], [])  # past the hold time: forgotten
    tracks.update([walker], 1.0)
    tracks.reset()
    assert tracks.update([], 1.1) == ([], [])


def test_one_dropped_detection_does_not_pass_the_nominal():
    filt = SafetyFilter(FilterConfig(robot="go1"))
    assert filt.config.track_hold == pytest.approx(filt.profile.t1 + filt.profile.t2)
    person = Person(1, (1.2, 0.0))
    for k in range(20):
        filt.step(Command(0.5), RobotState(), [person], t=k * 0.05)
    result = filt.step(Command(0.5), RobotState(), [], t=1.0)
    assert result.status != "free" and result.command.vx < 0.5
    assert result.diagnostics["held_people"] == [1]
    assert [p["id"] for p in result.diagnostics["people"]] == [1]


def test_track_hold_is_validated_and_can_be_switched_off():
    with pytest.raises(ConfigError):
        FilterConfig(robot="go1", track_hold=-1.0)
    filt = SafetyFilter(FilterConfig(robot="go1", track_hold=0.0))
    filt.step(Command(0.5), RobotState(), [Person(1, (1.2, 0.0))], t=0.0)
    assert filt.step(Command(0.5), RobotState(), [], t=0.05).status == "free"


def test_held_people_are_bounded_by_the_limit_nearest_first():
    """500 people vanish at once: only the ``limit`` nearest to the robot are held (the filter
    considers its K nearest anyway; this bounds the cost of a tick)."""
    from safety_filter.tracks import TrackHold
    from safety_filter.types import Person

    hold = TrackHold(1.0)
    crowd = [Person(i, (1.0 + i, 0.0)) for i in range(500)]
    hold.update(crowd, 0.0)
    people, held = hold.update([], 0.1, near=(0.0, 0.0), limit=20)
    assert held == list(range(20))
    assert [p.position for p in people] == [(1.0 + i, 0.0) for i in range(20)]
