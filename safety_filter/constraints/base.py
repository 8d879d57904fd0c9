"""The interface a constraint part implements, and the terms it writes its rows from.

Decision variables x = [U (B*nu), speed-cap slacks (B), comfort slack (1)], U the stacked body
frame commands of the B blocks of the plan (:class:`Layout`). A part owns a fixed block of rows
of G x <= h, written once as casadi expressions: per person slot from :class:`SlotTerms` (the
per-person function is mapped over the K slots) or once per tick from :class:`TickTerms`. The
per-tick function of :mod:`~safety_filter.model` stacks the parts' blocks, in the order of the
part list, into G and h; the blocks' structural non-zeros are the QP's sparsity pattern. Rows
that do not apply this tick are always-true filler rows ``0 x <= FILLER``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..config import RobotProfile
from ..proxemics.params import ProxemicParams
from ..qp_problem import NO_BOUND

#: A command-like vector (nu,): an array or the same numbers as floats.
Vector = NDArray[np.float64] | Sequence[float]

#: Right-hand side of an always-true filler row ``0 . x <= FILLER`` (finite: every backend
#: accepts it; the QP's "no bound", :data:`~safety_filter.qp_problem.NO_BOUND`).
FILLER: float = NO_BOUND


def default_blocks(horizon: int) -> tuple[int, ...]:
    """Lengths [steps] of the piecewise-constant command blocks over ``horizon`` steps:
    1, 2, 3, 6, 12, ... (the last one shortened), e.g. (1, 2, 3, 6, 8) for N = 20."""
    lengths: list[int] = []
    size = 1
    while sum(lengths) < horizon:
        lengths.append(min(size, horizon - sum(lengths)))
        size = size + 1 if size < 3 else 2 * size
    return tuple(lengths)


@dataclass(frozen=True)
class Layout:
    """Column layout of x and the problem's sizes.

    The plan holds the command constant over blocks of steps (move blocking): block b covers
    ``blocks[b]`` control periods. The first block is one period long: u_0 is the command sent
    now. Position constraints are checked at the end of each block.

    Attributes:
        blocks: block lengths [steps], summing to the horizon N. nu: command axes.
        people: K person slots.
    """

    blocks: tuple[int, ...]
    nu: int
    people: int

    @cached_property
    def horizon(self) -> int:
        """N steps."""
        return sum(self.blocks)

    @cached_property
    def n_blocks(self) -> int:
        """Number of command blocks B (= number of check points)."""
        return len(self.blocks)

    @cached_property
    def starts(self) -> NDArray[np.int_]:
        """(B,) step index at which each block starts (0 for u_0)."""
        return np.concatenate([[0], np.cumsum(self.blocks)[:-1]]).astype(int)

    def check_times(self, dt: float) -> NDArray[np.float64]:
        """(B,) time [s] from now of each check point (block end), ``dt`` the control period."""
        return np.cumsum(self.blocks) * dt

    @cached_property
    def n_commands(self) -> int:
        """Columns of U (B blocks x nu)."""
        return self.n_blocks * self.nu

    @cached_property
    def speed_slack(self) -> slice:
        """Columns of the speed-cap slacks (one per block)."""
        start = self.n_commands
        return slice(start, start + self.n_blocks)

    @cached_property
    def comfort_slack(self) -> slice:
        """Column of the comfort slack (one, shared by every person: the deepest intrusion)."""
        start = self.n_commands + self.n_blocks
        return slice(start, start + 1)

    @cached_property
    def n(self) -> int:
        """Number of variables."""
        return self.n_commands + self.n_blocks + 1

    def command(self, b: int) -> slice:
        """Columns of block b's command."""
        return slice(b * self.nu, (b + 1) * self.nu)


@dataclass(frozen=True)
class SlotTerms:
    """One person slot in the per-tick function (casadi expressions; world frame).

    Attributes:
        considered: 1 when the slot holds a person inside their public zone, else 0.
        engaged: true for the person the robot is sent to (considered).
        margin: distance now minus the required distance [m] (the engaged person: to the stop
            target).
        speed: the person's speed [m/s]. distance: their distance now [m].
        comfort_scale: their habituation scale of the comfort terms (1: the paper's).
        coefficients: per check point c (block end), n_c^T J_c (1, B*nu) [s]: n_c the unit
            vector from the person's predicted position to the robot's there, J_c the Jacobian
            of that position with respect to U.
        offsets: per check point, n_c . (p̄_c - J_c Ū - q_c) [m] (p = p̄ + J (U - Ū) linearised).
        d_safety: per check point, the direction-dependent safety distance there [m].
        required: per check point, the required distance [m] (d_safety plus the footprint;
            the engaged person's stop target when larger).
        commands: (B*nu,) the linearisation Ū.
        field_used: 1 when this person's speed-limit field applies (considered and not
            already inside their required distance), else 0.
        field: per block start b, this person's field f(p̄_b) there [m/s] (Eq. 3-5, 0 inside
            the safety distance; the amplitude A when the field does not apply).
        field_jacobian: per block start, (1, B*nu) its derivative grad f(p̄_b)^T J_b^start with
            respect to U [1] (J_b^start: the block start's Jacobian; zero for b = 0).
        towards: per block start, (forward, left): the unit vector from the robot's
            linearisation point p̄_b to the person, in the predicted body frame there (the
            measured heading for b = 0, the heading at the end of block b - 1 after).
    """

    considered: Any
    engaged: Any
    margin: Any
    speed: Any
    distance: Any
    comfort_scale: Any
    coefficients: list[Any]
    offsets: list[Any]
    d_safety: list[Any]
    required: list[Any]
    commands: Any
    field_used: Any
    field: list[Any]
    field_jacobian: list[Any]
    towards: list[tuple[Any, Any]]


@dataclass(frozen=True)
class GroupTerms:
    """One group slot's keep-out disc (:mod:`~safety_filter.groups`) in the per-tick function
    (casadi expressions, world frame).

    Attributes:
        used: 1 when the slot holds a group the robot must keep out of, else 0.
        radius: the disc's radius plus the footprint's largest reach [m].
        coefficients, offsets: per check point, the half-plane terms of :class:`SlotTerms`
            from the disc's predicted centre (constant velocity).
    """

    used: Any
    radius: Any
    coefficients: list[Any]
    offsets: list[Any]


@dataclass(frozen=True)
class TickTerms:
    """The whole tick in the per-tick function (casadi expressions; world frame).

    Attributes:
        state: (3,) robot (x, y, yaw) [m, m, rad]. commands: (B*nu,) the linearisation Ū.
        rotation: heading change the braking rows allow while stopping [rad].
        speed_bound: V, the largest translational speed u_0 may have [m/s].
        brake_accel: acceleration assumed at the start of a stop [m/s^2].
        robot_velocity: (2,) world velocity of the executed command [m/s].
        people: (K, len(BrakingColumn)) the braking matrix (:mod:`.braking`), the plan's
            margins. field: (B,) speed-limit field where each block starts [m/s].
        field_jacobian: (B, B*nu) its derivative with respect to U [1].
        groups: the group slots' keep-out discs.
    """

    state: Any
    commands: Any
    rotation: Any
    speed_bound: Any
    brake_accel: Any
    robot_velocity: Any
    people: Any
    field: Any
    field_jacobian: Any
    groups: list[GroupTerms]


class ConstraintPart:
    """A block of rows of G x <= h with a fixed shape, written as casadi expressions.

    Subclasses set ``name``, ``hard`` (a safety row, never relaxed by a slack) and ``per_slot``,
    and implement :meth:`slot_rows` (``per_slot``: the rows of one person slot, stacked over
    the K slots person-major) or :meth:`tick_rows`. A new constraint is a new part plus its
    entry in :data:`~safety_filter.constraints.PARTS`; a part that implements one speed rule
    sets ``speed_rule``.
    """

    name: str = ""
    hard: bool = True
    per_slot: bool = False
    #: The :attr:`~safety_filter.config.FilterConfig.speed_rule` this part implements (None:
    #: the part belongs to every rule; :func:`~safety_filter.constraints.parts_for`).
    speed_rule: str | None = None

    def __init__(
        self, layout: Layout, profile: RobotProfile, params: ProxemicParams, dt: float
    ) -> None:
        self.layout = layout
        self.profile = profile
        self.params = params
        self.dt = dt

    def slot_rows(self, slot: SlotTerms) -> tuple[ca.SX, ca.SX]:
        """(G rows (r, n), h (r,)) of one person slot."""
        raise NotImplementedError

    def tick_rows(self, tick: TickTerms) -> tuple[ca.SX, ca.SX]:
        """(G rows (r, n), h (r,)) of the tick."""
        raise NotImplementedError

    def full_rows(self, commands: ca.SX, slacks: ca.SX | None = None) -> ca.SX:
        """Rows (r, n) from their coefficients on U (r, B*nu) and on the slack columns (r,
        B + 1: speed-cap slacks, then the comfort slack), structural zeros when None."""
        lay = self.layout
        if slacks is None:
            slacks = ca.SX(commands.shape[0], lay.n - lay.n_commands)
        return ca.horzcat(commands, slacks)


def world_velocity(command: Vector, yaw: float, profile: RobotProfile) -> tuple[float, float]:
    """World-frame translational velocity [m/s] of a body-frame command (nu,) at heading
    ``yaw`` [rad]."""
    cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
    vx = float(command[0])
    vy = float(command[1]) if profile.nu == 3 else 0.0
    return (cos_yaw * vx - sin_yaw * vy, sin_yaw * vx + cos_yaw * vy)


def translational_speed(command: Vector, profile: RobotProfile) -> float:
    """|translational part| of a command (nu,) [m/s]."""
    if profile.nu == 2:
        return abs(float(command[0]))
    return float(math.hypot(command[0], command[1]))


def speeding_up(command: Vector, accel: Vector, profile: RobotProfile) -> float:
    """Acceleration the braking bound must assume at the start of a stop [m/s^2]: the
    component along the motion when it speeds the robot up, plus the whole sideways part
    (holonomic); all of it when the robot is (nearly) still. On floats (the dot product in
    numpy's order: a_x v_x + a_y v_y)."""
    if profile.nu == 2:
        vx, ax = float(command[0]), float(accel[0])
        return abs(ax) if abs(vx) < 1e-6 else max(ax * math.copysign(1.0, vx), 0.0)
    vx, vy, ax, ay = float(command[0]), float(command[1]), float(accel[0]), float(accel[1])
    speed = math.hypot(vx, vy)
    if speed < 1e-6:
        return math.hypot(ax, ay)
    along = (ax * vx + ay * vy) / speed
    return max(along, 0.0) + math.hypot(ax - along * vx / speed, ay - along * vy / speed)
