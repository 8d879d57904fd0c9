"""Metrics computed from synthetic run logs (hand-written robot motion, no filter)."""

from __future__ import annotations

import json
import math

import pytest
from sim_logs import approach_log, header, tick

from safety_filter.sim import RunLog, compute_metrics
from safety_filter.sim.metrics import time_to_contact


def test_approach_metrics():
    m = compute_metrics(approach_log(stop_at=9.0))
    assert m.stop_distance == pytest.approx(1.0, abs=1e-6)
    assert m.stop_zone == "physical_interaction"  # 0.65 < 1.0 <= 0.65 * phi = 1.05
    assert m.min_separation == pytest.approx(1.0, abs=1e-6)
    assert m.min_safety_margin == pytest.approx(1.0 - 0.65, abs=1e-6)
    assert m.ticks_inside_safety_moving_towards == 0
    assert m.max_deceleration == pytest.approx(1.0)
    assert m.time_to_stop == pytest.approx(10.0, abs=0.11)
    assert m.fallback_count == 0 and m.status_counts == {"constrained": len(approach_log().ticks)}
    assert sum(m.zone_fraction.values()) == pytest.approx(1.0)
    assert m.zone_fraction["safety"] == 0.0 and m.zone_fraction["public"] > 0.3
    assert m.tick_time_p50 <= m.tick_time_p90 <= m.tick_time_p99 <= m.tick_time_max == 0.01
    # Nominal asks 1 m/s throughout: the correction is the mean shortfall of the speed.
    assert 0.0 < m.mean_correction < 1.0


def test_stopping_inside_the_safety_distance_is_counted():
    m = compute_metrics(approach_log(stop_at=9.6))  # rest at 0.4 m: inside 0.65 m
    assert m.stop_zone == "safety"
    assert m.ticks_inside_safety_moving_towards > 0
    assert m.min_safety_margin < 0


def test_moving_away_inside_safety_is_not_counted():
    person = [(1, 0.3, 0.0, 0.0, 0.0, False)]
    ticks = [tick(0.1 * k, -0.05 * k, 0.0, -0.5, people=person) for k in range(5)]
    m = compute_metrics(RunLog(header(), ticks))
    assert m.min_separation == pytest.approx(0.3)
    assert m.ticks_inside_safety_moving_towards == 0
    assert m.zone_fraction["safety"] == 1.0


def test_time_to_goal_and_json():
    ticks = [tick(0.1 * k, 0.1 * k, 0.0, 1.0) for k in range(40)]
    m = compute_metrics(RunLog(header(goal=[3.0, 0.0]), ticks))
    assert m.time_to_goal == pytest.approx(2.7)  # within 0.3 m of x = 3
    assert m.time_to_stop is None  # still moving at the end
    assert m.min_separation is None and m.min_time_to_collision is None
    data = json.loads(m.to_json())
    assert data["time_to_goal_s"] == pytest.approx(2.7)  # keys carry their units
    assert data["max_deceleration_m_s2"] == m.max_deceleration and data["ticks"] == 40
    assert set(data) == set(m.to_dict())


def test_fallbacks_counted():
    ticks = [
        tick(0.1 * k, 0.0, 0.0, 0.0, status=s)
        for k, s in enumerate(["free", "stop", "stop", "invalid_input"])
    ]
    m = compute_metrics(RunLog(header(), ticks))
    assert m.fallback_count == 2 and m.invalid_input_count == 1


def test_time_to_contact():
    import numpy as np

    ttc = time_to_contact(
        np.array([[5.0, 0.0], [5.0, 3.0], [0.2, 0.0], [5.0, 0.0]]),
        np.array([[-1.0, 0.0], [-1.0, 0.0], [0.0, 0.0], [1.0, 0.0]]),
        np.array([1.0, 1.0, 0.5, 1.0]),
    )
    assert ttc[0] == pytest.approx(4.0)
    assert math.isinf(ttc[1])  # passes 3 m to the side
    assert ttc[2] == 0.0  # already within
    assert math.isinf(ttc[3])  # moving apart
