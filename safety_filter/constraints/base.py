"""What every constraint part sees each tick, and the interface a part implements.

Decision variables x = [U (B*nu), speed-cap slacks (B), comfort slack (1)], U the stacked body
frame commands of the B blocks of the plan (:class:`Layout`). A part owns a fixed block of rows
of G x <= h; each tick it writes the values of its block in place (fixed shape; rows that do not
apply become always-true filler rows ``0 x <= FILLER``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from ..config import RobotProfile
from ..proxemics.params import ProxemicParams
from ..qp_problem import NO_BOUND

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


@dataclass
class TickData:
    """Everything the parts need for one tick (world frame unless stated; K person slots).

    Attributes:
        profile, params: the robot profile and the proxemic settings.
        dt: control period [s].
        state: (x, y, yaw) of the robot [m, m, rad].
        command: (nu,) the command being executed (smoothed output of the last tick).
        accel: (nu,) its rate of change [m/s^2, rad/s^2].
        nominal: (nu,) the nominal command, body frame.
        linearization: (B, nu) the block commands the model is linearised around.
        positions: (B, 2) predicted positions at the check steps (block ends) [m].
        jacobian: (B, 2, B*nu) d positions / d U there [s].
        normal_offset: (K, B) n_ik . (offset_k - q_ik) [m].
        check_times: (B,) time of each check step from now [s].
        active: (K,) slot holds a considered person. engaged: (K,) the interaction target.
        person_position: (K, 2) [m]. person_velocity: (K, 2) [m/s].
        distance: (K,) current distance from the robot's reference point [m].
        bearing: (K,) direction of the person in the body frame [rad].
        d_safety: (K,) direction-dependent safety distance towards the robot now [m] (Eq. 1).
        required: (K,) distance the robot must keep now [m]: d_safety plus the footprint beyond
            robot_size (for the engaged person: the stop target, never less).
        margin: (K,) distance - required [m] (<= 0: the person is already inside).
        closing: (K,) the person's speed towards the robot's reference point now [m/s] (>= 0):
            the rate at which they consume the margin while the robot stops.
        required_pred: (K, B) required distance at the check steps [m].
        d_safety_pred: (K, B) safety distance at the check steps [m].
        field_value: (B,) speed-limit field where each block starts [m/s].
        field_jacobian: (B, B*nu) its derivative with respect to U (grad f . J) [1].
        rows: per part evaluated by the per-tick casadi function (braking, separation,
            comfort, speed_cap): (command coefficients (rows, B*nu), for comfort with one more
            column, the slack's; right-hand sides (rows,)).
        braking_people: (8, K) what the braking monitor reads (:mod:`.braking`; margins to
            the safety requirement, the engaged person's stop target left to the plan).
        speed_bound: V, the largest translational speed u_0 may have [m/s].
        yaw_bound: the largest |yaw rate| u_0 may have [rad/s].
        rotation: heading change the braking rows allow for while stopping [rad].
        brake_accel: acceleration towards the people assumed at the start of a stop [m/s^2].
        robot_velocity: (2,) world-frame translational velocity of the executed command [m/s].

    Derived on access (not needed to build the QP): :attr:`offset`, :attr:`predicted`,
    :attr:`normal_coeff`.
    """

    profile: RobotProfile
    params: ProxemicParams
    dt: float
    state: NDArray[np.float64]
    command: NDArray[np.float64]
    accel: NDArray[np.float64]
    nominal: NDArray[np.float64]
    linearization: NDArray[np.float64]
    positions: NDArray[np.float64]
    jacobian: NDArray[np.float64]
    normal_offset: NDArray[np.float64]
    check_times: NDArray[np.float64]
    active: NDArray[np.bool_]
    engaged: NDArray[np.bool_]
    person_position: NDArray[np.float64]
    person_velocity: NDArray[np.float64]
    distance: NDArray[np.float64]
    bearing: NDArray[np.float64]
    d_safety: NDArray[np.float64]
    required: NDArray[np.float64]
    margin: NDArray[np.float64]
    closing: NDArray[np.float64]
    required_pred: NDArray[np.float64]
    d_safety_pred: NDArray[np.float64]
    field_value: NDArray[np.float64]
    field_jacobian: NDArray[np.float64]
    rows: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]
    braking_people: NDArray[np.float64]
    speed_bound: float
    yaw_bound: float
    rotation: float
    brake_accel: float
    robot_velocity: tuple[float, float]

    @cached_property
    def offset(self) -> NDArray[np.float64]:
        """(B, 2) positions at U = 0 in the linear model: positions - jacobian @ U_bar [m]."""
        return self.positions - self.jacobian @ self.linearization.reshape(-1)

    @cached_property
    def normal_coeff(self) -> NDArray[np.float64]:
        """(K, B, B*nu) n_ik^T J_k, n_ik the unit vector from person i's predicted position to
        the robot's predicted position at check k [s] (numpy; the per-tick casadi function
        forms the rows from the same quantity)."""
        away = self.positions[None, :, :] - self.predicted
        away /= np.maximum(np.linalg.norm(away, axis=2, keepdims=True), 1e-9)
        return np.einsum("kbi,bij->kbj", away, self.jacobian)

    @cached_property
    def predicted(self) -> NDArray[np.float64]:
        """(K, B, 2) person positions at the check steps, constant velocity [m]."""
        times = self.check_times[None, :, None]
        return self.person_position[:, None, :] + self.person_velocity[:, None, :] * times


class ConstraintPart:
    """A block of rows of G x <= h with a fixed shape.

    Subclasses set ``name``, ``hard`` (safety row, never relaxed by a slack) and implement
    :meth:`rows`, :meth:`pattern` (structural non-zeros, for sparse backends), :meth:`fill` and,
    when some entries never change, :meth:`static`.
    """

    name: str = ""
    hard: bool = True

    def __init__(self, layout: Layout) -> None:
        self.layout = layout

    def rows(self) -> int:
        """Number of rows of the block."""
        raise NotImplementedError

    def pattern(self) -> NDArray[np.bool_]:
        """(rows, n) mask of the entries that may be non-zero."""
        raise NotImplementedError

    def static(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The block's entries that are the same every tick, (rows, n) and (rows,); zeros by
        default. The builder starts each tick's block from them."""
        return np.zeros((self.rows(), self.layout.n)), np.zeros(self.rows())

    def fill(self, data: TickData, G: NDArray[np.float64], h: NDArray[np.float64]) -> None:
        """Write this tick's values into the views ``G`` (rows, n) and ``h`` (rows,), which
        hold :meth:`static` on entry."""
        raise NotImplementedError


def check_dependency(layout: Layout) -> NDArray[np.bool_]:
    """(B, B*nu) mask: the position at the end of block c depends on blocks 0..c."""
    blocks = np.arange(layout.n_blocks)
    column_block = np.repeat(blocks, layout.nu)
    return column_block[None, :] <= blocks[:, None]


def start_dependency(layout: Layout) -> NDArray[np.bool_]:
    """(B, B*nu) mask: the position where block b starts depends on blocks 0..b-1."""
    blocks = np.arange(layout.n_blocks)
    column_block = np.repeat(blocks, layout.nu)
    return column_block[None, :] < blocks[:, None]


def world_velocity(
    command: NDArray[np.float64], yaw: float, profile: RobotProfile
) -> tuple[float, float]:
    """World-frame translational velocity [m/s] of a body-frame command (nu,) at heading
    ``yaw`` [rad]."""
    cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
    vx = float(command[0])
    vy = float(command[1]) if profile.nu == 3 else 0.0
    return (cos_yaw * vx - sin_yaw * vy, sin_yaw * vx + cos_yaw * vy)


def translational_speed(command: NDArray[np.float64], profile: RobotProfile) -> float:
    """|translational part| of a command (nu,) [m/s]."""
    if profile.nu == 2:
        return abs(float(command[0]))
    return float(math.hypot(command[0], command[1]))


def speeding_up(
    command: NDArray[np.float64], accel: NDArray[np.float64], profile: RobotProfile
) -> float:
    """Acceleration the braking bound must assume at the start of a stop [m/s^2]: the
    component along the motion when it speeds the robot up, plus the whole sideways part
    (holonomic); all of it when the robot is (nearly) still."""
    if profile.nu == 2:
        vx, ax = float(command[0]), float(accel[0])
        return abs(ax) if abs(vx) < 1e-6 else max(ax * math.copysign(1.0, vx), 0.0)
    v, a = np.asarray(command[:2], float), np.asarray(accel[:2], float)
    speed = math.hypot(v[0], v[1])
    if speed < 1e-6:
        return float(math.hypot(a[0], a[1]))
    along = float(a @ v) / speed
    side = a - along * v / speed
    return max(along, 0.0) + float(math.hypot(side[0], side[1]))
