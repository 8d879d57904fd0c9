"""Assembles the filter's QP from the proxemic model, the kinematic model and the constraint parts.

:func:`prepare_tick` turns the tick's inputs into :class:`~.constraints.TickData` (people as
fixed-size arrays, nearest K first, linearised motion); :class:`QPBuilder` stacks the parts' rows
into a :class:`~.qp_problem.QPProblem` whose shapes depend only on (profile, N, K).

Cost (x = [U, speed slacks, comfort slacks], U the B block commands, L_b the block lengths):

    sum_b L_b (u_b - u_nom)^T W (u_b - u_nom) + sum_{b>=1} (u_b - u_{b-1})^T S (u_b - u_{b-1})
      + sum (rho_slack * slack + w_q * slack^2)

The smoothness term does not tie u_0 to the executed command (ruckig shapes the output), so with
no constraint active the solution is u_0 = u_nom exactly (minimal invasiveness).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .config import RobotProfile, Weights
from .constraints import (
    Acceleration,
    Braking,
    Comfort,
    Layout,
    Separation,
    SpeedBound,
    SpeedCap,
    TickData,
    fill_bounds,
)
from .constraints.base import speeding_up, translational_speed
from .dynamics import KinematicModel
from .proxemics.params import ProxemicParams
from .proxemics.personalization import RubberSheet, comfortable_stop_distance
from .proxemics.speed_field import PeopleArrays, person_fields
from .proxemics.zones import directional_safety_distance
from .qp_problem import QPProblem
from .stopping import rotation_during_stop
from .types import Person

#: Rotation the braking rows can represent (their polygon needs dpsi < pi/2) [rad].
MAX_BRAKING_ROTATION = 1.4
#: Far-away placeholder for empty person slots [m].
_FAR = 1e3


def _wrap(angle: NDArray[np.float64]) -> NDArray[np.float64]:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def footprint_extent(
    profile: RobotProfile, bearing: NDArray[np.float64], rotation: float
) -> NDArray[np.float64]:
    """How far the footprint reaches towards bearing ``bearing`` (body frame) [m], for any
    heading change up to ``rotation`` [rad]: max over corners of |c| cos(angle to the arc)."""
    corners = np.asarray(profile.footprint_corners)
    radius = np.hypot(corners[:, 0], corners[:, 1])
    angle = np.arctan2(corners[:, 1], corners[:, 0])
    gap = np.abs(_wrap(bearing[..., None] - angle))
    return np.max(radius * np.cos(np.clip(gap - rotation, 0.0, math.pi)), axis=-1)


def engaged_stop_distance(
    person: Person,
    robot_position: NDArray[np.float64],
    d_safety: float,
    params: ProxemicParams,
    model: RubberSheet | None = None,
) -> float:
    """Where the robot stops for the engaged ``person`` [m, reference point to centroid]:
    the rubber-sheet comfortable distance when the person's attributes allow it (or ``model``),
    else the middle of the physical-interaction zone; never inside ``d_safety`` [m].

    The robot's bearing is taken in the person's facing frame: their body heading, else their
    motion heading, else the person is assumed to face the robot (bearing 0).
    """
    dx = float(robot_position[0]) - person.position[0]
    dy = float(robot_position[1]) - person.position[1]
    facing = person.heading
    if facing is None and person.speed > params.heading_speed_threshold:
        facing = math.atan2(person.velocity[1], person.velocity[0])
    bearing = 0.0 if facing is None else math.atan2(dy, dx) - facing
    return comfortable_stop_distance(person, bearing, d_safety, model=model, phi=params.phi)


def _motion_alpha(away: NDArray[np.float64], heading: NDArray[np.float64]) -> NDArray[np.float64]:
    """Bearing of the offsets ``away`` (K, ..., 2) in each person's motion frame [rad]."""
    psi = np.where(np.isfinite(heading), heading, 0.0).reshape((-1,) + (1,) * (away.ndim - 2))
    alpha = np.arctan2(away[..., 1], away[..., 0]) - psi
    return np.where(np.isfinite(heading).reshape(psi.shape), _wrap(alpha), 0.0)


def prepare_tick(
    *,
    model: KinematicModel,
    profile: RobotProfile,
    params: ProxemicParams,
    people_slots: int,
    state: NDArray[np.float64],
    command: NDArray[np.float64],
    accel: NDArray[np.float64],
    measured: NDArray[np.float64],
    nominal: NDArray[np.float64],
    linearization: NDArray[np.float64],
    people: Sequence[Person],
    stop_model: RubberSheet | None = None,
) -> tuple[TickData | None, list[int]]:
    """The tick's data for the constraint parts, and the indices into ``people`` of the slots.

    ``command``/``accel`` are the executed (smoothed) command and its rate of change,
    ``measured`` the robot's measured body-frame velocity in the same axes (nu,); ``stop_model``
    a rubber-sheet row for the engaged person's stop distance (None: chosen per person).

    People beyond their public zone are left out; the nearest ``people_slots`` of the rest fill
    the slots in order of distance. With nobody left, returns ``(None, [])`` (no QP needed).
    """
    dt, K = model.dt, people_slots
    blocks = model.blocks
    n_blocks = len(blocks)
    p0, yaw0 = state[:2], state[2]

    speed_now = max(translational_speed(command, profile), translational_speed(measured, profile))
    nominal_speed = translational_speed(nominal, profile)
    yaw_axis = profile.nu - 1
    near_yaw = profile.near_yaw_rate
    yaw_bound = max(near_yaw, abs(float(command[yaw_axis])), abs(float(measured[yaw_axis])))
    rotation = rotation_during_stop(
        yaw_bound,
        decel=profile.emergency_deceleration[yaw_axis],
        jerk=profile.emergency_jerk[yaw_axis],
        reaction_time=profile.t1,
    )
    rotation = min(rotation, MAX_BRAKING_ROTATION)

    # --- people: distances, direction-dependent safety distances, selection ---------------
    arrays = PeopleArrays.from_people(people, params)
    count = len(arrays)
    rel = arrays.position - p0
    distance_all = np.hypot(rel[:, 0], rel[:, 1])
    speed_all = arrays.speed
    alpha_now = _motion_alpha(-rel[:, None, :], arrays.heading)[:, 0]
    d_safety_all = np.asarray(
        directional_safety_distance(speed_all, alpha_now, params, arrays.r_bbox), dtype=float
    ).reshape(count)
    bearing_all = _wrap(np.arctan2(rel[:, 1], rel[:, 0]) - yaw0)
    extra_all = np.maximum(
        footprint_extent(profile, bearing_all, rotation) - params.robot_size, 0.0
    )
    public = d_safety_all * params.phi**4 + extra_all
    candidates = np.flatnonzero(distance_all <= public)
    chosen = candidates[np.argsort(distance_all[candidates], kind="stable")][:K]
    used = len(chosen)
    if used == 0:
        return None, []

    roll = model.rollout(state, linearization)
    ends = np.cumsum(blocks)
    checks = ends - 1  # indices into the step arrays (steps 1..N)
    positions, yaws, jacobian = roll.positions[checks], roll.yaws[checks], roll.jacobian[checks]
    offset = positions - jacobian @ linearization.reshape(-1)
    start_positions = np.empty((n_blocks, 2))
    start_positions[0] = p0
    start_positions[1:] = positions[:-1]
    start_jacobian = np.zeros_like(jacobian)
    start_jacobian[1:] = jacobian[:-1]
    check_times = ends * dt

    def slots(values: NDArray, fill: float) -> NDArray:
        out = np.full((K, *values.shape[1:]), fill, dtype=float)
        out[:used] = values[chosen]
        return out

    active = np.zeros(K, dtype=bool)
    active[:used] = True
    engaged = np.zeros(K, dtype=bool)
    engaged[:used] = [people[i].engaged for i in chosen]
    position = slots(arrays.position, 0.0)
    position[used:] = p0 + _FAR
    velocity = slots(arrays.velocity, 0.0)
    heading = slots(arrays.heading, np.nan)
    r_bbox = slots(arrays.r_bbox, np.nan)
    distance = slots(distance_all, _FAR)
    bearing = slots(bearing_all, 0.0)
    d_safety = slots(d_safety_all, params.r_p + params.robot_size)
    extra = slots(extra_all, 0.0)

    # --- at the check steps along the horizon ----------------------------------------------
    predicted = (
        position[:, None, :] + velocity[:, None, :] * check_times[None, :, None]
    )  # (K, B, 2)
    away = positions[None] - predicted
    alpha_pred = _motion_alpha(away, heading)
    speed = np.hypot(velocity[:, 0], velocity[:, 1])
    d_safety_pred = np.asarray(
        directional_safety_distance(speed[:, None], alpha_pred, params, r_bbox[:, None]),
        dtype=float,
    )
    bearing_pred = _wrap(np.arctan2(-away[..., 1], -away[..., 0]) - yaws[None])
    extra_pred = np.maximum(
        footprint_extent(profile, bearing_pred, rotation) - params.robot_size, 0
    )
    required = d_safety + extra
    required_pred = d_safety_pred + extra_pred
    if engaged.any():
        target = required.copy()
        for slot in np.flatnonzero(engaged):
            person = people[chosen[slot]]
            stop = engaged_stop_distance(person, p0, float(d_safety[slot]), params, stop_model)
            target[slot] = max(stop, required[slot])
        required = np.where(engaged, target, required)
        required_pred = np.where(
            engaged[:, None], np.maximum(required_pred, target[:, None]), required_pred
        )
    margin = np.where(active, distance - required, _FAR)

    # --- speed-limit field where each block starts (current people, paper Eq. 3) -----------
    starts = start_positions
    chosen_arrays = PeopleArrays(
        arrays.position[chosen],
        arrays.velocity[chosen],
        arrays.heading[chosen],
        arrays.r_bbox[chosen],
    )
    value, gradient, d_field = person_fields(starts, chosen_arrays, params)
    to_person = np.hypot(
        starts[:, None, 0] - chosen_arrays.position[:, 0],
        starts[:, None, 1] - chosen_arrays.position[:, 1],
    )
    inside = to_person <= d_field
    value = np.where(inside, 0.0, value)
    gradient = np.where(inside[..., None], 0.0, gradient)
    # Someone already inside their distance is left to the braking rows (no approach): their
    # zero cap would otherwise keep the robot from leaving (trapped by a soft constraint).
    intruder = margin[:used] <= 0.0
    value = np.where(intruder, params.amplitude, value)
    gradient = np.where(intruder[:, None], 0.0, gradient)
    binding = np.argmin(value, axis=1)
    rows = np.arange(n_blocks)
    field_value = value[rows, binding]
    field_gradient = gradient[rows, binding]
    speed_bound = min(profile.max_speed, max(nominal_speed, speed_now))
    data = TickData(
        profile=profile,
        params=params,
        dt=dt,
        state=state,
        command=command,
        accel=accel,
        nominal=nominal,
        linearization=linearization,
        positions=positions,
        yaws=yaws,
        jacobian=jacobian,
        offset=offset,
        start_positions=start_positions,
        start_jacobian=start_jacobian,
        check_times=check_times,
        active=active,
        engaged=engaged,
        person_position=position,
        person_velocity=velocity,
        predicted=predicted,
        distance=distance,
        bearing=bearing,
        d_safety=d_safety,
        required=required,
        margin=margin,
        required_pred=required_pred,
        d_safety_pred=d_safety_pred,
        field_value=field_value,
        field_gradient=field_gradient,
        speed_bound=speed_bound,
        yaw_bound=yaw_bound,
        rotation=rotation,
        brake_accel=speeding_up(command, accel, profile),
    )
    return data, [int(i) for i in chosen]


class QPBuilder:
    """Fixed-shape QP for one (profile, N, K): P is constant, the rest is rewritten each tick."""

    def __init__(
        self, profile: RobotProfile, weights: Weights, blocks: tuple[int, ...], people: int
    ) -> None:
        self.profile = profile
        self.weights = weights
        self.layout = Layout(blocks=tuple(blocks), nu=profile.nu, people=people)
        lay = self.layout
        self.parts = [
            Braking(lay),
            Separation(lay),
            SpeedBound(lay),
            Acceleration(lay),
            SpeedCap(lay),
            Comfort(lay),
        ]
        self.slices: dict[str, slice] = {}
        start = 0
        for part in self.parts:
            self.slices[part.name] = slice(start, start + part.rows())
            start += part.rows()
        self.m = start
        self.hard_rows = np.zeros(self.m, dtype=bool)
        for part in self.parts:
            self.hard_rows[self.slices[part.name]] = part.hard
        self.pattern = np.vstack([part.pattern() for part in self.parts])
        self.P, self._track = self._hessian()

    def _hessian(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        lay, w = self.layout, self.weights
        per_axis_track = (
            [w.track_speed, w.track_turn]
            if lay.nu == 2
            else [w.track_speed, w.track_lateral, w.track_turn]
        )
        per_axis_smooth = (
            [w.smooth_speed, w.smooth_turn]
            if lay.nu == 2
            else [w.smooth_speed, w.smooth_speed, w.smooth_turn]
        )
        lengths = np.repeat(np.asarray(lay.blocks, dtype=float), lay.nu)
        track = np.tile(per_axis_track, lay.n_blocks) * lengths
        n_cmd = lay.n_commands
        P = np.zeros((lay.n, lay.n))
        P[:n_cmd, :n_cmd] = 2.0 * np.diag(track)
        smooth = np.diag(per_axis_smooth)
        for k in range(1, lay.n_blocks):
            a, b = lay.command(k - 1), lay.command(k)
            P[a, a] += 2 * smooth
            P[b, b] += 2 * smooth
            P[a, b] -= 2 * smooth
            P[b, a] -= 2 * smooth
        P[n_cmd:, n_cmd:] = 2.0 * w.slack_quadratic * np.eye(lay.n - n_cmd)
        return P, track

    def build(self, data: TickData) -> QPProblem:
        """This tick's QP (fresh arrays except P, which is shared and must not be modified)."""
        lay, w = self.layout, self.weights
        n_cmd = lay.n_commands
        q = np.empty(lay.n)
        q[:n_cmd] = -2.0 * self._track * np.tile(data.nominal, lay.n_blocks)
        q[lay.speed_slack] = w.speed_cap
        q[lay.comfort_slack] = w.comfort
        G = np.empty((self.m, lay.n))
        h = np.empty(self.m)
        for part in self.parts:
            rows = self.slices[part.name]
            part.fill(data, G[rows], h[rows])
        lb, ub = np.empty(lay.n), np.empty(lay.n)
        fill_bounds(lay, data, lb, ub)
        return QPProblem(
            self.P, q, G, h, lb, ub, hard_rows=self.hard_rows, pattern=self.pattern, meta={}
        )


__all__ = [
    "QPBuilder",
    "engaged_stop_distance",
    "footprint_extent",
    "prepare_tick",
]
