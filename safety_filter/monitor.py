"""The braking monitor: an independent check of each command the filter is about to send.

For every considered person it evaluates :func:`~.constraints.braking.approach_excess`, the
exact excess of the command's approach over the braking bound from the current margin to the
person's safety requirement (for the engaged person not the stop target, which only the plan
uses: noise around a reached target never trips it). It runs as its own small casadi function
(compiled when possible, :mod:`.native`) through fixed numpy buffers.
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .config import RobotProfile
from .constraints.base import speeding_up, translational_speed
from .constraints.braking import BrakingColumn, approach_excess
from .constraints.limits import MotionLimits
from .native import native
from .stopping import rotation_during_stop


@lru_cache(maxsize=8)
def monitor_function(profile: RobotProfile, people: int) -> ca.Function:
    """casadi Function (people (K, len(BrakingColumn)), motion (speed, accel, rotation,
    direction), robot (vx, vy world, yaw)) -> excess (K,) of :func:`approach_excess`."""
    matrix = ca.SX.sym("people", people, len(BrakingColumn))
    motion = ca.SX.sym("motion", 4)
    robot = ca.SX.sym("robot", 3)
    speed, accel, rotation, direction = ca.vertsplit(motion)
    excess = approach_excess(
        profile, matrix, speed, accel, rotation, direction, robot[:2], robot[2]
    )
    return ca.Function("braking_monitor", [matrix, motion, robot], [excess], {"cse": True})


class BrakingMonitor:
    """:meth:`load` takes a tick's people (once per tick); :meth:`excess` checks a command."""

    def __init__(self, profile: RobotProfile, people: int, native_mode: str = "auto") -> None:
        self.profile = profile
        self.function = native(monitor_function(profile, people), native_mode)
        self._people = np.zeros((len(BrakingColumn), people))  # casadi's (K, C), column-major
        self._motion = np.zeros(4)
        self._robot = np.zeros(3)
        self._excess = np.zeros(people)
        buffer, self._eval = self.function.buffer()
        # ignores: casadi's stub requires set_arg/set_res's size, numpy declares no Buffer for 3.10
        for i, array in enumerate((self._people, self._motion, self._robot)):
            buffer.set_arg(i, memoryview(array))  # type: ignore[call-arg,arg-type]
        buffer.set_res(0, memoryview(self._excess))  # type: ignore[call-arg,arg-type]
        self._buffer = buffer
        # the same memory as flat double views: an element written or read without numpy
        # (ignores: numpy declares no Buffer for 3.10)
        self._motion_view: memoryview[float] = memoryview(self._motion)  # type: ignore[arg-type]
        self._robot_view: memoryview[float] = memoryview(self._robot)  # type: ignore[arg-type]
        self._excess_view: memoryview[float] = memoryview(self._excess)  # type: ignore[arg-type]
        # the yaw axis and its emergency limits, read by every check
        self._yaw = yaw = profile.nu - 1
        self._yaw_decel = profile.emergency_deceleration[yaw]
        self._yaw_jerk = profile.emergency_jerk[yaw]

    def load(self, people: NDArray[np.float64], motion: MotionLimits, yaw: float) -> None:
        """Use ``people`` (len(BrakingColumn), K) (the model's ``monitored`` matrix), the
        executed command's world velocity and the heading ``yaw`` [rad] for :meth:`excess`."""
        self._people[:] = people
        robot = self._robot_view
        robot[0], robot[1] = motion.robot_velocity
        robot[2] = yaw

    def excess(
        self,
        velocity: NDArray[np.float64],
        accel: NDArray[np.float64],
        measured: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """(K,) how much a command exceeds each person's braking bound [m/s] (<= 0: safe).

        ``velocity`` the command, ``accel`` its rate of change, ``measured`` the measured
        velocity, all (nu,) (arrays or lists of floats): the bound uses the command's own speed
        and acceleration, the heading change its yaw rate allows while stopping, and the loaded
        margins.
        """
        self._evaluate(velocity, accel, measured)
        return self._excess.copy()

    def passes(self, velocity, accel, measured, tolerance: float) -> bool:
        """Every person's :meth:`excess` is at most ``tolerance`` [m/s] (a NaN fails)."""
        self._evaluate(velocity, accel, measured)
        values = self._excess_view.tolist()
        # Python's max may drop a NaN, the sum keeps it (as np.max: a sum turned NaN without a
        # NaN term has passed +inf, so some term exceeds the tolerance and the max fails)
        total = sum(values)
        return max(values) <= tolerance and total == total

    def _evaluate(self, velocity, accel, measured) -> None:
        """The excess of ``velocity``, ``accel`` into the result buffer (see :meth:`excess`)."""
        profile, yaw = self.profile, self._yaw
        rate = max(abs(float(velocity[yaw])), abs(float(measured[yaw])))
        motion = self._motion_view
        motion[0] = translational_speed(velocity, profile)
        motion[1] = speeding_up(velocity, accel, profile)
        motion[2] = rotation_during_stop(
            rate, decel=self._yaw_decel, jerk=self._yaw_jerk, reaction_time=profile.t1
        )
        if profile.nu == 3:
            motion[3] = math.atan2(velocity[1], velocity[0])
        else:
            motion[3] = 0.0 if velocity[0] >= 0 else math.pi
        self._eval()


__all__ = ["BrakingMonitor", "monitor_function"]
