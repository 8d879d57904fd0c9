"""What every constraint part sees each tick, and the interface a part implements.

Decision variables x = [U (N*nu), speed-cap slacks (N), comfort slacks (K)], U the stacked body
frame commands u_0..u_{N-1}. A part owns a fixed block of rows of G x <= h; each tick it writes the
values of its block in place (fixed shape; rows that do not apply become always-true filler rows
``0 x <= FILLER``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..config import RobotProfile
from ..proxemics.params import ProxemicParams

#: Right-hand side of an always-true filler row ``0 . x <= FILLER`` (finite: every backend
#: accepts it).
FILLER: float = 1e6


@dataclass
class Layout:
    """Column layout of x and the problem's sizes.

    Attributes:
        horizon: N steps. nu: command axes. people: K person slots.
    """

    horizon: int
    nu: int
    people: int

    @property
    def n_commands(self) -> int:
        """Columns of U."""
        return self.horizon * self.nu

    @property
    def speed_slack(self) -> slice:
        """Columns of the speed-cap slacks (one per step)."""
        start = self.n_commands
        return slice(start, start + self.horizon)

    @property
    def comfort_slack(self) -> slice:
        """Columns of the comfort slacks (one per person slot)."""
        start = self.n_commands + self.horizon
        return slice(start, start + self.people)

    @property
    def n(self) -> int:
        """Number of variables."""
        return self.n_commands + self.horizon + self.people

    def command(self, k: int) -> slice:
        """Columns of u_k."""
        return slice(k * self.nu, (k + 1) * self.nu)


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
        linearization: (N, nu) the command sequence the model is linearised around.
        positions: (N, 2) predicted positions after steps 1..N along ``linearization`` [m].
        yaws: (N,) predicted headings [rad].
        jacobian: (N, 2, N*nu) d positions / d U [s].
        offset: (N, 2) positions at U = 0 in the linear model: positions - jacobian @ U_bar [m].
        active: (K,) slot holds a considered person. engaged: (K,) the interaction target.
        person_position: (K, 2) [m]. person_velocity: (K, 2) [m/s].
        predicted: (K, N, 2) person positions at steps 1..N, constant velocity [m].
        distance: (K,) current distance from the robot's reference point [m].
        bearing: (K,) direction of the person in the body frame [rad].
        d_safety: (K,) direction-dependent safety distance towards the robot now [m] (Eq. 1).
        required: (K,) distance the robot must keep now [m]: d_safety plus the footprint beyond
            robot_size (for the engaged person: the stop target, never less).
        margin: (K,) distance - required [m] (<= 0: the person is already inside).
        required_pred: (K, N) required distance at steps 1..N [m].
        d_safety_pred: (K, N) safety distance at steps 1..N [m].
        field_value: (N,) speed-limit field at the positions where u_0..u_{N-1} start [m/s].
        field_gradient: (N, 2) its gradient [1/s].
        any_active: some slot is active.
        speed_bound: V, the largest translational speed u_0 may have [m/s].
        yaw_bound: the largest |yaw rate| u_0 may have [rad/s].
        rotation: heading change the braking rows allow for while stopping [rad].
        brake_accel: acceleration towards the people assumed at the start of a stop [m/s^2].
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
    yaws: NDArray[np.float64]
    jacobian: NDArray[np.float64]
    offset: NDArray[np.float64]
    active: NDArray[np.bool_]
    engaged: NDArray[np.bool_]
    person_position: NDArray[np.float64]
    person_velocity: NDArray[np.float64]
    predicted: NDArray[np.float64]
    distance: NDArray[np.float64]
    bearing: NDArray[np.float64]
    d_safety: NDArray[np.float64]
    required: NDArray[np.float64]
    margin: NDArray[np.float64]
    required_pred: NDArray[np.float64]
    d_safety_pred: NDArray[np.float64]
    field_value: NDArray[np.float64]
    field_gradient: NDArray[np.float64]
    any_active: bool
    speed_bound: float
    yaw_bound: float
    rotation: float
    brake_accel: float


class ConstraintPart:
    """A block of rows of G x <= h with a fixed shape.

    Subclasses set ``name``, ``hard`` (safety row, never relaxed by a slack) and implement
    :meth:`rows`, :meth:`pattern` (structural non-zeros, for sparse backends) and :meth:`fill`.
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

    def fill(self, data: TickData, G: NDArray[np.float64], h: NDArray[np.float64]) -> None:
        """Write this tick's values into the views ``G`` (rows, n) and ``h`` (rows,)."""
        raise NotImplementedError


def lower_triangular_steps(layout: Layout) -> NDArray[np.bool_]:
    """(N, N*nu) mask: position after step k+1 depends on u_0..u_k."""
    steps = np.arange(layout.horizon)
    column_step = np.repeat(steps, layout.nu)
    return column_step[None, :] <= steps[:, None]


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
        v, a = float(command[0]), float(accel[0])
        return abs(a) if abs(v) < 1e-6 else max(a * math.copysign(1.0, v), 0.0)
    v, a = np.asarray(command[:2], float), np.asarray(accel[:2], float)
    speed = math.hypot(v[0], v[1])
    if speed < 1e-6:
        return float(math.hypot(a[0], a[1]))
    along = float(a @ v) / speed
    side = a - along * v / speed
    return max(along, 0.0) + float(math.hypot(side[0], side[1]))
