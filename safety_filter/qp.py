"""Assembles the filter's QP from the proxemic model, the kinematic model and the constraint parts.

:func:`prepare_tick` turns the tick's inputs into :class:`~.constraints.TickData` (people as
fixed-size arrays, nearest K first, linearised motion); :class:`QPBuilder` stacks the parts' rows
into a :class:`~.qp_problem.QPProblem` whose shapes depend only on (profile, N, K).

Cost (x = [U, speed slacks, comfort slack], U the B block commands, L_b the block lengths):

    sum_b L_b (u_b - u_nom)^T W (u_b - u_nom) + sum_{b>=1} (u_b - u_{b-1})^T S (u_b - u_{b-1})
      + sum (rho_slack * slack + w_q * slack^2)

The smoothness term does not tie u_0 to the executed command (ruckig shapes the output), so with
no constraint active the solution is u_0 = u_nom exactly (minimal invasiveness).
"""

from __future__ import annotations

import math
from collections.abc import Collection, Hashable, Sequence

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
    static_bounds,
)
from .constraints.base import speeding_up, translational_speed, world_velocity
from .constraints.braking import MAX_BRAKING_ROTATION
from .prediction import Prediction
from .proxemics.params import ProxemicParams
from .proxemics.personalization import RubberSheet, stop_distance_terms
from .qp_problem import QPProblem
from .stopping import rotation_during_stop
from .types import Person

#: Far-away placeholder for empty person slots [m].
_FAR = 1e3


def engaged_stop_terms(
    person: Person,
    robot_position: NDArray[np.float64],
    params: ProxemicParams,
    model: RubberSheet | None = None,
) -> tuple[float, float]:
    """Where the robot stops for the engaged ``person``, as (offset [m], factor [1]) of
    :func:`~.proxemics.personalization.stop_distance_terms`: the rubber-sheet comfortable
    distance when the person's attributes allow it (or ``model``), else the middle of the
    physical-interaction zone (reference point to centroid). The per-tick function applies it
    to the safety distance and never stops inside it (:mod:`.prediction`).

    The robot's bearing is taken in the person's facing frame: their body heading, else their
    motion heading, else the person is assumed to face the robot (bearing 0).
    """
    dx = float(robot_position[0]) - person.position[0]
    dy = float(robot_position[1]) - person.position[1]
    facing = person.heading
    if facing is None and person.speed > params.heading_speed_threshold:
        facing = math.atan2(person.velocity[1], person.velocity[0])
    bearing = 0.0 if facing is None else math.atan2(dy, dx) - facing
    return stop_distance_terms(person, bearing, model=model, phi=params.phi, warn=False)


def prepare_tick(
    *,
    prediction: Prediction,
    profile: RobotProfile,
    params: ProxemicParams,
    blocks: tuple[int, ...],
    dt: float,
    people_slots: int,
    state: NDArray[np.float64],
    command: NDArray[np.float64],
    accel: NDArray[np.float64],
    measured: NDArray[np.float64],
    nominal: NDArray[np.float64],
    linearization: NDArray[np.float64],
    people: Sequence[Person],
    stop_model: RubberSheet | None = None,
    holding: Collection[Hashable] = (),
) -> tuple[TickData | None, list[int]]:
    """The tick's data for the constraint parts, and the indices into ``people`` of the slots.

    ``command``/``accel`` are the executed (smoothed) command and its rate of change,
    ``measured`` the robot's measured body-frame velocity in the same axes (nu,);
    ``linearization`` (B, nu) the block commands to linearise around; ``stop_model`` a
    rubber-sheet row for the engaged person's stop distance (None: chosen per person);
    ``holding`` the ids of engaged people the robot holds in front of (:mod:`.arrival`).

    The nearest ``people_slots`` people that may lie inside their public zone fill the slots in
    order of distance (slot i holds ``people[chosen[i]]``); a slot whose person turns out to be
    beyond the public zone is inactive (costs nothing). With nobody inside a public zone,
    returns ``(None, [])`` (no QP needed).
    """
    K = people_slots
    p0 = state[:2]

    speed_now = max(translational_speed(command, profile), translational_speed(measured, profile))
    nominal_speed = translational_speed(nominal, profile)
    yaw_axis = profile.nu - 1
    yaw_bound = max(
        profile.near_yaw_rate, abs(float(command[yaw_axis])), abs(float(measured[yaw_axis]))
    )
    rotation = rotation_during_stop(
        yaw_bound,
        decel=profile.emergency_deceleration[yaw_axis],
        jerk=profile.emergency_jerk[yaw_axis],
        reaction_time=profile.t1,
    )
    rotation = min(rotation, MAX_BRAKING_ROTATION)

    # --- people: pack, pre-select the nearest K that may be inside their public zone --------
    count = len(people)
    nan = math.nan
    flat: list = []  # one flat list: np.array converts it faster than a list of rows
    extend = flat.extend
    for p in people:
        heading, radius = p.heading, p.radius
        extend(p.position)
        extend(p.velocity)
        extend((nan if heading is None else heading, nan if radius is None else radius, p.engaged))
    table = np.array(flat, dtype=float).reshape(count, 7)
    distance_all = np.hypot(table[:, 0] - p0[0], table[:, 1] - p0[1])
    r_min = np.fmax(table[:, 5], params.r_p)
    # upper bound of the public-zone boundary (direction factor <= 1, widest footprint reach)
    reach = max(profile.footprint_radius - params.robot_size, 0.0)
    human = np.hypot(table[:, 2], table[:, 3]) * (params.f_v * (params.t1 + params.t2))
    bound = (human + r_min + params.robot_size) * params.phi**4 + reach
    candidates = (distance_all <= bound).nonzero()[0]
    chosen = candidates[distance_all[candidates].argsort(kind="stable")][:K]
    used = len(chosen)
    if used == 0:
        return None, []

    # --- one casadi call: people now, rollout, half-planes, distances, speed field, braking
    picked = table[chosen]
    body = np.isfinite(picked[:, 4])  # a body heading is given
    persons = prediction.persons  # the function's input buffer, rewritten in full
    persons[:, 0:2] = p0 + _FAR
    persons[:, 2:] = 0.0
    persons[:, 6] = params.r_p
    persons[:used, 0:4] = picked[:, 0:4]
    persons[:used, 4] = body
    persons[:used, 5] = np.where(body, picked[:, 4], 0.0)
    persons[:used, 6] = r_min[chosen]
    persons[:used, 7] = 1.0
    for slot in np.flatnonzero(picked[:, 6] > 0.5):
        person = people[chosen[slot]]
        terms = engaged_stop_terms(person, p0, params, stop_model)
        persons[slot, 8:12] = (1.0, *terms, float(person.id in holding))
    speed_bound = min(profile.max_speed, max(nominal_speed, speed_now))
    brake_accel = speeding_up(command, accel, profile)
    robot_velocity = world_velocity(command, float(state[2]), profile)
    motion = (rotation, speed_bound, brake_accel, robot_velocity[0], robot_velocity[1])
    prediction.evaluate(state, linearization, None, motion)
    active = prediction.considered > 0.5
    if not active.any():
        return None, []
    engaged = (persons[:, 8] > 0.5) & active
    data = TickData(
        profile=profile,
        params=params,
        dt=dt,
        state=state,
        command=command,
        accel=accel,
        nominal=nominal,
        linearization=linearization,
        positions=prediction.positions,
        jacobian=prediction.jacobian,
        normal_offset=prediction.offset,
        check_times=prediction.check_times,
        active=active,
        engaged=engaged,
        person_position=persons[:, 0:2].copy(),
        person_velocity=persons[:, 2:4].copy(),
        distance=prediction.distance_now,
        bearing=prediction.bearing_now,
        d_safety=prediction.d_safety_now,
        required=prediction.required_now,
        margin=prediction.margin,
        closing=prediction.closing,
        required_pred=prediction.required,
        d_safety_pred=prediction.d_safety,
        field_value=prediction.field,
        field_jacobian=prediction.field_jac,
        rows=prediction.rows,
        braking_people=prediction.braking_people,
        speed_bound=speed_bound,
        yaw_bound=yaw_bound,
        rotation=rotation,
        brake_accel=brake_accel,
        robot_velocity=robot_velocity,
    )
    return data, chosen.tolist()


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
        # every tick starts from the parts' static entries (one copy) and fills the rest
        self._G = np.vstack([part.static()[0] for part in self.parts])
        self._h = np.concatenate([part.static()[1] for part in self.parts])
        self.P, track = self._hessian()
        self._bounds = static_bounds(self.layout, profile)
        # q = [-2 L_b W u_nom per block, slack penalties]: the tick only rewrites the first part
        self._q = np.zeros(self.layout.n)
        self._q[self.layout.speed_slack] = weights.speed_cap
        self._q[self.layout.comfort_slack] = weights.comfort
        self._track_gradient = -2.0 * track  # (B*nu,) times the nominal command's axes
        self._column_axis = np.tile(np.arange(profile.nu), self.layout.n_blocks)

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

    def build(
        self,
        data: TickData,
        command_box: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    ) -> QPProblem:
        """This tick's QP (fresh arrays except P, which is shared and must not be modified);
        ``command_box``: per-axis (low, high) (nu,) every block command must also respect."""
        lay = self.layout
        q = self._q.copy()
        q[: lay.n_commands] = self._track_gradient * data.nominal[self._column_axis]
        G = self._G.copy()
        h = self._h.copy()
        for part in self.parts:
            rows = self.slices[part.name]
            part.fill(data, G[rows], h[rows])
        lb, ub = np.empty(lay.n), np.empty(lay.n)
        fill_bounds(lay, data, lb, ub, self._bounds, command_box)
        return QPProblem(
            self.P, q, G, h, lb, ub, hard_rows=self.hard_rows, pattern=self.pattern, meta={}
        )


__all__ = [
    "QPBuilder",
    "engaged_stop_terms",
    "prepare_tick",
]
