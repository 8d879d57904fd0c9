"""The optimised QP assembly equals the straightforward one on recorded closed-loop ticks.

The reference below is the previous numpy implementation of the cost vector, of every part's
rows and of the braking monitor (fresh arrays, ``np.where`` masks), kept here only as a slow
reference. The rows and the monitor are evaluated by the per-tick casadi function (same
formulas, other operation order): they must agree to 1e-12, with the same filler rows.
The ticks come from a closed loop through a seeded crowd with an engaged person, a person with
a body heading and radius, a talking pair (a group-space region) and people walking up to the
robot, for both robots.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from tick_view import TickView as TickData

from safety_filter import Command, FilterConfig, Person, RobotState, SafetyFilter
from safety_filter.constraints import FILLER
from safety_filter.constraints.base import Layout, speeding_up, translational_speed
from safety_filter.constraints.braking import MAX_BRAKING_ROTATION
from safety_filter.monitor import BrakingMonitor
from safety_filter.proxemics.personalization import comfortable_stop_distance
from safety_filter.qp import QPBuilder
from safety_filter.stopping import oblique_approach_speed, rotation_during_stop

TICKS = 120


def _crowd(tick: int, dt: float, rng_seed: int = 5) -> list[Person]:
    rng = np.random.default_rng(rng_seed)
    count = 12
    start = rng.uniform([0.5, -3.0], [7.0, 3.0], size=(count, 2))
    velocity = rng.uniform(-1.0, 1.0, size=(count, 2))
    position = start + velocity * tick * dt
    people = [Person(i, tuple(position[i]), tuple(velocity[i])) for i in range(count)]
    people.append(Person("engaged", (4.0 - 0.01 * tick, 0.4), (0.0, 0.0), engaged=True))
    people.append(Person("facing", (2.5, -1.0), (0.0, 0.0), heading=2.0, radius=0.35))
    # a conversation (vis-a-vis pair): its o-space is a group-space region
    people.append(Person("talk-a", (3.0, 1.8), (0.0, 0.0), heading=0.0))
    people.append(Person("talk-b", (4.4, 1.8), (0.0, 0.0), heading=math.pi))
    return people


def _reference_q(builder: QPBuilder, data: TickData) -> np.ndarray:
    lay, w = builder.layout, builder.weights
    per_axis = (
        [w.track_speed, w.track_turn]
        if lay.nu == 2
        else [w.track_speed, w.track_lateral, w.track_turn]
    )
    lengths = np.repeat(np.asarray(lay.blocks, dtype=float), lay.nu)
    track = np.tile(per_axis, lay.n_blocks) * lengths
    q = np.empty(lay.n)
    q[: lay.n_commands] = -2.0 * track * np.tile(data.nominal, lay.n_blocks)
    q[lay.speed_slack] = w.speed_cap
    q[lay.comfort_slack] = w.comfort
    return q


def _reference_separation(lay: Layout, data: TickData, G, h) -> None:
    n_cmd = lay.n_commands
    rhs = data.normal_offset - data.required_pred
    reach = (data.profile.max_speed + np.hypot(*data.person_velocity.T)) * lay.horizon * data.dt
    keep = data.active & (data.margin > 0) & (data.margin < reach)
    keep = keep[:, None] & (rhs >= 0.0)
    G[:, :n_cmd] = np.where(keep[..., None], -data.normal_coeff, 0.0).reshape(-1, n_cmd)
    G[:, n_cmd:] = 0.0
    h[:] = np.where(keep, rhs, FILLER).reshape(-1)


def _reference_comfort(lay: Layout, data: TickData, G, h) -> None:
    block = np.zeros((lay.people, lay.n_blocks, lay.n))
    footprint = data.required_pred - data.d_safety_pred
    radius = np.minimum(data.d_safety_pred * data.params.phi**2 + footprint, data.distance[:, None])
    keep = (data.active & ~data.engaged)[:, None]
    block[:, :, : lay.n_commands] = np.where(keep[..., None], -data.normal_coeff, 0.0)
    block[:, :, lay.comfort_slack.start] = np.where(keep, -1.0, 0.0)
    G[:] = block.reshape(-1, lay.n)
    h[:] = np.where(keep, data.normal_offset - radius, FILLER).reshape(-1)


def _reference_speed_cap(lay: Layout, data: TickData, G, h) -> None:
    if lay.nu == 2:
        directions, shrink = np.array([[1.0], [-1.0]]), 1.0
    else:
        angles = 2 * math.pi * np.arange(8) / 8
        directions, shrink = (
            np.stack([np.cos(angles), np.sin(angles)], axis=1),
            math.cos(math.pi / 8),
        )
    block = np.zeros((lay.n_blocks, len(directions), lay.n))
    for k in range(lay.n_blocks):
        block[k, :, k * lay.nu : k * lay.nu + directions.shape[1]] = directions
        block[k, :, lay.speed_slack.start + k] = -1.0
    grad_j = shrink * data.field_jacobian
    block[:, :, : lay.n_commands] -= grad_j[:, None, :]
    G[:] = block.reshape(-1, lay.n)
    h[:] = np.repeat(
        shrink * data.field_value - grad_j @ data.linearization.reshape(-1), len(directions)
    )


def _reference_group_space(lay: Layout, data: TickData, G, h, groups, reach) -> None:
    """Half-planes from each group slot's predicted disc centre (groups: (G, 6) cx, cy, vx, vy,
    radius, used)."""
    G[:] = 0.0
    h[:] = FILLER
    times = data.check_times
    for g, (cx, cy, vx, vy, radius, used) in enumerate(groups):
        for c in range(lay.n_blocks):
            centre = np.array([cx + vx * times[c], cy + vy * times[c]])
            away = data.positions[c] - centre
            normal = away / max(np.linalg.norm(away), 1e-9)
            offset = normal @ (data.offset[c] - centre)
            gap = offset - (radius + reach)
            if used > 0.5:  # inside already: no deeper than standing still
                G[g * lay.n_blocks + c, : lay.n_commands] = -(normal @ data.jacobian[c])
                h[g * lay.n_blocks + c] = max(gap, 0.0)


def _reference_speed_bound(lay: Layout, data: TickData, G, h) -> None:
    angles = 2 * math.pi * np.arange(8) / 8
    G[:] = 0.0
    if lay.nu == 3:
        G[:, 0], G[:, 1] = np.cos(angles), np.sin(angles)
        h[:] = data.speed_bound * math.cos(math.pi / 8)


def _reference_acceleration(lay: Layout, data: TickData, G, h) -> None:
    steps = lay.n_blocks - 1
    diff = np.zeros((steps, lay.nu, lay.n))
    for k in range(steps):
        diff[k, :, lay.command(k + 1)] = np.eye(lay.nu)
        diff[k, :, lay.command(k)] -= np.eye(lay.nu)
    G[:] = np.concatenate([diff.reshape(-1, lay.n), -diff.reshape(-1, lay.n)])
    lengths = np.asarray(lay.blocks, dtype=float)
    gaps = (lengths[:-1] + lengths[1:]) / 2 * data.dt
    h[:] = np.tile((gaps[:, None] * np.asarray(data.profile.max_acceleration)).reshape(-1), 2)


def _reference_sweep(data: TickData, speed: float, accel: float):
    profile = data.profile
    decel, jerk = profile.brake_deceleration, profile.brake_jerk
    ramp = max(accel, 0.0)
    duration = profile.t1 + ramp / jerk + decel / jerk + (speed + ramp**2 / (2 * jerk)) / decel
    yaw = float(data.state[2])
    cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
    vx = float(data.command[0])
    vy = float(data.command[1]) if profile.nu == 3 else 0.0
    robot = np.array([cos_yaw * vx - sin_yaw * vy, sin_yaw * vx + cos_yaw * vy])
    ahead = data.person_position - data.state[:2] + data.person_velocity * duration
    low = high = np.zeros_like(data.bearing)
    for end in (ahead - robot * duration, ahead):
        turn = np.arctan2(end[:, 1], end[:, 0]) - yaw - data.bearing
        turn = (turn + math.pi) % (2 * math.pi) - math.pi
        low, high = np.minimum(low, turn), np.maximum(high, turn)
    return data.bearing + (low + high) / 2, (high - low) / 2


def _reference_braking(lay: Layout, data: TickData, G, h) -> None:
    centre, sweep = _reference_sweep(data, data.speed_bound, data.brake_accel)
    half = np.minimum(data.rotation + sweep, MAX_BRAKING_ROTATION)[:, None]
    angles = centre[:, None] + half * np.array([-1.0, 1.0, 0.0])
    profile = data.profile
    bound = oblique_approach_speed(
        data.margin,
        data.speed_bound,
        decel=profile.brake_deceleration,
        jerk=profile.brake_jerk,
        reaction_time=profile.t1,
        accel=data.brake_accel,
        closing=data.closing,
    )
    rhs = bound[:, None] * np.hstack([np.ones_like(half), np.ones_like(half), np.cos(half)])
    active = data.active[:, None]
    G[:] = 0.0
    G[:, 0] = np.where(active, np.cos(angles), 0.0).reshape(-1)
    if lay.nu == 3:
        G[:, 1] = np.where(active, np.sin(angles), 0.0).reshape(-1)
    h[:] = np.where(active, rhs, FILLER).reshape(-1)


def _reference_excess(data: TickData, velocity, accel, measured, margin) -> np.ndarray:
    profile = data.profile
    yaw = profile.nu - 1
    speed = translational_speed(velocity, profile)
    rate = max(abs(float(velocity[yaw])), abs(float(measured[yaw])))
    dpsi = rotation_during_stop(
        rate,
        decel=profile.emergency_deceleration[yaw],
        jerk=profile.emergency_jerk[yaw],
        reaction_time=profile.t1,
    )
    start_accel = speeding_up(velocity, accel, profile)
    bound = oblique_approach_speed(
        margin,
        speed,
        decel=profile.brake_deceleration,
        jerk=profile.brake_jerk,
        reaction_time=profile.t1,
        accel=start_accel,
        closing=data.closing,
    )
    direction = (
        math.atan2(velocity[1], velocity[0])
        if profile.nu == 3
        else (0.0 if velocity[0] >= 0 else math.pi)
    )
    centre, sweep = _reference_sweep(data, speed, start_accel)
    gap = np.abs((centre - direction + math.pi) % (2 * math.pi) - math.pi)
    approach = speed * np.cos(np.minimum(np.maximum(gap - dpsi - sweep, 0.0), math.pi))
    return np.where(data.active, approach - bound, -np.inf)


def _reference_people(filt: SafetyFilter, data: TickData, people: list[Person], chosen):
    """margin, closing and required distance now as the previous numpy code formed them (the
    engaged person's target from comfortable_stop_distance)."""
    p0 = data.state[:2]
    required = data.required.copy()
    plain_required = data.required.copy()
    for slot, index in enumerate(chosen):
        if data.engaged[slot]:
            person = people[index]
            dx, dy = p0[0] - person.position[0], p0[1] - person.position[1]
            facing = person.heading
            if facing is None and person.speed > data.params.heading_speed_threshold:
                facing = math.atan2(person.velocity[1], person.velocity[0])
            bearing = 0.0 if facing is None else math.atan2(dy, dx) - facing
            stop = comfortable_stop_distance(
                person, bearing, float(data.d_safety[slot]), phi=data.params.phi
            )
            # footprint support towards the person over the allowed turn (sampled)
            corners = np.asarray(data.profile.footprint_corners)
            turn = data.bearing[slot] + np.linspace(-data.rotation, data.rotation, 2001)
            support = np.max(corners[:, :1] * np.cos(turn) + corners[:, 1:] * np.sin(turn))
            plain = data.d_safety[slot] + max(support - data.params.robot_size, 0.0)
            required[slot] = max(stop, plain)
            plain_required[slot] = plain
    towards = p0 - data.person_position
    towards /= np.maximum(data.distance, 1e-9)[:, None]
    closing = np.maximum(np.sum(data.person_velocity * towards, axis=1), 0.0)
    closing = np.where(data.active, closing, 0.0)
    margin = np.where(data.active, data.distance - data.required, 1e3)
    # the monitor's margins: to the safety requirement (the engaged person's stop target aside)
    safety = margin.copy()
    for slot in np.flatnonzero(data.engaged):
        safety[slot] = data.distance[slot] - plain_required[slot]
    return required, margin, closing, safety


def _assert_same(actual, expected, message: str) -> None:
    np.testing.assert_array_equal(actual == FILLER, expected == FILLER, err_msg=message)
    np.testing.assert_allclose(actual, expected, rtol=1e-12, atol=1e-12, err_msg=message)


REFERENCE = {
    "braking": _reference_braking,
    "separation": _reference_separation,
    "group_space": None,  # needs the tick's groups: below
    "speed_bound": _reference_speed_bound,
    "acceleration": _reference_acceleration,
    "speed_cap": _reference_speed_cap,
    "comfort": _reference_comfort,
}


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_assembly_equals_reference_on_recorded_ticks(robot):
    # the paper's model (attention off: tests/test_attention.py), groups on
    filt = SafetyFilter(FilterConfig(robot=robot, time_limit=None, attention=None))
    builder, dt = filt.builder, filt.config.dt
    monitor = BrakingMonitor(filt.profile, filt.config.max_people, "off")
    reach = max(math.hypot(*corner) for corner in filt.profile.footprint_corners)
    group_rows = 0
    pose, command = np.zeros(3), Command.zero()
    compared = engaged_ticks = dropped_rows = 0
    for tick in range(TICKS):
        c, s = math.cos(pose[2]), math.sin(pose[2])
        world = (c * command.vx - s * command.vy, s * command.vx + c * command.vy)
        state = RobotState(tuple(pose[:2]), pose[2], world, command.wz)
        nominal = Command(0.9, 0.0, 0.4 * math.sin(0.1 * tick))
        people = _crowd(tick, dt)
        result = filt.step(nominal, state, people, t=tick * dt)
        command = result.command
        pose += dt * np.array([world[0], world[1], command.wz])
        record = result._record
        problem = record.problem
        if problem is None or record.data is None:
            continue
        data = TickData(record.data, people, filt.model.check_times)
        compared += 1
        engaged_ticks += bool(data.engaged.any())
        np.testing.assert_array_equal(problem.q, _reference_q(builder, data))
        required, margin, closing, safety = _reference_people(filt, data, people, data.data.chosen)
        _assert_same(data.margin, margin, "margin")
        _assert_same(data.closing, closing, "closing")
        engaged = data.engaged
        np.testing.assert_allclose(data.required[engaged], required[engaged], atol=1e-4)
        np.testing.assert_allclose(data.monitored_margin, safety, atol=1e-4)
        sent, accel = filt.smoother.velocity, filt.smoother.acceleration
        monitor.load(record.data.model.monitored, record.data.motion, float(data.state[2]))
        for velocity in (sent, -0.5 * sent, data.nominal, np.zeros_like(sent)):
            _assert_same(
                monitor.excess(velocity, accel, sent),
                _reference_excess(data, velocity, accel, sent, data.monitored_margin),
                "braking monitor",
            )
        assert not np.any(problem.G[~problem.pattern])  # sparse backends rely on the pattern
        assert list(filt.model.slices) == list(REFERENCE)
        for name, rows in filt.model.slices.items():
            count = rows.stop - rows.start
            G = np.full((count, builder.layout.n), np.nan)
            h = np.full(count, np.nan)
            if name == "group_space":
                groups_in = filt.model.groups.copy()  # this tick's group input
                _reference_group_space(builder.layout, data, G, h, groups_in, reach)
                group_rows += int(np.sum(h < FILLER))
            else:
                REFERENCE[name](builder.layout, data, G, h)
            _assert_same(problem.G[rows], G, name)
            _assert_same(problem.h[rows], h, name)
            if name == "separation":
                dropped_rows += int(np.sum(h == FILLER))
    assert compared > TICKS // 2
    assert engaged_ticks > 0
    assert dropped_rows > 0
    assert group_rows > 0
