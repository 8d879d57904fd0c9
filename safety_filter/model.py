"""The per-tick model: one casadi function from the tick's inputs to the QP's rows G x <= h.

For the K person slots (:mod:`.people`) and the B check points of the plan (block ends) it
composes, in one compiled call:

- the robot's rollout along the linearisation plan and its Jacobian (:mod:`.dynamics`);
- for each slot (one expression graph, mapped over the K slots: the compiled code holds one copy
  of it): the person's facing, the direction-dependent safety distance now and at every check
  point (Eq. 1, :func:`~.proxemics.zones.safety_distance_towards`), the footprint's reach
  towards them, the engaged person's stop target, the margin and closing speed, the half-plane
  terms n^T J and offsets, the speed-limit field (Eq. 3-5,
  :func:`~.proxemics.speed_field.gaussian_field`) where each block starts and its gradient
  (and, for the closing-speed rule, its derivative with respect to U and the direction to the
  person there), and the rows of the per-slot constraint parts (:data:`~.constraints.PARTS`);
- for the tick: the field's minimum over people and its Jacobian (casadi's automatic
  differentiation through the rollout: exactly grad f(p̄) . J), the braking matrix, and the rows
  of the per-tick parts;
- G and h: every part's rows stacked in the part list's order, as copies in the whole tick's
  (MX) function rather than one SX assignment per entry (which was most of the compiled code:
  the C for K = 100 fell from 1.5 MB to 0.6 MB).

The equations are those of :mod:`.proxemics`, evaluated here with the casadi arithmetic
(:mod:`.arithmetic`); casadi runs them in its virtual machine or as compiled C (:mod:`.native`).
The layout of every packed array is named: :class:`~.people.PersonColumn` (input),
:class:`MotionInput`, :class:`NowColumn` and :class:`~.constraints.braking.BrakingColumn`.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Hashable
from functools import lru_cache
from typing import cast

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .arithmetic import CASADI
from .arrival import ARRIVAL_HYSTERESIS, stop_distance
from .config import RobotProfile
from .constraints.base import ConstraintPart, GroupTerms, Layout, SlotTerms, TickTerms
from .constraints.braking import BrakingColumn, approach_bound
from .dynamics import block_rollout
from .native import native
from .people import GroupColumn, PersonColumn
from .proxemics import speed_field
from .proxemics.attention import AttentionRules, attention_factors
from .proxemics.params import ProxemicParams

#: Margin of an empty or unconsidered slot [m].
FAR_MARGIN = 1e3


class MotionInput(enum.IntEnum):
    """Entries of the motion input (:class:`~.constraints.MotionLimits`)."""

    ROTATION = 0  # heading change allowed while stopping [rad]
    SPEED_BOUND = 1  # u_0's speed bound V [m/s]
    BRAKE_ACCEL = 2  # acceleration assumed at the start of a stop [m/s^2]
    VX = 3  # executed velocity, world frame [m/s]
    VY = 4


class NowColumn(enum.IntEnum):
    """What the function reports of each slot now (one column per slot)."""

    DISTANCE = 0  # from the robot's reference point [m]
    BEARING = 1  # of the person, body frame [rad]
    D_SAFETY = 2  # direction-dependent safety distance towards the robot [m]
    REQUIRED = 3  # d_safety plus the footprint's reach; the engaged person's stop target [m]
    CONSIDERED = 4  # slot used and inside the public zone (0/1)
    MARGIN = 5  # distance - required [m], FAR_MARGIN when not considered
    CLOSING = 6  # the person's speed towards the robot, >= 0, 0 when not considered [m/s]
    SAFETY_MARGIN = 7  # distance - the safety requirement alone [m] (what the monitor checks)
    SPEED_CAP = 8  # the field at the robot's position, 0 inside d_safety [m/s]
    ENGAGED = 9  # the engaged person, considered (0/1)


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


def _half_plane(positions, jac, ubar_term, k: int, qx, qy):
    """The half-plane terms at check point ``k`` from the point (qx, qy) [m]: n^T J_k (1,
    B*nu) and n . (p̄_k - J_k Ū - q), n the unit vector from q to the robot's p̄_k."""
    dx, dy = positions[0, k] - qx, positions[1, k] - qy
    dist = ca.fmax(ca.sqrt(dx**2 + dy**2), 1e-9)
    nx, ny = dx / dist, dy / dist
    coefficients = nx * jac[2 * k, :] + ny * jac[2 * k + 1, :]
    ox = positions[0, k] - ubar_term[2 * k] - qx
    oy = positions[1, k] - ubar_term[2 * k + 1] - qy
    return coefficients, nx * ox + ny * oy, (dx, dy, nx, ny)


#: Outputs of :func:`_slot_function` before the per-slot parts' rows: now, offsets, d_safety,
#: required, the field and its gradient.
_SLOT_VALUES = 6


def _slot_function(
    profile: RobotProfile,
    params: ProxemicParams,
    layout: Layout,
    rollout: ca.Function,
    parts: list[ConstraintPart],
    dt: float,
    attention: AttentionRules | None,
) -> ca.Function:
    """One person slot: (x0, the rollout's outputs but the last, person, motion, the block
    starts' Jacobian, Ū) -> now (len(NowColumn),), offsets, d_safety and required at the
    checks (B,), the field at the block starts (B,) and its gradient there (2, B), then G^T
    (n, r) and h (r,) of each per-slot part."""
    n_blocks = layout.n_blocks
    x0 = ca.SX.sym("x0", 3)
    positions = ca.SX.sym("positions", 2, n_blocks)
    jac = ca.SX.sym("J", rollout.sparsity_out(1))
    ubar_term = ca.SX.sym("JU", 2 * n_blocks)
    yaw_c = ca.SX.sym("yaw_cos", n_blocks)
    yaw_s = ca.SX.sym("yaw_sin", n_blocks)
    points = ca.SX.sym("starts", 2, n_blocks)
    person = ca.SX.sym("person", len(PersonColumn))
    motion = ca.SX.sym("motion", len(MotionInput))
    start_jac = ca.SX.sym("start_J", rollout.sparsity_out(6))
    commands = ca.SX.sym("U", layout.n_commands)
    col, ar = PersonColumn, CASADI
    corners = np.asarray(profile.footprint_corners)
    front_x, rear_x = float(corners[:, 0].max()), float(corners[:, 0].min())
    half_width = float(np.abs(corners[:, 1]).max())
    ends = layout.check_times(dt)

    px, py, vx, vy = person[col.X], person[col.Y], person[col.VX], person[col.VY]
    r_min, used = person[col.RADIUS], person[col.USED]
    speed = ca.sqrt(vx**2 + vy**2)
    hc, hs, defined = speed_field.facing(
        vx, vy, person[col.BODY_GIVEN] > 0.5, person[col.BODY_HEADING], params, ar
    )

    def safety_distance(dx, dy):
        """Eq. 1 towards the offset (dx, dy) from the person [m]."""
        alpha = speed_field.abs_bearing(dx * hc + dy * hs, dy * hc - dx * hs, ar)
        return speed_field.zone_safety_distance(speed, alpha, defined, r_min, params, ar)

    # now: the robot's reference point seen from the person
    dx, dy = x0[0] - px, x0[1] - py
    dist_now = ca.sqrt(dx**2 + dy**2)
    d_now = safety_distance(dx, dy)
    comfort_factor, dip_factor = 1.0, 1.0
    if attention is not None:  # a person facing away has not seen the robot
        seen_at = speed_field.abs_bearing(dx * hc + dy * hs, dy * hc - dx * hs, ar)
        comfort_factor, dip_factor = attention_factors(seen_at, defined, attention, ar)
    bearing = ca.atan2(-dy, -dx) - x0[2]
    bearing = ca.atan2(ca.sin(bearing), ca.cos(bearing))
    req_now = d_now + ca.fmax(
        _extent(bearing, motion[MotionInput.ROTATION], corners) - params.robot_size, 0.0
    )
    considered = used * (dist_now <= d_now * params.phi**4 + (req_now - d_now))
    intruder = dist_now <= req_now
    engaged = person[col.ENGAGED] * considered > 0.5
    # the stop distance from the safety distance now, or (the equilibrium rule's standing
    # person, .arrival) the one at rest: the tracker's speed noise does not move it
    d_rest = speed_field.zone_safety_distance(0.0, 0.0, defined, r_min, params, ar)
    d_stop = ca.if_else(person[col.AT_REST] > 0.5, d_rest, d_now)
    stop = stop_distance(person[col.STOP_OFFSET], person[col.STOP_FACTOR], d_stop, ar)
    stop = stop + person[col.HOLDING] * ARRIVAL_HYSTERESIS
    target = ca.if_else(engaged, ca.fmax(stop, req_now), req_now)
    towards = (vx * dx + vy * dy) / ca.fmax(dist_now, 1e-9)  # speed towards the robot
    margin = ca.if_else(considered > 0.5, dist_now - target, FAR_MARGIN)
    closing = ca.if_else(considered > 0.5, ca.fmax(towards, 0.0), 0.0)
    # the engaged person's margin to the stop target steers the plan (braking rows); the
    # monitor checks every person against the safety requirement itself (req_now)
    safety_margin = ca.if_else(considered > 0.5, dist_now - req_now, FAR_MARGIN)

    coefficients, offsets, d_rows, req_rows = [], [], [], []
    for k in range(n_blocks):
        qx, qy = px + vx * ends[k], py + vy * ends[k]
        coefficient, offset, (dx, dy, nx, ny) = _half_plane(positions, jac, ubar_term, k, qx, qy)
        coefficients.append(coefficient)
        offsets.append(offset)
        d_safety = safety_distance(dx, dy)
        # direction to the person in the predicted body frame, and the footprint's reach
        ex = -(nx * yaw_c[k] + ny * yaw_s[k])
        ey = -(-nx * yaw_s[k] + ny * yaw_c[k])
        reach = ca.if_else(ex >= 0, front_x * ex, rear_x * ex) + half_width * ca.fabs(ey)
        required = d_safety + ca.fmax(reach - params.robot_size, 0.0)
        d_rows.append(d_safety)
        req_rows.append(ca.if_else(engaged, ca.fmax(required, target), required))

    def field_at(px_, py_):
        """Eq. 3-5 at a point, 0 inside the safety distance there [m/s]."""
        dx, dy = px_ - px, py_ - py
        w, u = dx * hc + dy * hs, -dx * hs + dy * hc
        alpha = speed_field.abs_bearing(w, u, ar)
        scale = person[col.COMFORT_SCALE] * dip_factor
        value = speed_field.gaussian_field(w, u, alpha, speed, defined, params, ar, scale)[0]
        inside = ca.sqrt(dx**2 + dy**2) <= speed_field.zone_safety_distance(
            speed, alpha, defined, r_min, params, ar
        )
        return ca.if_else(inside, 0.0, value)

    # the field where each block starts; people not considered and people already inside their
    # required distance are left out (the braking rows forbid approaching them; a zero cap would
    # keep the robot from leaving)
    field_used = considered * (1 - intruder)
    field = ca.vertcat(*(field_at(points[0, b], points[1, b]) for b in range(n_blocks)))
    field = ca.if_else(field_used, field, params.amplitude)
    # each block's value depends on its own point only: keep the (1, 2) diagonal blocks
    gradient = ca.jacobian(field, ca.vec(points))
    gradient = ca.horzcat(*(gradient[b, 2 * b : 2 * b + 2].T for b in range(n_blocks)))
    # per block start: the field's derivative with respect to U, and the direction to the
    # person (from the point the field is evaluated at) in the predicted body frame there
    field_jacobian: list[ca.SX] = []
    directions: list[tuple[ca.SX, ca.SX]] = []
    for b in range(n_blocks):
        field_jacobian.append(ca.mtimes(gradient[:, b].T, start_jac[2 * b : 2 * b + 2, :]))
        ox, oy = px - points[0, b], py - points[1, b]
        span = ca.fmax(ca.sqrt(ox**2 + oy**2), 1e-9)
        cos_b, sin_b = (ca.cos(x0[2]), ca.sin(x0[2])) if b == 0 else (yaw_c[b - 1], yaw_s[b - 1])
        directions.append(((ox * cos_b + oy * sin_b) / span, (oy * cos_b - ox * sin_b) / span))
    slot = SlotTerms(
        considered=considered,
        engaged=engaged,
        margin=margin,
        speed=speed,
        distance=dist_now,
        comfort_scale=person[col.COMFORT_SCALE] * comfort_factor,
        coefficients=coefficients,
        offsets=offsets,
        d_safety=d_rows,
        required=req_rows,
        commands=commands,
        field_used=field_used,
        field=[field[b] for b in range(n_blocks)],
        field_jacobian=field_jacobian,
        towards=directions,
    )
    now: list[ca.SX] = [ca.SX(0.0)] * len(NowColumn)
    now[NowColumn.DISTANCE] = dist_now
    now[NowColumn.BEARING] = bearing
    now[NowColumn.D_SAFETY] = d_now
    now[NowColumn.REQUIRED] = target
    now[NowColumn.CONSIDERED] = considered
    now[NowColumn.MARGIN] = margin
    now[NowColumn.CLOSING] = closing
    now[NowColumn.SAFETY_MARGIN] = safety_margin
    now[NowColumn.SPEED_CAP] = field_at(x0[0], x0[1])
    now[NowColumn.ENGAGED] = engaged
    outputs = [
        ca.densify(ca.vertcat(*now)),
        ca.densify(ca.vertcat(*offsets)),
        ca.densify(ca.vertcat(*d_rows)),
        ca.densify(ca.vertcat(*req_rows)),
        ca.densify(field),
        ca.densify(gradient),
    ]
    for part in parts:
        G, h = part.slot_rows(slot)
        outputs += [G.T, ca.densify(h)]  # G^T keeps its structural zeros: the QP's pattern
    inputs = [x0, positions, jac, ubar_term, yaw_c, yaw_s, points, person, motion]
    inputs += [start_jac, commands]
    return ca.Function("slot", inputs, outputs, {"cse": True})


#: The :class:`ModelOutputs` every tick reads (viewed when the outputs are made).
_READ_EVERY_TICK = ("now", "monitored", "G", "h")


class ModelOutputs:
    """This tick's values from :class:`TickModel` (K slots, B checks): views of one copy of the
    function's flat output; those every tick reads (``now``, ``monitored``, ``G``, ``h``) made
    at once, the others when first read.

    Attributes:
        now: (len(NowColumn), K), e.g. ``now[NowColumn.MARGIN]``.
        monitored: (len(BrakingColumn), K) the braking monitor's input (margins to the safety
            requirement). braking_bound: (K,) the largest approach speed towards each
            person [m/s] the braking rows allow.
        G: (m, n), h: (m,) the QP's rows.
        positions: (B, 2) predicted check positions [m]. jacobian: (B, 2, B*nu) [s].
        offset, d_safety, required: (K, B) the half-plane offsets, safety and required
            distances at the checks [m]. field: (B,) the field where each block starts (minimum
            over the considered people) [m/s], field_jacobian: (B, B*nu).
    """

    now: NDArray[np.float64]
    monitored: NDArray[np.float64]
    braking_bound: NDArray[np.float64]
    G: NDArray[np.float64]
    h: NDArray[np.float64]
    positions: NDArray[np.float64]
    jacobian: NDArray[np.float64]
    offset: NDArray[np.float64]
    d_safety: NDArray[np.float64]
    required: NDArray[np.float64]
    field: NDArray[np.float64]
    field_jacobian: NDArray[np.float64]

    def __init__(self, values: NDArray[np.float64], views: dict[str, tuple[slice, Callable]]):
        self._values = values  # every output, in the function's order
        self._views = views  # name -> (its part of values, how to view it)
        for name in _READ_EVERY_TICK:
            part, view = views[name]
            setattr(self, name, view(values[part]))

    def __getattr__(self, name: str) -> NDArray[np.float64]:
        """The view ``name``, made once (later reads find it in the instance)."""
        if name.startswith("_"):  # not a view (e.g. copy/pickle before __init__ ran)
            raise AttributeError(name)
        try:
            part, view = self._views[name]
        except KeyError:
            raise AttributeError(f"ModelOutputs has no attribute {name!r}") from None
        array = view(self._values[part])
        self.__dict__[name] = array
        return array

    @property
    def considered(self) -> NDArray[np.bool_]:
        """(K,) the slot holds a person inside their public zone."""
        return self.now[NowColumn.CONSIDERED] > 0.5

    @property
    def engaged(self) -> NDArray[np.bool_]:
        """(K,) the considered engaged person."""
        return self.now[NowColumn.ENGAGED] > 0.5


@lru_cache(maxsize=8)
def model_function(
    profile: RobotProfile,
    params: ProxemicParams,
    blocks: tuple[int, ...],
    dt: float,
    people: int,
    parts: tuple[type[ConstraintPart], ...],
    groups: int = 0,
    attention: AttentionRules | None = None,
) -> tuple[ca.Function, dict[str, slice], NDArray[np.bool_], NDArray[np.bool_]]:
    """The per-tick function of (x0 (3), U (B*nu), persons (len(PersonColumn), K), motion
    (len(MotionInput)), groups (len(GroupColumn), G)) with named outputs (the fields of
    :class:`ModelOutputs`, G transposed), the row slice of each part, the hard-row mask (m,)
    and the sparsity pattern (m, n). Built once per (profile, params, blocks, dt, K, parts, G
    group slots, attention rules: None = off) and cached."""
    layout = Layout(blocks=tuple(blocks), nu=profile.nu, people=people)
    instances = [part(layout, profile, params, dt) for part in parts]
    slot_parts = [part for part in instances if part.per_slot]
    n_blocks, n_cmd = layout.n_blocks, layout.n_commands
    rollout = block_rollout(profile.kinematics, layout.blocks, dt)
    slot = _slot_function(profile, params, layout, rollout, slot_parts, dt, attention)
    mapped = slot.map("people", "serial", people, [0, 1, 2, 3, 4, 5, 6, 8, 9, 10], [])

    # --- the combination (SX): field minimum, braking matrix, the per-tick parts, G and h
    x0 = ca.SX.sym("x0", 3)
    stacked = ca.SX.sym("U", n_cmd)
    persons = ca.SX.sym("persons", len(PersonColumn), people)
    motion = ca.SX.sym("motion", len(MotionInput))
    group_input = ca.SX.sym("groups", len(GroupColumn), groups)
    positions = ca.SX.sym("positions", 2, n_blocks)
    jac = ca.SX.sym("J", rollout.sparsity_out(1))
    ubar_term = ca.SX.sym("JU", 2 * n_blocks)
    mapped_out = [ca.SX.sym(f"slot{i}", mapped.sparsity_out(i)) for i in range(mapped.n_out())]
    now, values, gradients = mapped_out[0], mapped_out[4], mapped_out[5]
    start_jac = ca.SX.sym("start_J", rollout.sparsity_out(6))
    field_rows, field_jac = [], []
    for b in range(n_blocks):  # the minimum over people; its gradient the minimising person's
        best, grad = values[b, 0], gradients[:, b]
        for i in range(1, people):
            lower = values[b, i] < best
            best = ca.if_else(lower, values[b, i], best)
            grad = ca.if_else(lower, gradients[:, i * n_blocks + b], grad)
        field_rows.append(best)
        field_jac.append(ca.mtimes(grad.T, start_jac[2 * b : 2 * b + 2, :]))
    field, field_jacobian = ca.vertcat(*field_rows), ca.vertcat(*field_jac)
    robot_velocity = motion[MotionInput.VX : MotionInput.VY + 1]

    def braking_matrix(margin):
        columns: list[ca.SX] = [ca.SX(0.0)] * len(BrakingColumn)
        columns[BrakingColumn.MARGIN] = margin
        columns[BrakingColumn.CLOSING] = now[NowColumn.CLOSING, :].T
        columns[BrakingColumn.REL_X] = persons[PersonColumn.X, :].T - x0[0]
        columns[BrakingColumn.REL_Y] = persons[PersonColumn.Y, :].T - x0[1]
        columns[BrakingColumn.VEL_X] = persons[PersonColumn.VX, :].T
        columns[BrakingColumn.VEL_Y] = persons[PersonColumn.VY, :].T
        columns[BrakingColumn.BEARING] = now[NowColumn.BEARING, :].T
        columns[BrakingColumn.CONSIDERED] = now[NowColumn.CONSIDERED, :].T
        return ca.horzcat(*columns)

    ends = layout.check_times(dt)
    reach = float(np.max(np.hypot(*np.asarray(profile.footprint_corners).T)))
    group_terms = []
    for g in range(groups):
        row = group_input[:, g]
        coefficients, offsets = [], []
        for k in range(n_blocks):
            qx = row[GroupColumn.CX] + row[GroupColumn.VX] * ends[k]
            qy = row[GroupColumn.CY] + row[GroupColumn.VY] * ends[k]
            coefficient, offset, _ = _half_plane(positions, jac, ubar_term, k, qx, qy)
            coefficients.append(coefficient)
            offsets.append(offset)
        radius = row[GroupColumn.RADIUS] + reach
        group_terms.append(GroupTerms(row[GroupColumn.USED], radius, coefficients, offsets))
    planned = braking_matrix(now[NowColumn.MARGIN, :].T)
    monitored = braking_matrix(now[NowColumn.SAFETY_MARGIN, :].T)
    tick = TickTerms(
        state=x0,
        commands=stacked,
        rotation=motion[MotionInput.ROTATION],
        speed_bound=motion[MotionInput.SPEED_BOUND],
        brake_accel=motion[MotionInput.BRAKE_ACCEL],
        robot_velocity=robot_velocity,
        people=planned,
        field=field,
        field_jacobian=field_jacobian,
        groups=group_terms,
    )
    bound = approach_bound(profile, planned, tick.speed_bound, tick.brake_accel)
    combine_out = {
        "monitored": monitored,  # (K, C) column-major: the (C, K) array numpy reads
        "braking_bound": bound,
        "field": field,
        "field_jacobian": field_jacobian,
    }
    tick_rows = []  # each per-tick part's G^T (its structural zeros: the QP's pattern) and h
    for part in instances:
        if not part.per_slot:
            part_G, part_h = part.tick_rows(tick)
            tick_rows += [part_G.T, ca.densify(part_h)]
    combine = ca.Function(
        "combine",
        [
            x0,
            stacked,
            persons,
            motion,
            group_input,
            positions,
            jac,
            ubar_term,
            start_jac,
            *mapped_out[:_SLOT_VALUES],
        ],
        [ca.densify(value) for value in combine_out.values()] + tick_rows,
        {"cse": True},
    )

    # --- the whole tick (MX): rollout -> slots -> combination
    x0_m = ca.MX.sym("x0", 3)
    stacked_m = ca.MX.sym("U", n_cmd)
    persons_m = ca.MX.sym("persons", len(PersonColumn), people)
    motion_m = ca.MX.sym("motion", len(MotionInput))
    groups_m = ca.MX.sym("groups", len(GroupColumn), groups)
    positions_m, jac_m, ubar_m, yaw_c, yaw_s, starts, start_j = rollout(x0_m, stacked_m)
    slots = mapped(
        x0_m,
        positions_m,
        jac_m,
        ubar_m,
        yaw_c,
        yaw_s,
        starts,
        persons_m,
        motion_m,
        start_j,
        stacked_m,
    )
    combined = combine(
        x0_m,
        stacked_m,
        persons_m,
        motion_m,
        groups_m,
        positions_m,
        jac_m,
        ubar_m,
        start_j,
        *slots[:_SLOT_VALUES],
    )
    # G and h stacked in the part list's order: copies at this level, not one SX assignment
    # per entry (which made most of the compiled code)
    blocks_t: list[ca.MX] = []
    rhs: list[ca.MX] = []
    slices, hard = {}, []
    from_combine = dict(zip(combine_out, combined[: len(combine_out)], strict=True))
    slot_rows = iter(slots[_SLOT_VALUES:])
    part_rows = iter(combined[len(combine_out) :])
    start = 0
    for part in instances:
        rows = slot_rows if part.per_slot else part_rows
        G_t, h = next(rows), ca.vec(next(rows))
        count = G_t.shape[1]
        blocks_t.append(G_t)
        rhs.append(h)
        slices[part.name] = slice(start, start + count)
        hard += [part.hard] * count
        start += count
    G_t = ca.horzcat(*blocks_t)
    pattern = np.array(ca.DM(G_t.sparsity(), 1)).T > 0.5
    named: dict[str, ca.MX] = {
        "now": slots[0],
        "monitored": from_combine["monitored"],
        "braking_bound": from_combine["braking_bound"],
        "G": ca.densify(G_t),  # (n, m) column-major: the (m, n) array numpy reads
        "h": ca.densify(ca.vertcat(*rhs)),
        "field": from_combine["field"],
        "field_jacobian": from_combine["field_jacobian"],
        "positions": positions_m,
        "jacobian": ca.densify(jac_m),
        "offset": slots[1],
        "d_safety": slots[2],
        "required": slots[3],
    }
    function = ca.Function(
        "tick_model",
        [x0_m, stacked_m, persons_m, motion_m, groups_m],
        list(named.values()),
        ["x0", "U", "persons", "motion", "groups"],
        list(named),
    )
    return function, slices, np.array(hard, dtype=bool), pattern


class TickModel:
    """Evaluates :func:`model_function` through fixed numpy buffers (no conversions).

    The inputs are attributes the caller writes (``persons`` by :meth:`PeopleSlots.pack
    <.people.PeopleSlots.pack>`); casadi writes every output into one flat buffer, which
    :meth:`evaluate` copies once: the :class:`ModelOutputs` it returns are views of that copy
    (this tick's values, kept when the next tick runs).
    """

    def __init__(
        self,
        profile: RobotProfile,
        params: ProxemicParams,
        blocks: tuple[int, ...],
        dt: float,
        people: int,
        parts: tuple[type[ConstraintPart], ...],
        native_mode: str = "auto",
        groups: int = 0,
        attention: AttentionRules | None = None,
    ) -> None:
        # (the cast: mypy 2.x does not see a tuple of classes as Hashable for lru_cache)
        key = cast(Hashable, tuple(parts))
        function, self.slices, self.hard_rows, self.pattern = model_function(
            profile, params, tuple(blocks), float(dt), people, key, groups, attention
        )
        self.function = native(function, native_mode)
        self.layout = Layout(blocks=tuple(blocks), nu=profile.nu, people=people)
        self.x0 = np.zeros(3)
        self.commands = np.zeros(self.layout.n_commands)
        self.persons = np.zeros((people, len(PersonColumn)))  # casadi's (C, K), column-major
        self.motion = np.zeros(len(MotionInput))
        self.groups = np.zeros((groups, len(GroupColumn)))  # casadi's (C, G), column-major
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
        inputs = (self.x0, self.commands, self.persons, self.motion, self.groups)
        for i, array in enumerate(inputs):
            buffer.set_arg(i, memoryview(array))  # type: ignore[call-arg,arg-type]
        for i, part in enumerate(self._slices.values()):
            buffer.set_res(i, memoryview(self._values[part]))  # type: ignore[call-arg,arg-type]
        self.check_times = self.layout.check_times(dt)  # (B,) time of each check point [s]
        # each ModelOutputs field: its part of the flat buffer and how to view it (casadi
        # writes column-major: a C-ordered (cols, rows) block is the transpose)
        lay = self.layout
        K, nb, nvar = people, lay.n_blocks, lay.n_commands
        shapes = {
            "now": lambda a: a.reshape(K, len(NowColumn)).T,
            "monitored": lambda a: a.reshape(len(BrakingColumn), K),
            "braking_bound": lambda a: a,
            "G": lambda a: a.reshape(-1, lay.n),
            "h": lambda a: a,
            "positions": lambda a: a.reshape(nb, 2),
            "jacobian": lambda a: a.reshape(nvar, 2 * nb).T.reshape(nb, 2, nvar),
            "offset": lambda a: a.reshape(K, nb),
            "d_safety": lambda a: a.reshape(K, nb),
            "required": lambda a: a.reshape(K, nb),
            "field": lambda a: a,
            "field_jacobian": lambda a: a.reshape(nvar, nb).T,
        }
        self._views = {name: (self._slices[name], shape) for name, shape in shapes.items()}

    def evaluate(
        self, state: NDArray[np.float64], commands: NDArray[np.float64], motion
    ) -> ModelOutputs:
        """Run the function for this tick: ``state`` (3,), the linearisation ``commands``
        (B, nu), ``motion`` a :class:`~.constraints.MotionLimits`; :attr:`persons` written
        by the caller."""
        self.x0[:] = state
        self.commands[:] = commands.reshape(-1)
        vx, vy = motion.robot_velocity
        # in MotionInput order
        self.motion[:] = (motion.rotation, motion.speed_bound, motion.brake_accel, vx, vy)
        self._eval()
        return ModelOutputs(self._values.copy(), self._views)


__all__ = [
    "FAR_MARGIN",
    "GroupColumn",
    "ModelOutputs",
    "MotionInput",
    "NowColumn",
    "TickModel",
    "model_function",
]
