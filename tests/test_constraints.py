"""The QP's constraint parts: braking bound vs ruckig, separation, inside person, footprint."""

from __future__ import annotations

import math

import numpy as np
import pytest

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter
from safety_filter.config import RobotProfile
from safety_filter.constraints import FILLER
from safety_filter.constraints.braking import braking_bound
from safety_filter.qp import footprint_extent
from safety_filter.stopping import (
    max_approach_speed,
    oblique_approach_speed,
    stop_trajectory,
    stopping_distance,
)


def _travel_along(speed, cos_beta, accel, profile: RobotProfile):
    """ruckig's straight-line stop, after the reaction time, projected on the person direction."""
    decel, jerk = profile.brake_deceleration, profile.brake_jerk
    stop = stopping_distance(speed, decel=decel, jerk=jerk, reaction_time=profile.t1, accel=accel)
    return cos_beta * stop


@pytest.mark.parametrize("name", ["scout_mini", "go1"])
def test_head_on_bound_is_never_less_conservative_than_ruckig(name):
    profile = RobotProfile.preset(name)
    rng = np.random.default_rng(3)
    margins = rng.uniform(0.0, 4.0, 300)
    accels = rng.uniform(0.0, profile.max_acceleration[0], 300)
    for margin, accel in zip(margins, accels, strict=True):
        c_max = max_approach_speed(
            margin,
            decel=profile.brake_deceleration,
            jerk=profile.brake_jerk,
            reaction_time=profile.t1,
            accel=accel,
        )
        assert _travel_along(float(c_max), 1.0, accel, profile) <= margin + 1e-9


@pytest.mark.parametrize("name", ["scout_mini", "go1"])
def test_oblique_bound_covers_the_full_speed_stop(name):
    """A robot at speed v <= V, angle beta to the person, approach c = v cos(beta) <= bound:
    its ruckig stop never covers more than the margin towards the person."""
    profile = RobotProfile.preset(name)
    rng = np.random.default_rng(4)
    worst = -np.inf
    for _ in range(400):
        margin = rng.uniform(0.0, 3.0)
        speed_bound = rng.uniform(0.0, profile.max_speed)
        accel = rng.uniform(0.0, profile.max_acceleration[0])
        bound = float(
            oblique_approach_speed(
                margin,
                speed_bound,
                decel=profile.brake_deceleration,
                jerk=profile.brake_jerk,
                reaction_time=profile.t1,
                accel=accel,
            )
        )
        speed = rng.uniform(0.0, speed_bound)
        cos_beta = min(1.0, bound / speed) if speed > 0 else 1.0
        worst = max(worst, _travel_along(speed, cos_beta, accel, profile) - margin)
    assert worst <= 1e-9
    # The naive head-on bound applied to an oblique approach overruns (why the oblique one exists).
    margin, speed = 0.5, 1.5
    c_max = float(
        max_approach_speed(
            margin,
            decel=profile.brake_deceleration,
            jerk=profile.brake_jerk,
            reaction_time=profile.t1,
        )
    )
    assert _travel_along(speed, c_max / speed, 0.0, profile) > margin


def test_stop_trajectory_stays_within_emergency_limits():
    profile = RobotProfile.preset("scout_mini")
    traj = stop_trajectory(
        1.2, decel=profile.emergency_deceleration[0], jerk=profile.emergency_jerk[0]
    )
    for t in np.linspace(0.0, traj.duration, 50):
        _, velocity, accel = traj.at_time(t)
        assert abs(accel[0]) <= profile.emergency_deceleration[0] + 1e-9
        assert velocity[0] >= -1e-9


def test_footprint_extent_is_the_support_function():
    profile = RobotProfile.preset("scout_mini")
    corners = np.asarray(profile.footprint_corners)
    rng = np.random.default_rng(5)
    bearings = rng.uniform(-math.pi, math.pi, 200)
    for rotation in (0.0, 0.3, 0.7):
        extent = footprint_extent(profile, bearings, rotation)
        # brute force: support over headings within the rotation
        deltas = np.linspace(-rotation, rotation, 201)
        directions = bearings[:, None] + deltas[None, :]
        support = np.max(
            corners[:, 0, None, None] * np.cos(directions)
            + corners[:, 1, None, None] * np.sin(directions),
            axis=(0, 2),
        )
        np.testing.assert_allclose(extent, support, atol=1e-3)
    # straight ahead, no rotation: the leading edge, robot_size ahead of the reference point
    assert footprint_extent(profile, np.array([0.0]), 0.0)[0] == pytest.approx(profile.robot_size)


def _tick_problem(name, people):
    filt = SafetyFilter(FilterConfig(robot=name))
    result = filt.step(Command(0.8), RobotState(), people, t=0.0)
    return filt, result


@pytest.mark.parametrize("name", ["scout_mini", "go1"])
def test_person_inside_only_non_approaching_commands_are_feasible(name):
    """A person inside the safety distance: the braking rows admit no velocity towards them
    (for any heading change the rows allow for), and standing still stays feasible."""
    person = Person(1, (0.3, 0.2))
    filt, result = _tick_problem(name, [person])
    problem = filt.last_problem
    rows = filt.builder.slices["braking"]
    G, h = problem.G[rows], problem.h[rows]
    assert np.all(h[:3] == 0.0)  # slot 0, b = 0
    rng = np.random.default_rng(6)
    nu = filt.profile.nu
    bearing = math.atan2(0.2, 0.3)
    data_rotation = math.acos(
        np.clip(
            G[0, 0] * math.cos(bearing) + (G[0, 1] if nu == 3 else 0) * math.sin(bearing), -1, 1
        )
    )
    for _ in range(2000):
        u = np.zeros(problem.n)
        if nu == 2:
            u[0] = rng.uniform(-1.0, 1.5)
        else:
            u[:2] = rng.uniform(-1.0, 1.0, 2)
        if np.all(G[:3] @ u <= h[:3] + 1e-12):
            heading = 0.0 if nu == 2 else math.atan2(u[1], u[0])
            speed = abs(u[0]) if nu == 2 else math.hypot(u[0], u[1])
            if nu == 2 and u[0] < 0:
                heading = math.pi
            for delta in np.linspace(-data_rotation, data_rotation, 9):
                assert speed * math.cos(heading + delta - bearing) <= 1e-9
    assert result.command.vx <= 1e-9 or result.status in ("stop", "constrained")


@pytest.mark.parametrize("name", ["scout_mini", "go1"])
def test_separation_rows_keep_linearised_positions_outside(name):
    """Any U satisfying the separation rows keeps each linearised check position at least the
    required distance from the predicted person (the half-plane is inside the disc's outside)."""
    people = [Person(1, (2.0, 0.4), (-0.3, 0.0)), Person(2, (1.5, -1.0))]
    filt, _ = _tick_problem(name, people)
    problem = filt.last_problem
    rows = filt.builder.slices["separation"]
    G, h = problem.G[rows], problem.h[rows]
    real = h < FILLER
    assert real.any()
    lay = filt.builder.layout
    rng = np.random.default_rng(7)
    # rebuild the tick data to read the geometry
    from safety_filter.qp import prepare_tick

    data, _ = prepare_tick(
        model=filt.model,
        profile=filt.profile,
        params=filt.params,
        people_slots=lay.people,
        state=np.zeros(3),
        command=np.zeros(lay.nu),
        accel=np.zeros(lay.nu),
        measured=np.zeros(lay.nu),
        nominal=np.array([0.8] + [0.0] * (lay.nu - 1)),
        linearization=np.tile([0.8] + [0.0] * (lay.nu - 1), (lay.n_blocks, 1)),
        people=people,
    )
    for _ in range(500):
        x = np.zeros(problem.n)
        x[: lay.n_commands] = rng.uniform(-1, 1.5, lay.n_commands)
        ok = np.all(G[real] @ x <= h[real])
        if not ok:
            continue
        positions = data.offset + data.jacobian @ x[: lay.n_commands]
        for slot in range(2):
            for c in range(lay.n_blocks):
                if h[slot * lay.n_blocks + c] >= FILLER:
                    continue
                gap = np.linalg.norm(positions[c] - data.predicted[slot, c])
                assert gap >= data.required_pred[slot, c] - 1e-9


def test_braking_bound_of_tick_matches_stopping_module():
    filt, _ = _tick_problem("scout_mini", [Person(1, (1.5, 0.0))])
    lay = filt.builder.layout
    from safety_filter.qp import prepare_tick

    data, _ = prepare_tick(
        model=filt.model,
        profile=filt.profile,
        params=filt.params,
        people_slots=lay.people,
        state=np.zeros(3),
        command=np.zeros(2),
        accel=np.zeros(2),
        measured=np.zeros(2),
        nominal=np.array([0.8, 0.0]),
        linearization=np.tile([0.8, 0.0], (lay.n_blocks, 1)),
        people=[Person(1, (1.5, 0.0))],
    )
    profile = filt.profile
    expected = oblique_approach_speed(
        data.margin[0],
        0.8,
        decel=profile.brake_deceleration,
        jerk=profile.brake_jerk,
        reaction_time=profile.t1,
    )
    assert braking_bound(data)[0] == pytest.approx(float(expected))
    assert data.margin[0] == pytest.approx(1.5 - data.required[0])
