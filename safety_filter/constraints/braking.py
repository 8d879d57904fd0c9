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
monitor, :func:`braking_excess`, is exact for any width). All right-hand sides come from measured
quantities: no linearisation error on the step that is executed. A person already inside has
b = 0: the robot may stand still or move away, never approach. Standing still always satisfies
the rows, so they never make the QP infeasible.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..stopping import oblique_approach_speed, rotation_during_stop
from .base import FILLER, ConstraintPart, TickData, speeding_up, translational_speed

#: Half-width of the direction arc the braking rows can represent (their polygon needs it
#: below pi/2) [rad]. Wider arcs are left to the braking monitor (exact for any width).
MAX_BRAKING_ROTATION = 1.4


def bearing_sweep(data: TickData, speed: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(K,) centre [rad, body frame] and half-width [rad] of the arc of bearings each person
    takes while the robot reacts and stops from ``speed`` [m/s].

    Over the reaction and stop time T = t1 + T_h-ramps + v'/a_b (:mod:`~safety_filter.stopping`)
    the person moves with constant velocity h and the robot by at most its velocity v times T:
    the arc spans the bearing now and those of q + h T - v T and q + h T (relative path
    straight for each end; the robot's heading change is dpsi, counted separately).
    """
    profile = data.profile
    decel, jerk = profile.brake_deceleration, profile.brake_jerk
    ramp = max(data.brake_accel, 0.0)
    duration = profile.t1 + ramp / jerk + decel / jerk + (speed + ramp**2 / (2 * jerk)) / decel
    # ends[1] = q + h T (relative to the robot now), ends[0] = ends[1] - v T
    ends = np.multiply(data.person_velocity, duration)[None].repeat(2, axis=0)  # (2, K, 2)
    ends += data.relative
    ends[0] -= data.robot_velocity * duration
    turn = np.arctan2(ends[:, :, 1], ends[:, :, 0])  # (2, K)
    turn -= float(data.state[2])
    turn -= data.bearing
    turn += math.pi
    turn %= 2 * math.pi
    turn -= math.pi
    low = np.minimum(np.minimum(0.0, turn[0]), turn[1])
    high = np.maximum(np.maximum(0.0, turn[0]), turn[1])
    centre = low + high
    centre /= 2
    centre += data.bearing
    high -= low
    high /= 2
    return centre, high


def braking_bound(data: TickData) -> NDArray[np.float64]:
    """(K,) largest approach speed b_i [m/s] allowed towards each person now."""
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
    """3 K rows on the translational columns of u_0 (row 3i + j: person i, direction j)."""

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
        centre, sweep = bearing_sweep(data, data.speed_bound)
        half = np.add(sweep, data.rotation, out=sweep)
        np.minimum(half, MAX_BRAKING_ROTATION, out=half)
        angles = np.empty((self.layout.people, 3))  # directions beta_c - w, beta_c + w, beta_c
        np.subtract(centre, half, out=angles[:, 0])
        np.add(centre, half, out=angles[:, 1])
        angles[:, 2] = centre
        inactive = ~data.active
        G[:] = 0.0
        columns = G.reshape(self.layout.people, 3, self.layout.n)
        np.cos(angles, out=columns[:, :, 0])
        if self.layout.nu == 3:
            np.sin(angles, out=columns[:, :, 1])
        columns[inactive] = 0.0
        bound = braking_bound(data)
        rhs = h.reshape(self.layout.people, 3)
        rhs[:, 0] = bound
        rhs[:, 1] = bound
        np.multiply(bound, np.cos(half), out=rhs[:, 2])
        rhs[inactive] = FILLER


def braking_excess(
    data: TickData,
    velocity: NDArray[np.float64],
    accel: NDArray[np.float64],
    measured: NDArray[np.float64],
) -> NDArray[np.float64]:
    """(K,) how much a command exceeds each person's braking bound [m/s] (<= 0: safe).

    The independent check of a command about to be sent (``velocity``, ``accel`` its rate of
    change, ``measured`` the measured velocity, all (nu,)): the bound uses the command's own
    speed and acceleration, the heading change its yaw rate allows while stopping, and the
    current margins; the approach component is maximised exactly over that heading change.
    Inactive slots give -inf.
    """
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
    bound = oblique_approach_speed(
        data.margin,
        speed,
        decel=profile.brake_deceleration,
        jerk=profile.brake_jerk,
        reaction_time=profile.t1,
        accel=speeding_up(velocity, accel, profile),
        closing=data.closing,
    )
    direction = (
        math.atan2(velocity[1], velocity[0])
        if profile.nu == 3
        else (0.0 if velocity[0] >= 0 else math.pi)
    )
    centre, sweep = bearing_sweep(data, speed)
    gap = np.subtract(centre, direction, out=centre)
    gap += math.pi
    gap %= 2 * math.pi
    gap -= math.pi
    np.abs(gap, out=gap)
    gap -= dpsi
    gap -= sweep
    np.maximum(gap, 0.0, out=gap)
    np.minimum(gap, math.pi, out=gap)
    approach = np.cos(gap, out=gap)
    approach *= speed
    approach -= bound
    approach[~data.active] = -np.inf
    return approach
