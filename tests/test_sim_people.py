"""People models: standing, constant velocity, waypoints, replay, social force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from safety_filter.exceptions import InvalidInputError
from safety_filter.sim import (
    ConstantVelocity,
    Replay,
    SocialForceAgent,
    SocialForceCrowd,
    Standing,
    WaypointWalker,
    synthesise_crowd,
)
from safety_filter.types import RobotState


def test_standing():
    (p,) = Standing(1, (2.0, 3.0), heading=math.pi, engaged=True).people(5.0)
    assert p.position == (2.0, 3.0) and p.velocity == (0.0, 0.0)
    assert p.heading == math.pi and p.engaged


def test_constant_velocity_waits_then_walks():
    model = ConstantVelocity(1, (0.0, 0.0), (1.0, 0.5), start_time=2.0)
    (before,) = model.people(1.0)
    assert before.position == (0.0, 0.0) and before.velocity == (0.0, 0.0)
    (after,) = model.people(4.0)
    assert after.position == pytest.approx((2.0, 1.0)) and after.velocity == (1.0, 0.5)
    assert after.heading == pytest.approx(math.atan2(0.5, 1.0))


def test_waypoint_walker_follows_polyline_and_stops():
    walker = WaypointWalker(1, ((0, 0), (3, 0), (3, 4)), speed=1.0, final_heading=0.5)
    assert walker.arrival_time == pytest.approx(7.0)
    (p,) = walker.people(2.0)
    assert p.position == pytest.approx((2.0, 0.0)) and p.velocity == pytest.approx((1.0, 0.0))
    (p,) = walker.people(5.0)
    assert p.position == pytest.approx((3.0, 2.0)) and p.velocity == pytest.approx((0.0, 1.0))
    (p,) = walker.people(9.0)
    assert p.position == pytest.approx((3.0, 4.0)) and p.velocity == (0.0, 0.0)
    assert p.heading == 0.5


@pytest.mark.parametrize(
    "kwargs",
    [{"waypoints": ((0, 0),), "speed": 1.0}, {"waypoints": ((0, 0), (1, 0)), "speed": 0.0}],
)
def test_waypoint_walker_rejects_bad_input(kwargs):
    with pytest.raises(InvalidInputError):
        WaypointWalker(1, **kwargs)


def test_replay_maps_time_and_offset():
    tracks = synthesise_crowd(seed=1, count=4, duration=10.0)
    model = Replay(tracks, start=3.0, offset=(1.0, -2.0))
    expected = tracks.people(5.0)
    got = model.people(2.0)
    assert [p.id for p in got] == [p.id for p in expected]
    for a, b in zip(got, expected, strict=True):
        assert a.position == pytest.approx((b.position[0] + 1.0, b.position[1] - 2.0))


def run_crowd(crowd: SocialForceCrowd, robot: RobotState | None, seconds: float, dt: float = 0.05):
    min_gap = math.inf
    for k in range(round(seconds / dt)):
        crowd.advance(k * dt, dt, robot)
        if robot is not None:
            d = np.hypot(*(crowd.position - np.asarray(robot.position)).T)
            min_gap = min(min_gap, float(d.min()))
    return min_gap


def test_social_force_walker_reaches_goal_and_stops():
    crowd = SocialForceCrowd([SocialForceAgent(1, (0.0, 0.0), (5.0, 0.0), desired_speed=1.0)])
    run_crowd(crowd, None, 12.0)
    (p,) = crowd.people(12.0)
    assert math.hypot(p.position[0] - 5.0, p.position[1]) < 0.4
    assert p.speed < 0.05


def test_social_force_walker_avoids_a_standing_robot():
    # Walking straight at a robot standing in the way: the walker goes around it.
    crowd = SocialForceCrowd([SocialForceAgent(1, (0.0, 0.05), (8.0, 0.05), desired_speed=1.2)])
    gap = run_crowd(crowd, RobotState((4.0, 0.0)), 12.0)
    assert gap > 0.5  # centres never closer than ~ the two bodies plus a little
    (p,) = crowd.people(12.0)
    assert p.position[0] > 7.0


def test_social_force_walkers_keep_apart():
    agents = [
        SocialForceAgent(1, (0.0, 0.0), (8.0, 0.0)),
        SocialForceAgent(2, (8.0, 0.1), (0.0, 0.1)),
    ]
    crowd = SocialForceCrowd(agents)
    closest = math.inf
    for k in range(200):
        crowd.advance(k * 0.05, 0.05, None)
        closest = min(closest, float(np.hypot(*(crowd.position[0] - crowd.position[1]))))
    assert closest > 0.45


def test_social_force_rejects_duplicate_ids():
    with pytest.raises(InvalidInputError):
        SocialForceCrowd([SocialForceAgent(1, (0, 0), (1, 0)), SocialForceAgent(1, (2, 0), (3, 0))])


def test_synthetic_crowd_is_deterministic():
    a, b = (
        synthesise_crowd(seed=5, count=6, duration=10.0),
        synthesise_crowd(seed=5, count=6, duration=10.0),
    )
    for ta, tb in zip(a.tracks, b.tracks, strict=True):
        np.testing.assert_array_equal(ta.position, tb.position)
