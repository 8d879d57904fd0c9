"""Jerk-limited shaping of every output command (ruckig's velocity interface).

:class:`CommandSmoother` keeps the commanded velocity and acceleration per axis. Each tick it
proposes the next command one control period ahead, towards a target velocity, within the
profile's acceleration and jerk limits (``normal``) or towards zero at the emergency limits
(``emergency``); the filter commits the proposal it sends. The emergency stop brakes the
translational axes phase-synchronised (a straight-line stop, the path the braking bound assumes)
and the yaw axis independently (as fast as it can, which bounds the heading change).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from ruckig import (
    ControlInterface,
    InputParameter,
    OutputParameter,
    Result,
    Ruckig,
    Synchronization,
)

from .config import RobotProfile


@dataclass(frozen=True)
class Proposal:
    """A smoothed command one period ahead.

    Attributes:
        velocity: (nu,) command [m/s, rad/s]. acceleration: (nu,) [m/s^2, rad/s^2].
        ok: ruckig planned it (False: an acceleration-limited step was used instead).
        strong: planned at the emergency limits (the emergency stop, or the way out of it).
    """

    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    ok: bool = True
    strong: bool = False


class CommandSmoother:
    """ruckig velocity-interface smoothing for one robot profile and control period ``dt`` [s]."""

    def __init__(self, profile: RobotProfile, dt: float) -> None:
        self.profile = profile
        self.dt = dt
        nu = profile.nu
        self._otg = Ruckig(nu, dt)
        self._normal = self._input(profile.max_acceleration, profile.max_jerk, emergency=False)
        self._emergency = self._input(
            profile.emergency_deceleration, profile.emergency_jerk, emergency=True
        )
        self._recover = self._input(
            profile.emergency_deceleration, profile.emergency_jerk, emergency=False
        )
        self._out = OutputParameter(nu)
        self._normal_accel = np.asarray(profile.max_acceleration, dtype=float)
        self._normal_jerk = np.asarray(profile.max_jerk, dtype=float)
        self.velocity = np.zeros(nu)
        self.acceleration = np.zeros(nu)
        self._after_stop = False

    def _input(self, accel, jerk, *, emergency: bool) -> InputParameter:
        nu = self.profile.nu
        inp = InputParameter(nu)
        inp.control_interface = ControlInterface.Velocity
        inp.current_position = [0.0] * nu
        inp.max_acceleration = list(accel)
        inp.max_jerk = list(jerk)
        inp.target_acceleration = [0.0] * nu
        if emergency:
            trans = len(self.profile.translational_axes)
            inp.per_dof_synchronization = [Synchronization.Phase] * trans + [Synchronization.No]
        else:
            inp.synchronization = Synchronization.No
        return inp

    def reset(self, velocity: NDArray[np.float64] | None = None) -> None:
        """Start from ``velocity`` (default rest) with zero acceleration."""
        self.velocity = np.zeros(self.profile.nu) if velocity is None else np.array(velocity, float)
        self.acceleration = np.zeros(self.profile.nu)
        self._after_stop = False

    def propose(self, target: NDArray[np.float64]) -> Proposal:
        """The next command towards ``target`` (nu,) within the normal limits.

        Right after an emergency stop the acceleration may exceed the normal limit, or be too
        large for the normal jerk to bring it to zero before the target velocity is crossed
        (a^2 / (2 j) beyond the remaining gap); until it is not, the step keeps the emergency
        limits instead of cutting the acceleration (a jerk spike) or overshooting the target.
        """
        target = np.asarray(target, float)
        if self._after_stop:
            a = self.acceleration
            gap = (target - self.velocity) * np.sign(a)
            late = (a != 0.0) & (gap >= 0.0) & (a * a / (2 * self._normal_jerk) > gap - 1e-9)
            if np.any(late | (np.abs(a) > self._normal_accel + 1e-9)):
                step = self._step(self._recover, target, self.profile.emergency_deceleration)
                return Proposal(step.velocity, step.acceleration, step.ok, strong=True)
        return self._step(self._normal, target, self.profile.max_acceleration)

    def propose_stop(self) -> Proposal:
        """The next command of the jerk-limited emergency stop (towards zero)."""
        step = self._step(
            self._emergency, np.zeros(self.profile.nu), self.profile.emergency_deceleration
        )
        return Proposal(step.velocity, step.acceleration, step.ok, strong=True)

    def commit(self, proposal: Proposal) -> None:
        """Make ``proposal`` the executed command."""
        self.velocity = proposal.velocity.copy()
        self.acceleration = proposal.acceleration.copy()
        self._after_stop = proposal.strong

    def _step(self, inp: InputParameter, target: NDArray[np.float64], accel_limit) -> Proposal:
        inp.current_velocity = self.velocity.tolist()
        inp.current_acceleration = [
            min(max(a, -bound), bound)
            for a, bound in zip(self.acceleration.tolist(), accel_limit, strict=True)
        ]
        inp.target_velocity = target.tolist()
        result = self._otg.update(inp, self._out)
        if result in (Result.Working, Result.Finished):
            return Proposal(np.array(self._out.new_velocity), np.array(self._out.new_acceleration))
        # ruckig refused the input (it should not): take an acceleration-limited step instead.
        limit = np.asarray(accel_limit)
        step = np.clip(target - self.velocity, -limit * self.dt, limit * self.dt)
        return Proposal(self.velocity + step, step / self.dt, ok=False)


__all__ = ["CommandSmoother", "Proposal"]
