"""Hard braking rows on the command sent now: the robot can always stop before each person.

For person i at bearing beta_i (body frame) with margin s_i = distance - required distance, the
approach component of u_0 must not exceed the oblique braking bound b_i
(:func:`~safety_filter.stopping.oblique_approach_speed`, reaction time t1, emergency deceleration
and jerk, current acceleration, u_0's speed bound V, and the person's closing speed, which
consumes the margin while the robot reacts and stops). The heading may turn by up to dpsi while
the robot stops (yaw rate bounded near people, :attr:`RobotProfile.near_yaw_rate`), so the bound
must hold for every direction e(beta + delta), |delta| <= dpsi. Three rows give a polygon inside
that set (exact at its corners):

    v . e(beta - dpsi) <= b,   v . e(beta + dpsi) <= b,   v . e(beta) <= b cos(dpsi)

v being u_0's translational velocity in the body frame. A person moving relative to the robot
also changes their bearing while it reacts and stops (one overtaking close beside it goes from
behind to ahead): :func:`bearing_sweep` gives the arc of bearings they take meanwhile (constant
velocity, the robot keeping or dropping its velocity), and the rows cover that arc widened by
dpsi (centre beta_c, half-width dpsi + sweep, capped at :data:`MAX_BRAKING_ROTATION`; the
monitor, :class:`BrakingMonitor`, is exact for any width, and takes the sweep from the
checked command's own speed and acceleration). All right-hand sides come from measured
quantities: no linearisation error on the step that is executed. A person already inside has
b = 0: the robot may stand still or move away, never approach. Standing still always satisfies
the rows, so they never make the QP infeasible.

The formulas are written once as casadi expressions over the K person slots
(:func:`braking_rows`, :func:`approach_excess`): the rows are outputs of the per-tick function of
:mod:`~safety_filter.prediction`, and :class:`BrakingMonitor` evaluates the monitor as its own
small function (compiled when possible, :mod:`~safety_filter.native`) for each command the
filter is about to send.
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..config import RobotProfile
from ..native import native
from ..stopping import CASADI, oblique_approach_speed, rotation_during_stop
from .base import FILLER, ConstraintPart, TickData, speeding_up, translational_speed

#: Half-width of the direction arc the braking rows can represent (their polygon needs it
#: below pi/2) [rad]. Wider arcs are left to the braking monitor (exact for any width).
MAX_BRAKING_ROTATION = 1.4

#: Columns of the (K, 8) person matrix the braking formulas read: margin [m] (the braking rows:
#: to the required distance, the engaged person's stop target included; the monitor: to the
#: safety requirement alone, so noise around a reached stop target never trips it), closing speed
#: [m/s], position relative to the robot (x, y) [m], velocity (x, y) [m/s], bearing in the body
#: frame [rad], considered (0/1); world frame.
BRAKING_COLUMNS = 8


def _wrap(angle):
    """Angle wrapped to (-pi, pi] (casadi)."""
    return ca.atan2(ca.sin(angle), ca.cos(angle))


def bearing_sweep(profile: RobotProfile, people, speed, accel, robot_velocity, yaw):
    """(K,) centre [rad, body frame] and half-width [rad] of the arc of bearings each person
    takes while the robot reacts and stops from ``speed`` [m/s] (casadi expressions).

    Over the reaction and stop time T = t1 + T_h-ramps + v'/a_b (:mod:`~safety_filter.stopping`,
    ``accel`` the acceleration at the start of the stop) the person moves with constant velocity
    h and the robot by at most its velocity ``robot_velocity`` (world, 2) times T: the arc spans
    the bearing now and those of q + h T - v T and q + h T (relative path straight for each end;
    the robot's heading change is counted separately). ``people``: (K, BRAKING_COLUMNS).
    """
    decel, jerk = profile.brake_deceleration, profile.brake_jerk
    ramp = ca.fmax(accel, 0.0)
    duration = profile.t1 + ramp / jerk + decel / jerk + (speed + ramp**2 / (2 * jerk)) / decel
    bearing = people[:, 6]
    ahead_x = people[:, 2] + people[:, 4] * duration
    ahead_y = people[:, 3] + people[:, 5] * duration
    behind_x = ahead_x - robot_velocity[0] * duration
    behind_y = ahead_y - robot_velocity[1] * duration
    turn_behind = _wrap(ca.atan2(behind_y, behind_x) - yaw - bearing)
    turn_ahead = _wrap(ca.atan2(ahead_y, ahead_x) - yaw - bearing)
    low = ca.fmin(ca.fmin(0.0, turn_behind), turn_ahead)
    high = ca.fmax(ca.fmax(0.0, turn_behind), turn_ahead)
    return bearing + (low + high) / 2, (high - low) / 2


def _bound(profile: RobotProfile, people, speed, accel):
    return oblique_approach_speed(
        people[:, 0],
        speed,
        decel=profile.brake_deceleration,
        jerk=profile.brake_jerk,
        reaction_time=profile.t1,
        accel=accel,
        closing=people[:, 1],
        arithmetic=CASADI,
    )


def braking_rows(
    profile: RobotProfile, people, speed_bound, accel, rotation, robot_velocity, yaw, n_cmd: int
):
    """The 3 K braking rows (casadi): coefficients (3K, n_cmd) of the commands (the direction
    cosines and sines in u_0's translational columns) and right-hand sides (3K,), row 3i + j for
    person i and direction j (beta_c - w, beta_c + w, beta_c with w the arc's half-width);
    inactive slots give filler rows. ``speed_bound`` V [m/s], ``accel`` the acceleration
    assumed at the start of a stop, ``rotation`` the heading change allowed while stopping
    [rad]."""
    centre, sweep = bearing_sweep(profile, people, speed_bound, accel, robot_velocity, yaw)
    half = ca.fmin(sweep + rotation, MAX_BRAKING_ROTATION)
    bound = _bound(profile, people, speed_bound, accel)
    active = people[:, 7] > 0.5
    angles = ca.horzcat(centre - half, centre + half, centre)  # (K, 3)
    rhs = ca.horzcat(bound, bound, bound * ca.cos(half))
    # (K, 3) -> (3K,) row-major: transpose, then casadi's column-major vec
    cosines = ca.vec(ca.if_else(ca.repmat(active, 1, 3), ca.cos(angles), 0.0).T)
    sines = ca.vec(ca.if_else(ca.repmat(active, 1, 3), ca.sin(angles), 0.0).T)
    right = ca.vec(ca.if_else(ca.repmat(active, 1, 3), rhs, FILLER).T)
    columns = [cosines, sines] if profile.nu == 3 else [cosines]
    coefficients = ca.horzcat(*columns, ca.SX(cosines.shape[0], n_cmd - len(columns)))
    return coefficients, right


def approach_excess(
    profile: RobotProfile, people, speed, accel, rotation, direction, robot_velocity, yaw
):
    """(K,) how much a command of translational ``speed`` [m/s] moving towards ``direction``
    [rad, body frame] exceeds each person's braking bound [m/s] (casadi; <= 0: safe), the
    approach component maximised exactly over the heading change ``rotation`` [rad] and the
    person's bearing sweep; inactive slots give -inf."""
    bound = _bound(profile, people, speed, accel)
    centre, sweep = bearing_sweep(profile, people, speed, accel, robot_velocity, yaw)
    gap = ca.fabs(_wrap(centre - direction)) - rotation - sweep
    approach = speed * ca.cos(ca.fmin(ca.fmax(gap, 0.0), math.pi)) - bound
    return ca.if_else(people[:, 7] > 0.5, approach, -ca.inf)


@lru_cache(maxsize=8)
def monitor_function(profile: RobotProfile, people: int) -> ca.Function:
    """casadi Function (people (K, BRAKING_COLUMNS), motion (speed, accel, rotation, direction),
    robot (vx, vy world, yaw)) -> excess (K,) of :func:`approach_excess`."""
    matrix = ca.SX.sym("people", people, BRAKING_COLUMNS)
    motion = ca.SX.sym("motion", 4)
    robot = ca.SX.sym("robot", 3)
    speed, accel, rotation, direction = ca.vertsplit(motion)
    excess = approach_excess(
        profile, matrix, speed, accel, rotation, direction, robot[:2], robot[2]
    )
    return ca.Function("braking_monitor", [matrix, motion, robot], [excess], {"cse": True})


class BrakingMonitor:
    """The independent check of a command about to be sent, through fixed numpy buffers.

    :meth:`load` takes a tick's people (once per tick); :meth:`excess` evaluates a command.
    """

    def __init__(self, profile: RobotProfile, people: int, native_mode: str = "auto") -> None:
        self.profile = profile
        self.function = native(monitor_function(profile, people), native_mode)
        self._people = np.zeros((BRAKING_COLUMNS, people))
        self._motion = np.zeros(4)
        self._robot = np.zeros(3)
        self._excess = np.zeros(people)
        buffer, self._eval = self.function.buffer()
        # ignores: casadi's stub requires set_arg/set_res's size, numpy declares no Buffer for 3.10
        for i, array in enumerate((self._people, self._motion, self._robot)):
            buffer.set_arg(i, memoryview(array))  # type: ignore[call-arg,arg-type]
        buffer.set_res(0, memoryview(self._excess))  # type: ignore[call-arg,arg-type]
        self._buffer = buffer

    def load(self, data: TickData) -> None:
        """Use ``data``'s margins, people and executed command for the next :meth:`excess`."""
        self._people[:] = data.braking_people
        self._robot[:2] = data.robot_velocity
        self._robot[2] = data.state[2]

    def excess(
        self,
        velocity: NDArray[np.float64],
        accel: NDArray[np.float64],
        measured: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """(K,) how much a command exceeds each person's braking bound [m/s] (<= 0: safe).

        ``velocity`` the command, ``accel`` its rate of change, ``measured`` the measured
        velocity, all (nu,): the bound uses the command's own speed and acceleration, the
        heading change its yaw rate allows while stopping, and the loaded margins.
        """
        profile = self.profile
        yaw = profile.nu - 1
        rate = max(abs(float(velocity[yaw])), abs(float(measured[yaw])))
        motion = self._motion
        motion[0] = translational_speed(velocity, profile)
        motion[1] = speeding_up(velocity, accel, profile)
        motion[2] = rotation_during_stop(
            rate,
            decel=profile.emergency_deceleration[yaw],
            jerk=profile.emergency_jerk[yaw],
            reaction_time=profile.t1,
        )
        if profile.nu == 3:
            motion[3] = math.atan2(velocity[1], velocity[0])
        else:
            motion[3] = 0.0 if velocity[0] >= 0 else math.pi
        self._eval()
        return self._excess.copy()


def braking_excess(
    data: TickData,
    velocity: NDArray[np.float64],
    accel: NDArray[np.float64],
    measured: NDArray[np.float64],
) -> NDArray[np.float64]:
    """:meth:`BrakingMonitor.excess` of one command for the tick ``data`` (a convenience for
    offline use: the filter keeps one monitor and loads each tick once)."""
    monitor = BrakingMonitor(data.profile, len(data.margin))
    monitor.load(data)
    return monitor.excess(velocity, accel, measured)


def braking_bound(data: TickData) -> NDArray[np.float64]:
    """(K,) largest approach speed b_i [m/s] allowed towards each person now (numpy, for the
    diagnostics)."""
    profile = data.profile
    return oblique_approach_speed(
        data.margin,
        data.speed_bound,
        decel=profile.brake_deceleration,
        jerk=profile.brake_jerk,
        reaction_time=profile.t1,
        accel=data.brake_accel,
        closing=data.closing,
    )


class Braking(ConstraintPart):
    """3 K rows on the translational columns of u_0 (row 3i + j: person i, direction j),
    evaluated by the per-tick casadi function (:func:`braking_rows`)."""

    name = "braking"
    hard = True

    def rows(self) -> int:
        return 3 * self.layout.people

    def _translational(self) -> list[int]:
        return [0] if self.layout.nu == 2 else [0, 1]

    def pattern(self) -> NDArray[np.bool_]:
        mask = np.zeros((self.rows(), self.layout.n), dtype=bool)
        mask[:, self._translational()] = True
        return mask

    def fill(self, data: TickData, G: NDArray[np.float64], h: NDArray[np.float64]) -> None:
        G[:, : self.layout.n_commands], h[:] = data.rows[self.name]
