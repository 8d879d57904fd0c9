"""The per-tick prediction as one casadi function: robot rollout, people, half-planes, speed field.

For the K person slots and the B check points of the plan (block ends) it evaluates, in one
compiled call, what the separation, comfort and speed-cap rows need:

- the robot's positions along the linearisation plan (:mod:`.dynamics`) and their Jacobian;
- each person's constant-velocity prediction, the unit normal n_ik from the person to the
  robot's predicted position, the row coefficients n_ik^T J_k and offsets n_ik . (p̄_k - J_k U_bar
  - q_ik);
- the direction-dependent safety distance there (MODEL.md section 2, the same formula as
  :func:`~.proxemics.zones.directional_safety_distance`) and the footprint's reach towards the
  person (support of the footprint over the heading change allowed while stopping);
- the speed-limit field (paper Eq. 3-5, the formula of :func:`~.proxemics.speed_field.
  person_fields`) at the start of each block, minimum over people, 0 inside a safety zone, and
  its derivative with respect to the block commands (casadi's automatic differentiation through
  the rollout: exactly grad f(p̄) . J).

The formulas mirror the proxemics modules and are tested against them; casadi evaluates them
in C, which keeps the tick well under a millisecond for K = 20 (numpy needs ~1 ms here).
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .config import RobotProfile
from .dynamics import discrete_step
from .proxemics.params import ProxemicParams

#: Columns of the person matrix given to the function: position (2), velocity (2),
#: heading defined (0/1), heading [rad], body radius max(r_p, r_bbox) [m], slot used (0/1).
PERSON_COLUMNS = 8


def _direction_factor(abs_alpha, params: ProxemicParams):
    """k(alpha) of :func:`~.proxemics.zones.direction_factor` from |alpha| in [0, pi]."""
    half = math.pi / 2
    front = 1.0 + (params.f_lateral - 1.0) * abs_alpha / half
    rear = params.f_lateral + (params.f_rear - params.f_lateral) * (abs_alpha - half) / half
    linear = ca.if_else(abs_alpha <= half, front, rear)
    return ca.fmax(linear, ca.fmax(ca.cos(abs_alpha), 0.0))


def _extent(bearing, rotation, corners: NDArray[np.float64]):
    """Footprint reach [m] towards ``bearing`` (body frame) for any heading change up to
    ``rotation``: max over corners of |c| cos(angle from the corner to the arc)."""
    best = None
    for cx, cy in corners:
        radius, angle = math.hypot(cx, cy), math.atan2(cy, cx)
        gap = ca.fabs(ca.atan2(ca.sin(bearing - angle), ca.cos(bearing - angle)))
        reach = radius * ca.cos(ca.fmin(ca.fmax(gap - rotation, 0.0), math.pi))
        best = reach if best is None else ca.fmax(best, reach)
    return best


def _abs_angle(along, across):
    """|angle| [rad] between a direction and an offset with components ``along`` and ``across``
    it: atan2(|across|, along). Unlike acos of the normalised dot product, its derivative stays
    finite on the direction itself (acos' is infinite at +-1, which made the speed field's
    gradient NaN for a robot straight ahead of or behind a person)."""
    return ca.atan2(ca.fabs(across), along)


@lru_cache(maxsize=8)
def prediction_function(
    profile: RobotProfile, params: ProxemicParams, blocks: tuple[int, ...], dt: float, people: int
) -> ca.Function:
    """casadi Function of (x0 (3), U (B*nu), persons (PERSON_COLUMNS, K), rotation (1)).

    Outputs (dense), now: distance, bearing (body frame), d_safety, required (d_safety plus the
    footprint's reach beyond robot_size for any heading change up to ``rotation`` [rad]),
    considered (slot used and inside the public zone), each (K,); along the plan: positions
    (2, B), J (2B, B*nu), coeff (K*B, B*nu), offset (K*B,), d_safety (K*B,), required (K*B,),
    field (B,), field_jac (B, B*nu). Row i*B + c is person i at check c. Built once per
    (profile, params, blocks, dt, K) and cached.

    At the check points the footprint's reach uses the predicted heading (the braking rows, on
    the command sent now, account for turning while stopping). The speed field leaves out
    people not considered and people already inside their required distance (the braking rows
    forbid approaching them; a zero cap would keep the robot from leaving).
    """
    nu = profile.nu
    n_blocks = len(blocks)
    x0 = ca.SX.sym("x0", 3)
    stacked = ca.SX.sym("U", n_blocks * nu)
    persons = ca.SX.sym("persons", PERSON_COLUMNS, people)
    rotation = ca.SX.sym("rotation")
    corners = np.asarray(profile.footprint_corners)
    front_x, rear_x = float(corners[:, 0].max()), float(corners[:, 0].min())
    half_width = float(np.abs(corners[:, 1]).max())

    state = x0
    checks, check_yaws, starts = [], [], [x0[:2]]
    for b, length in enumerate(blocks):
        for _ in range(length):
            state = discrete_step(profile.kinematics, state, stacked[b * nu : (b + 1) * nu], dt)
        checks.append(state[:2])
        check_yaws.append(state[2])
        if b + 1 < n_blocks:
            starts.append(state[:2])
    positions = ca.horzcat(*checks)  # (2, B)
    jac = ca.jacobian(ca.vec(positions), stacked)  # (2B, B*nu)
    ubar_term = ca.mtimes(jac, stacked)  # J U_bar, to form offsets at U = 0
    yaw_c = [ca.cos(y) for y in check_yaws]
    yaw_s = [ca.sin(y) for y in check_yaws]

    ends = np.cumsum(blocks) * dt
    human_time = params.f_v * (params.t1 + params.t2)
    coeff_rows, offsets, d_rows, req_rows = [], [], [], []
    now_distance, now_bearing, now_d, now_req, now_considered = [], [], [], [], []
    fields_per_block = [None] * n_blocks
    # The field is written on free points, differentiated there (cheap: each block's value
    # depends on its own point), then chained with the rollout's Jacobian.
    points = ca.SX.sym("points", 2, n_blocks)
    for i in range(people):
        px, py, vx, vy = persons[0, i], persons[1, i], persons[2, i], persons[3, i]
        defined, heading, r_min, used = persons[4, i], persons[5, i], persons[6, i], persons[7, i]
        speed = ca.sqrt(vx**2 + vy**2)
        hc = ca.if_else(defined > 0.5, ca.cos(heading), 1.0)
        hs = ca.if_else(defined > 0.5, ca.sin(heading), 0.0)
        # now: the robot's reference point seen from the person
        dx, dy = x0[0] - px, x0[1] - py
        dist = ca.sqrt(dx**2 + dy**2)
        abs_alpha = ca.if_else(defined > 0.5, _abs_angle(dx * hc + dy * hs, dy * hc - dx * hs), 0.0)
        d_now = speed * _direction_factor(abs_alpha, params) * human_time
        d_now = d_now + r_min + params.robot_size
        bearing = ca.atan2(-dy, -dx) - x0[2]
        bearing = ca.atan2(ca.sin(bearing), ca.cos(bearing))
        req_now = d_now + ca.fmax(_extent(bearing, rotation, corners) - params.robot_size, 0.0)
        considered = used * (dist <= d_now * params.phi**4 + (req_now - d_now))
        intruder = dist <= req_now
        now_distance.append(dist)
        now_bearing.append(bearing)
        now_d.append(d_now)
        now_req.append(req_now)
        now_considered.append(considered)
        for k in range(n_blocks):
            qx, qy = px + vx * ends[k], py + vy * ends[k]
            dx, dy = positions[0, k] - qx, positions[1, k] - qy
            dist = ca.fmax(ca.sqrt(dx**2 + dy**2), 1e-9)
            nx, ny = dx / dist, dy / dist
            coeff_rows.append(nx * jac[2 * k, :] + ny * jac[2 * k + 1, :])
            ox = positions[0, k] - ubar_term[2 * k] - qx
            oy = positions[1, k] - ubar_term[2 * k + 1] - qy
            offsets.append(nx * ox + ny * oy)
            abs_alpha = ca.if_else(
                defined > 0.5, _abs_angle(dx * hc + dy * hs, dy * hc - dx * hs), 0.0
            )
            d_safety = speed * _direction_factor(abs_alpha, params) * human_time
            d_safety = d_safety + r_min + params.robot_size
            # direction to the person in the predicted body frame, and the footprint's reach
            ex = -(nx * yaw_c[k] + ny * yaw_s[k])
            ey = -(-nx * yaw_s[k] + ny * yaw_c[k])
            reach = ca.if_else(ex >= 0, front_x * ex, rear_x * ex) + half_width * ca.fabs(ey)
            d_rows.append(d_safety)
            req_rows.append(d_safety + ca.fmax(reach - params.robot_size, 0.0))
        # speed-limit field where each block starts (the person's current position, Eq. 3-5)
        for b in range(n_blocks):
            dx, dy = points[0, b] - px, points[1, b] - py
            w = dx * hc + dy * hs
            u = -dx * hs + dy * hc
            dist = ca.sqrt(dx**2 + dy**2)
            abs_alpha = _abs_angle(w, u)
            ramp = ca.fmax(0.0, 1.0 - abs_alpha / (math.pi / 2))
            spread = params.f_vel_x + (params.f_vel_y - params.f_vel_x) * ramp
            f_h = ca.if_else(defined > 0.5, spread, params.f_vel_x)
            gain = speed * params.f_v
            sigma_across = params.sigma_0 + gain * params.f_vel_x
            sigma_along = params.sigma_0 + gain * params.f_vel_y * f_h
            exponent = u**2 / (2 * sigma_across**2) + w**2 / (2 * sigma_along**2)
            value = params.amplitude * (1.0 - ca.exp(-exponent))
            zone_alpha = ca.if_else(defined > 0.5, abs_alpha, 0.0)
            d_zone = speed * _direction_factor(zone_alpha, params) * human_time
            inside = dist <= d_zone + r_min + params.robot_size
            value = ca.if_else(inside, 0.0, value)
            value = ca.if_else(considered * (1 - intruder), value, params.amplitude)
            previous = fields_per_block[b]
            fields_per_block[b] = value if previous is None else ca.fmin(previous, value)
    field_at = ca.vertcat(*fields_per_block)
    start_matrix = ca.horzcat(*starts)  # (2, B)
    gradient = ca.jacobian(field_at, ca.vec(points))  # (B, 2B), block diagonal
    start_jac = ca.jacobian(ca.vec(start_matrix), stacked)  # (2B, B*nu)
    field, field_gradient = ca.substitute(
        [field_at, gradient], [ca.vec(points)], [ca.vec(start_matrix)]
    )
    field_jac = ca.mtimes(field_gradient, start_jac)
    outputs = [
        ca.vertcat(*now_distance),
        ca.vertcat(*now_bearing),
        ca.vertcat(*now_d),
        ca.vertcat(*now_req),
        ca.vertcat(*now_considered),
        positions,
        jac,
        ca.vertcat(*coeff_rows),
        ca.vertcat(*offsets),
        ca.vertcat(*d_rows),
        ca.vertcat(*req_rows),
        field,
        field_jac,
    ]
    return ca.Function(
        "prediction",
        [x0, stacked, persons, rotation],
        [ca.densify(out) for out in outputs],
        ["x0", "U", "persons", "rotation"],
        [
            "distance_now",
            "bearing_now",
            "d_safety_now",
            "required_now",
            "considered",
            "positions",
            "J",
            "coeff",
            "offset",
            "d_safety",
            "required",
            "field",
            "field_jac",
        ],
        {"cse": True},  # common subexpressions merged: ~10 % fewer instructions
    )


class Prediction:
    """Evaluates :func:`prediction_function` through fixed numpy buffers (no conversions).

    casadi writes every output into one flat buffer; :meth:`evaluate` copies it once, and the
    attributes are views of that copy (this tick's values, kept when the next tick runs):
    ``distance_now``, ``bearing_now``, ``d_safety_now``, ``required_now``, ``considered`` (K,),
    ``positions`` (B, 2), ``jacobian`` (B, 2, B*nu), ``coeff`` (K, B, B*nu), ``offset`` (K, B),
    ``d_safety`` (K, B), ``required`` (K, B), ``field`` (B,), ``field_jac`` (B, B*nu).
    """

    def __init__(
        self,
        profile: RobotProfile,
        params: ProxemicParams,
        blocks: tuple[int, ...],
        dt: float,
        people: int,
    ) -> None:
        self.function = prediction_function(profile, params, tuple(blocks), float(dt), people)
        nb, nvar, K = len(blocks), len(blocks) * profile.nu, people
        self.x0 = np.zeros(3)
        self.commands = np.zeros(nvar)
        self.persons = np.zeros((K, PERSON_COLUMNS))  # casadi (columns, K), column-major
        self.rotation = np.zeros(1)
        sizes = [self.function.nnz_out(i) for i in range(self.function.n_out())]
        ends = np.cumsum(sizes)
        self._slices = [slice(end - size, end) for size, end in zip(sizes, ends, strict=True)]
        self._values = np.zeros(int(ends[-1]))  # every output, in the function's order
        buffer, self._eval = self.function.buffer()
        self._buffer = buffer
        for i, array in enumerate((self.x0, self.commands, self.persons, self.rotation)):
            buffer.set_arg(i, memoryview(array))
        for i, part in enumerate(self._slices):
            buffer.set_res(i, memoryview(self._values[part]))
        self.shape = (K, nb, nvar)
        self.check_times = np.cumsum(blocks) * dt  # (B,) time of each check point [s]

    def evaluate(self, state, commands, persons, rotation: float) -> None:
        """Run the function for this tick (inputs copied into the buffers; ``persons`` None:
        the caller has written :attr:`persons` in place)."""
        self.x0[:] = state
        self.commands[:] = commands.reshape(-1)
        if persons is not None:
            self.persons[:] = persons
        self.rotation[0] = rotation
        self._eval()
        K, nb, nvar = self.shape
        values = self._values.copy()
        (
            self.distance_now,
            self.bearing_now,
            self.d_safety_now,
            self.required_now,
            self.considered,
            positions,
            jac,
            coeff,
            self.field,
            field_jac,
        ) = (values[part] for part in self._slices[:8] + self._slices[11:])
        # casadi writes column-major: a C-ordered (cols, rows) block is the transpose.
        self.positions = positions.reshape(nb, 2)
        self.jacobian = jac.reshape(nvar, 2 * nb).T.reshape(nb, 2, nvar)
        self.coeff = coeff.reshape(nvar, K * nb).T.reshape(K, nb, nvar)
        self.offset, self.d_safety, self.required = (
            values[part].reshape(K, nb) for part in self._slices[8:11]
        )
        self.field_jac = field_jac.reshape(nvar, nb).T


__all__ = ["PERSON_COLUMNS", "Prediction", "prediction_function"]
