"""Hard braking rows on the command sent now: the robot can always stop before each person.

For person i at bearing beta_i (body frame) with margin s_i = distance - required distance, the
approach component of u_0 must not exceed the oblique braking bound b_i
(:func:`~safety_filter.stopping.oblique_approach_speed`, reaction time t1, emergency deceleration
and jerk, current acceleration, u_0's speed bound V). The heading may turn by up to dpsi while
the robot stops (yaw rate bounded near people, :attr:`RobotProfile.near_yaw_rate`), so the bound
must hold for every direction e(beta + delta), |delta| <= dpsi. Three rows give a polygon inside
that set (exact at its corners):

    v . e(beta - dpsi) <= b,   v . e(beta + dpsi) <= b,   v . e(beta) <= b cos(dpsi)

v being u_0's translational velocity in the body frame. All right-hand sides come from measured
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
        dpsi = data.rotation
        angles = data.bearing[:, None] + np.array([-dpsi, dpsi, 0.0])  # (K, 3)
        bound = braking_bound(data)
        rhs = bound[:, None] * np.array([1.0, 1.0, np.cos(dpsi)])
        active = data.active[:, None]
        G[:] = 0.0
        G[:, 0] = np.where(active, np.cos(angles), 0.0).reshape(-1)
        if self.layout.nu == 3:
            G[:, 1] = np.where(active, np.sin(angles), 0.0).reshape(-1)
        h[:] = np.where(active, rhs, FILLER).reshape(-1)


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
    )
    direction = (
        math.atan2(velocity[1], velocity[0])
        if profile.nu == 3
        else (0.0 if velocity[0] >= 0 else math.pi)
    )
    gap = np.abs((data.bearing - direction + math.pi) % (2 * math.pi) - math.pi)
    approach = speed * np.cos(np.minimum(np.maximum(gap - dpsi, 0.0), math.pi))
    return np.where(data.active, approach - bound, -np.inf)
