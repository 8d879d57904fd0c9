"""The per-tick prediction as one casadi function: robot rollout, people, half-planes, speed field.

For the K person slots and the B check points of the plan (block ends) it evaluates, in one
compiled call, what the separation, comfort and speed-cap rows need:

- the robot's positions along the linearisation plan (:mod:`.dynamics`) and their Jacobian;
- each person's constant-velocity prediction, the unit normal n_ik from the person to the
  robot's predicted position, the row coefficients n_ik^T J_k and offsets n_ik . (p̄_k - J_k U_bar
  - q_ik) of the separation and comfort rows (:mod:`.constraints.separation`,
  :mod:`.constraints.comfort`);
- the direction-dependent safety distance there (docs/model.md section 3, the same formula as
  :func:`~.proxemics.zones.directional_safety_distance`) and the footprint's reach towards the
  person (support of the footprint over the heading change allowed while stopping);
- the speed-limit field (paper Eq. 3-5, the formula of :func:`~.proxemics.speed_field.
  person_fields`) at the start of each block, minimum over people, 0 inside a safety zone, and
  its derivative with respect to the block commands (casadi's automatic differentiation through
  the rollout: exactly grad f(p̄) . J);
- the engaged person's stop target (:func:`~.proxemics.personalization.stop_distance_terms`
  applied to the safety distance), each person's margin and closing speed, and the braking rows
  of :mod:`.constraints.braking`.

The formulas mirror the proxemics modules and are tested against them. casadi evaluates them
in its virtual machine, or as compiled C (:mod:`.native`): numpy's per-call overhead on
K-sized arrays cost more than the arithmetic itself.
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .arrival import ARRIVAL_HYSTERESIS
from .config import RobotProfile
from .constraints.base import Layout
from .constraints.braking import BRAKING_COLUMNS, braking_rows
from .constraints.comfort import comfort_row
from .constraints.separation import reaches, separation_row
from .constraints.speed_cap import SpeedCap
from .dynamics import discrete_step
from .native import native
from .proxemics.params import ProxemicParams
from .proxemics.personalization import STOP_CLEARANCE

#: Columns of the person matrix given to the function: position (2), velocity (2),
#: body heading given (0/1), body heading [rad], body radius max(r_p, r_bbox) [m], slot used (0/1),
#: engaged (0/1), stop-distance offset [m] and factor [1] (the engaged person's stop target is
#: max(offset + factor d_safety, d_safety + STOP_CLEARANCE, required)), holding at the reached
#: target (0/1: the target raised by ARRIVAL_HYSTERESIS, :mod:`.arrival`).
PERSON_COLUMNS = 12
#: Entries of the motion input: rotation allowed while stopping [rad], u_0's speed bound V
#: [m/s], acceleration assumed at the start of a stop [m/s^2], executed velocity (world x, y)
#: [m/s].
MOTION_INPUTS = 5
#: Margin of an empty or unconsidered slot [m].
FAR_MARGIN = 1e3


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


def _rollout_function(profile: RobotProfile, blocks: tuple[int, ...], dt: float) -> ca.Function:
    """(x0, U) -> positions (2, B) at the block ends, their Jacobian J (2B, B*nu, sparse),
    J U, the predicted headings' cosines and sines (B,), the block starts (2, B) and their
    Jacobian (2B, B*nu, sparse)."""
    nu, n_blocks = profile.nu, len(blocks)
    x0 = ca.SX.sym("x0", 3)
    stacked = ca.SX.sym("U", n_blocks * nu)
    state = x0
    checks, yaws, starts = [], [], [x0[:2]]
    for b, length in enumerate(blocks):
        for _ in range(length):
            state = discrete_step(profile.kinematics, state, stacked[b * nu : (b + 1) * nu], dt)
        checks.append(state[:2])
        yaws.append(state[2])
        if b + 1 < n_blocks:
            starts.append(state[:2])
    positions = ca.horzcat(*checks)
    jac = ca.jacobian(ca.vec(positions), stacked)
    start_matrix = ca.horzcat(*starts)
    yaw = ca.vertcat(*yaws)
    outputs = [
        positions,
        jac,
        ca.mtimes(jac, stacked),
        ca.cos(yaw),
        ca.sin(yaw),
        start_matrix,
        ca.jacobian(ca.vec(start_matrix), stacked),
    ]
    return ca.Function("rollout", [x0, stacked], outputs, {"cse": True})


def _person_function(
    profile: RobotProfile,
    params: ProxemicParams,
    blocks: tuple[int, ...],
    dt: float,
    rollout: ca.Function,
) -> ca.Function:
    """Everything about one person slot: (x0, the rollout's outputs but the last, person
    (PERSON_COLUMNS,), motion) -> now (8: distance, bearing, d_safety, required, considered,
    margin, closing, safety margin), offset, d_safety, required at the checks (B,),
    separation coefficients (B*nu, B) and rhs (B,), comfort coefficients (B*nu + 1, B) and rhs
    (B,), the speed field at the block starts (B,) and its gradient there (2, B)."""
    nu, n_blocks = profile.nu, len(blocks)
    x0 = ca.SX.sym("x0", 3)
    positions = ca.SX.sym("positions", 2, n_blocks)
    jac = ca.SX.sym("J", rollout.sparsity_out(1))
    ubar_term = ca.SX.sym("JU", 2 * n_blocks)
    yaw_c = ca.SX.sym("yaw_cos", n_blocks)
    yaw_s = ca.SX.sym("yaw_sin", n_blocks)
    points = ca.SX.sym("starts", 2, n_blocks)
    person = ca.SX.sym("person", PERSON_COLUMNS)
    motion = ca.SX.sym("motion", MOTION_INPUTS)
    rotation = motion[0]
    corners = np.asarray(profile.footprint_corners)
    front_x, rear_x = float(corners[:, 0].max()), float(corners[:, 0].min())
    half_width = float(np.abs(corners[:, 1]).max())
    ends = np.cumsum(blocks) * dt
    horizon_time = float(ends[-1])
    human_time = params.f_v * (params.t1 + params.t2)

    px, py, vx, vy = person[0], person[1], person[2], person[3]
    body, body_heading, r_min, used = person[4], person[5], person[6], person[7]
    speed = ca.sqrt(vx**2 + vy**2)
    # facing (speed_field.motion_heading): the motion direction when walking, else the body
    moving = speed > params.heading_speed_threshold
    defined = ca.logic_or(moving, body > 0.5)
    walking = ca.fmax(speed, 1e-12)
    hc = ca.if_else(moving, vx / walking, ca.if_else(body > 0.5, ca.cos(body_heading), 1.0))
    hs = ca.if_else(moving, vy / walking, ca.if_else(body > 0.5, ca.sin(body_heading), 0.0))
    # now: the robot's reference point seen from the person
    dx, dy = x0[0] - px, x0[1] - py
    dist_now = ca.sqrt(dx**2 + dy**2)
    abs_alpha = ca.if_else(defined, _abs_angle(dx * hc + dy * hs, dy * hc - dx * hs), 0.0)
    d_now = speed * _direction_factor(abs_alpha, params) * human_time
    d_now = d_now + r_min + params.robot_size
    bearing = ca.atan2(-dy, -dx) - x0[2]
    bearing = ca.atan2(ca.sin(bearing), ca.cos(bearing))
    req_now = d_now + ca.fmax(_extent(bearing, rotation, corners) - params.robot_size, 0.0)
    considered = used * (dist_now <= d_now * params.phi**4 + (req_now - d_now))
    intruder = dist_now <= req_now
    engaged = person[8] * considered > 0.5
    stop = ca.fmax(person[9] + person[10] * d_now, d_now + STOP_CLEARANCE)
    stop = stop + person[11] * ARRIVAL_HYSTERESIS
    target = ca.if_else(engaged, ca.fmax(stop, req_now), req_now)
    towards = (vx * dx + vy * dy) / ca.fmax(dist_now, 1e-9)  # speed towards the robot
    margin = ca.if_else(considered > 0.5, dist_now - target, FAR_MARGIN)
    closing = ca.if_else(considered > 0.5, ca.fmax(towards, 0.0), 0.0)
    # the engaged person's margin to the stop target steers the plan (braking rows); the
    # monitor checks every person against the safety requirement itself (req_now)
    safety_margin = ca.if_else(considered > 0.5, dist_now - req_now, FAR_MARGIN)
    now = ca.vertcat(dist_now, bearing, d_now, target, considered, margin, closing, safety_margin)
    keep_separation = reaches(profile, considered, margin, speed, horizon_time)
    keep_comfort = ca.logic_and(considered > 0.5, ca.logic_not(engaged))

    offsets, d_rows, req_rows, separation, comfort = [], [], [], [], []
    for k in range(n_blocks):
        qx, qy = px + vx * ends[k], py + vy * ends[k]
        dx, dy = positions[0, k] - qx, positions[1, k] - qy
        dist = ca.fmax(ca.sqrt(dx**2 + dy**2), 1e-9)
        nx, ny = dx / dist, dy / dist
        coeff = nx * jac[2 * k, :] + ny * jac[2 * k + 1, :]
        ox = positions[0, k] - ubar_term[2 * k] - qx
        oy = positions[1, k] - ubar_term[2 * k + 1] - qy
        offset = nx * ox + ny * oy
        abs_alpha = ca.if_else(defined, _abs_angle(dx * hc + dy * hs, dy * hc - dx * hs), 0.0)
        d_safety = speed * _direction_factor(abs_alpha, params) * human_time
        d_safety = d_safety + r_min + params.robot_size
        # direction to the person in the predicted body frame, and the footprint's reach
        ex = -(nx * yaw_c[k] + ny * yaw_s[k])
        ey = -(-nx * yaw_s[k] + ny * yaw_c[k])
        reach = ca.if_else(ex >= 0, front_x * ex, rear_x * ex) + half_width * ca.fabs(ey)
        req_pred = d_safety + ca.fmax(reach - params.robot_size, 0.0)
        req_pred = ca.if_else(engaged, ca.fmax(req_pred, target), req_pred)
        offsets.append(offset)
        d_rows.append(d_safety)
        req_rows.append(req_pred)
        separation.append(separation_row(coeff, offset, req_pred, keep_separation))
        comfort.append(
            comfort_row(coeff, offset, d_safety, req_pred, dist_now, keep_comfort, params.phi)
        )
    # speed-limit field where each block starts (the person's current position, Eq. 3-5)
    field: list[ca.SX] | ca.SX  # the blocks' values, then their column
    field = []
    for b in range(n_blocks):
        dx, dy = points[0, b] - px, points[1, b] - py
        w = dx * hc + dy * hs
        u = -dx * hs + dy * hc
        dist = ca.sqrt(dx**2 + dy**2)
        abs_alpha = _abs_angle(w, u)
        ramp = ca.fmax(0.0, 1.0 - abs_alpha / (math.pi / 2))
        spread = params.f_vel_x + (params.f_vel_y - params.f_vel_x) * ramp
        f_h = ca.if_else(defined, spread, params.f_vel_x)
        gain = speed * params.f_v
        sigma_across = params.sigma_0 + gain * params.f_vel_x
        sigma_along = params.sigma_0 + gain * params.f_vel_y * f_h
        exponent = u**2 / (2 * sigma_across**2) + w**2 / (2 * sigma_along**2)
        value = params.amplitude * (1.0 - ca.exp(-exponent))
        zone_alpha = ca.if_else(defined, abs_alpha, 0.0)
        d_zone = speed * _direction_factor(zone_alpha, params) * human_time
        inside = dist <= d_zone + r_min + params.robot_size
        value = ca.if_else(inside, 0.0, value)
        field.append(ca.if_else(considered * (1 - intruder), value, params.amplitude))
    field = ca.vertcat(*field)
    # each block's value depends on its own point only: keep the (1, 2) diagonal blocks
    gradient = ca.jacobian(field, ca.vec(points))
    gradient = ca.horzcat(*(gradient[b, 2 * b : 2 * b + 2].T for b in range(n_blocks)))
    outputs = [
        now,
        ca.vertcat(*offsets),
        ca.vertcat(*d_rows),
        ca.vertcat(*req_rows),
        ca.vertcat(*(row for row, _ in separation)).T,
        ca.vertcat(*(rhs for _, rhs in separation)),
        ca.vertcat(*(ca.horzcat(row, slack) for row, slack, _ in comfort)).T,
        ca.vertcat(*(rhs for _, _, rhs in comfort)),
        field,
        gradient,
    ]
    inputs = [x0, positions, jac, ubar_term, yaw_c, yaw_s, points, person, motion]
    assert nu * n_blocks == jac.shape[1]
    return ca.Function("person", inputs, [ca.densify(out) for out in outputs], {"cse": True})


def _combine_function(
    profile: RobotProfile, blocks: tuple[int, ...], people: int, rollout: ca.Function
) -> ca.Function:
    """(x0, U, persons, motion, now (8, K), field (B, K), gradient (2, B*K), start Jacobian)
    -> the now quantities but the safety margin (K,) each, the braking monitor's people (K, 8),
    braking rows, the field (minimum over people, B) and its Jacobian (B, B*nu), speed-cap
    rows."""
    nu, n_blocks = profile.nu, len(blocks)
    n_cmd = nu * n_blocks
    x0 = ca.SX.sym("x0", 3)
    stacked = ca.SX.sym("U", n_cmd)
    persons = ca.SX.sym("persons", PERSON_COLUMNS, people)
    motion = ca.SX.sym("motion", MOTION_INPUTS)
    now = ca.SX.sym("now", 8, people)
    values = ca.SX.sym("field", n_blocks, people)
    gradients = ca.SX.sym("gradient", 2, n_blocks * people)
    start_jac = ca.SX.sym("start_J", rollout.sparsity_out(6))
    rotation, speed_bound, brake_accel = motion[0], motion[1], motion[2]
    # the field is the minimum over people; its gradient the minimising person's
    field: list[ca.SX] | ca.SX  # the blocks' values, then their column
    field_jac: list[ca.SX] | ca.SX
    field, field_jac = [], []
    for b in range(n_blocks):
        best, grad = values[b, 0], gradients[:, b]
        for i in range(1, people):
            lower = values[b, i] < best
            best = ca.if_else(lower, values[b, i], best)
            grad = ca.if_else(lower, gradients[:, i * n_blocks + b], grad)
        field.append(best)
        field_jac.append(ca.mtimes(grad.T, start_jac[2 * b : 2 * b + 2, :]))
    field = ca.vertcat(*field)
    field_jac = ca.vertcat(*field_jac)
    # braking rows on u_0 (constraints.braking): the person matrix they read, world frame
    rows = [now[j, :].T for j in range(8)]  # distance, bearing, d_safety, required, ...

    def braking_matrix(margin):
        return ca.horzcat(
            margin,
            rows[6],
            persons[0, :].T - x0[0],
            persons[1, :].T - x0[1],
            persons[2, :].T,
            persons[3, :].T,
            rows[1],
            rows[4],
        )

    planned, monitored = braking_matrix(rows[5]), braking_matrix(rows[7])
    assert planned.shape[1] == BRAKING_COLUMNS
    braking_coeff, braking_rhs = braking_rows(
        profile, planned, speed_bound, brake_accel, rotation, motion[3:5], x0[2], n_cmd
    )
    speed_cap = SpeedCap(Layout(blocks=tuple(blocks), nu=nu, people=people))
    speed_coeff, speed_rhs = speed_cap.expressions(field, field_jac, stacked)
    outputs = [
        *rows[:7],
        monitored,  # (K, 8) column-major: the (8, K) array numpy reads
        braking_coeff.T,
        braking_rhs,
        speed_coeff.T,
        speed_rhs,
        field,
        field_jac,
    ]
    inputs = [x0, stacked, persons, motion, now, values, gradients, start_jac]
    return ca.Function("combine", inputs, [ca.densify(out) for out in outputs], {"cse": True})


@lru_cache(maxsize=8)
def prediction_function(
    profile: RobotProfile, params: ProxemicParams, blocks: tuple[int, ...], dt: float, people: int
) -> ca.Function:
    """casadi Function of (x0 (3), U (B*nu), persons (PERSON_COLUMNS, K), motion
    (MOTION_INPUTS)).

    Outputs (dense), now: distance, bearing (body frame), d_safety, required (d_safety plus the
    footprint's reach beyond robot_size for any heading change up to the motion's rotation
    [rad]; the engaged person's stop target when larger), considered (slot used and inside the
    public zone), margin (distance - required, FAR_MARGIN when not considered), closing (speed
    towards the robot, >= 0; 0 when not considered), each (K,); braking_people (K,
    BRAKING_COLUMNS), the monitor's input (margins to the safety requirement: for the engaged
    person not the stop target, which only the plan's braking rows use); the QP rows of the
    braking, separation, comfort and speed-cap parts (``<part>_coeff`` transposed, (columns,
    rows), and ``<part>_rhs``); along
    the plan: positions (2, B), J (2B, B*nu), offset (K*B,), d_safety (K*B,), required (K*B,,
    at least the engaged person's stop target), field (B,), field_jac (B, B*nu). Row i*B + c is
    person i at check c. Built once per (profile, params, blocks, dt, K) and cached.

    Three expression graphs: the rollout, one person slot (mapped over the K slots: the
    compiled code holds one copy of it, not K, and stays in the processor's cache) and the
    combination (field minimum, braking and speed-cap rows).

    At the check points the footprint's reach uses the predicted heading (the braking rows, on
    the command sent now, account for turning while stopping). The speed field leaves out
    people not considered and people already inside their required distance (the braking rows
    forbid approaching them; a zero cap would keep the robot from leaving).
    """
    nu, n_blocks = profile.nu, len(blocks)
    rollout = _rollout_function(profile, blocks, dt)
    person = _person_function(profile, params, blocks, dt, rollout)
    mapped = person.map("people", "serial", people, [0, 1, 2, 3, 4, 5, 6, 8], [])
    combine = _combine_function(profile, blocks, people, rollout)
    x0 = ca.MX.sym("x0", 3)
    stacked = ca.MX.sym("U", n_blocks * nu)
    persons = ca.MX.sym("persons", PERSON_COLUMNS, people)
    motion = ca.MX.sym("motion", MOTION_INPUTS)
    positions, jac, ubar_term, yaw_c, yaw_s, starts, start_jac = rollout(x0, stacked)
    (now, offset, d_safety, required, sep_coeff, sep_rhs, com_coeff, com_rhs, values, grads) = (
        mapped(x0, positions, jac, ubar_term, yaw_c, yaw_s, starts, persons, motion)
    )
    combined = combine(x0, stacked, persons, motion, now, values, grads, start_jac)
    (distance, bearing, d_now, required_now, considered, margin, closing) = combined[:7]
    (braking_people, braking_coeff, braking_rhs, speed_coeff, speed_rhs, field, field_jac) = (
        combined[7:]
    )
    named = {
        "distance_now": distance,
        "bearing_now": bearing,
        "d_safety_now": d_now,
        "required_now": required_now,
        "considered": considered,
        "margin": margin,
        "closing": closing,
        "braking_people": braking_people,
        "braking_coeff": braking_coeff,
        "braking_rhs": braking_rhs,
        "separation_coeff": sep_coeff,
        "separation_rhs": sep_rhs,
        "comfort_coeff": com_coeff,
        "comfort_rhs": com_rhs,
        "speed_cap_coeff": speed_coeff,
        "speed_cap_rhs": speed_rhs,
        "positions": positions,
        "J": ca.densify(jac),
        "offset": offset,
        "d_safety": d_safety,
        "required": required,
        "field": field,
        "field_jac": field_jac,
    }
    return ca.Function(
        "prediction",
        [x0, stacked, persons, motion],
        list(named.values()),
        ["x0", "U", "persons", "motion"],
        list(named),
    )


class Prediction:
    """Evaluates :func:`prediction_function` through fixed numpy buffers (no conversions).

    casadi writes every output into one flat buffer; :meth:`evaluate` copies it once, and the
    attributes are views of that copy (this tick's values, kept when the next tick runs):
    ``distance_now``, ``bearing_now``, ``d_safety_now``, ``required_now``, ``considered``,
    ``margin``, ``closing`` (K,), ``braking_people`` (BRAKING_COLUMNS, K), ``rows`` (per
    part, (coefficients, rhs) of the rows the function writes: braking, separation, comfort,
    speed_cap), ``positions`` (B, 2), ``jacobian`` (B, 2, B*nu), ``offset`` (K, B),
    ``d_safety`` (K, B), ``required`` (K, B), ``field`` (B,), ``field_jac`` (B, B*nu).
    """

    def __init__(
        self,
        profile: RobotProfile,
        params: ProxemicParams,
        blocks: tuple[int, ...],
        dt: float,
        people: int,
        native_mode: str = "auto",
    ) -> None:
        function = prediction_function(profile, params, tuple(blocks), float(dt), people)
        self.function = native(function, native_mode)
        nb, nvar, K = len(blocks), len(blocks) * profile.nu, people
        self.x0 = np.zeros(3)
        self.commands = np.zeros(nvar)
        self.persons = np.zeros((K, PERSON_COLUMNS))  # casadi (columns, K), column-major
        self.motion = np.zeros(MOTION_INPUTS)
        sizes = [self.function.nnz_out(i) for i in range(self.function.n_out())]
        ends = np.cumsum(sizes)
        self._slices = {
            name: slice(end - size, end)
            for name, size, end in zip(self.function.name_out(), sizes, ends, strict=True)
        }
        self._values = np.zeros(int(ends[-1]))  # every output, in the function's order
        buffer, self._eval = self.function.buffer()
        self._buffer = buffer
        # ignores: casadi's stub requires set_arg/set_res's size, numpy declares no Buffer for 3.10
        for i, array in enumerate((self.x0, self.commands, self.persons, self.motion)):
            buffer.set_arg(i, memoryview(array))  # type: ignore[call-arg,arg-type]
        for i, part in enumerate(self._slices.values()):
            buffer.set_res(i, memoryview(self._values[part]))  # type: ignore[call-arg,arg-type]
        self.shape = (K, nb, nvar)
        # coefficient columns of each part's rows (comfort: the commands and its slack)
        self._row_widths = {
            "braking": nvar,
            "separation": nvar,
            "comfort": nvar + 1,
            "speed_cap": nvar,
        }
        self.check_times = np.cumsum(blocks) * dt  # (B,) time of each check point [s]

    def evaluate(self, state, commands, persons, motion) -> None:
        """Run the function for this tick (inputs copied into the buffers; ``persons`` None:
        the caller has written :attr:`persons` in place). ``motion``: (MOTION_INPUTS,)."""
        self.x0[:] = state
        self.commands[:] = commands.reshape(-1)
        if persons is not None:
            self.persons[:] = persons
        self.motion[:] = motion
        self._eval()
        K, nb, nvar = self.shape
        values = self._values.copy()
        out = {name: values[part] for name, part in self._slices.items()}
        self.distance_now = out["distance_now"]
        self.bearing_now = out["bearing_now"]
        self.d_safety_now = out["d_safety_now"]
        self.required_now = out["required_now"]
        self.considered = out["considered"]
        self.margin = out["margin"]
        self.closing = out["closing"]
        self.braking_people = out["braking_people"].reshape(BRAKING_COLUMNS, K)
        self.rows = {
            name: (out[name + "_coeff"].reshape(-1, width), out[name + "_rhs"])
            for name, width in self._row_widths.items()
        }
        self.field = out["field"]
        # casadi writes column-major: a C-ordered (cols, rows) block is the transpose.
        self.positions = out["positions"].reshape(nb, 2)
        self.jacobian = out["J"].reshape(nvar, 2 * nb).T.reshape(nb, 2, nvar)
        self.offset = out["offset"].reshape(K, nb)
        self.d_safety = out["d_safety"].reshape(K, nb)
        self.required = out["required"].reshape(K, nb)
        self.field_jac = out["field_jac"].reshape(nvar, nb).T


__all__ = ["FAR_MARGIN", "MOTION_INPUTS", "PERSON_COLUMNS", "Prediction", "prediction_function"]
