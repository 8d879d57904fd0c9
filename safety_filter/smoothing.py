"""Jerk-limited shaping of every output command (ruckig's velocity interface).

:class:`CommandSmoother` keeps the commanded velocity and acceleration per axis. Each tick it
proposes the next command one control period ahead, towards a target velocity, within the
profile's acceleration and jerk limits (normal) or towards zero at the emergency limits (the
emergency stop); the filter commits the proposal it sends. The emergency stop brakes the
translational axes phase-synchronised (a straight-line stop, the path the braking bound assumes)
and the yaw axis independently (as fast as it can, which bounds the heading change).

Every step stays inside a per-axis velocity box (:func:`direction_box`): the profile's velocity
range, and no crossing of zero to a side neither the target nor the command is on. Before
ruckig plans, the executed acceleration is cut to what the step's jerk limit can bring to zero
inside the box (``|a| <= sqrt(2 j gap)``) and to the step's acceleration limit. So an emergency
stop only slows down on every axis (it never speeds up and never reverses through zero), the
way out of an emergency stop is planned at the normal limits, and no command ever leaves the
profile's velocity range. A cut acceleration is a jerk step at that one tick (velocity and
acceleration limits take precedence over the jerk limit).

If ruckig fails or raises, the step is plain clipped arithmetic (an acceleration-limited move
towards the target, inside the box), so shaping itself can never raise.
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
        ok: ruckig planned it (False: the clipped acceleration-limited step was used instead).
        strong: planned at the emergency limits (the emergency stop).
        cut: the executed acceleration was cut to keep the step inside its velocity box (a jerk
            step: no reversal through zero, no overshoot of the velocity range).
    """

    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    ok: bool = True
    strong: bool = False
    cut: bool = False


def _clip(value: NDArray[np.float64], low, high) -> NDArray[np.float64]:
    """``np.clip`` for low <= high, without its overhead on these tiny per-axis arrays."""
    return np.minimum(np.maximum(value, low), high)


def direction_box(
    velocity: NDArray[np.float64],
    target: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    *,
    stop: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-axis velocity box (low, high) for a step from ``velocity`` towards ``target``.

    Within the velocity range [lower, upper], and never through zero to a side that neither
    the target nor the current velocity is on (no reversal nobody asked for). A ``stop`` only
    slows down: [min(v, 0), max(v, 0)].
    """
    if stop:
        return np.minimum(velocity, 0.0), np.maximum(velocity, 0.0)
    low = np.where((target < 0.0) | (velocity < 0.0), lower, 0.0)
    high = np.where((target > 0.0) | (velocity > 0.0), upper, 0.0)
    return low, high


def feasible_acceleration(
    velocity: NDArray[np.float64],
    acceleration: NDArray[np.float64],
    low: NDArray[np.float64],
    high: NDArray[np.float64],
    accel_limit: NDArray[np.float64],
    jerk_limit: NDArray[np.float64],
) -> NDArray[np.float64]:
    """``acceleration`` cut so that the jerk limit can bring it to zero before the velocity
    leaves [low, high] (a^2 / (2 j) <= gap in the direction of a), within +-accel_limit."""
    up = np.sqrt(2.0 * jerk_limit * np.maximum(high - velocity, 0.0))
    down = np.sqrt(2.0 * jerk_limit * np.maximum(velocity - low, 0.0))
    return _clip(acceleration, -np.minimum(down, accel_limit), np.minimum(up, accel_limit))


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
        self._out = OutputParameter(nu)
        self._limits = {
            False: (np.asarray(profile.max_acceleration, float), np.asarray(profile.max_jerk)),
            True: (
                np.asarray(profile.emergency_deceleration, float),
                np.asarray(profile.emergency_jerk, float),
            ),
        }
        self.lower = np.asarray(profile.min_velocity, dtype=float)
        self.upper = np.asarray(profile.max_velocity, dtype=float)
        self.velocity = np.zeros(nu)
        self.acceleration = np.zeros(nu)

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

    def reset(self, velocity: NDArray[np.float64] | None = None) -> float:
        """Start from ``velocity`` (default rest) with zero acceleration, clipped to the
        profile's velocity range; returns how far it lay beyond the range (largest axis, 0
        when inside) [m/s or rad/s]."""
        self.acceleration = np.zeros(self.profile.nu)
        if velocity is None:
            self.velocity = np.zeros(self.profile.nu)
            return 0.0
        velocity = np.asarray(velocity, dtype=float)
        self.velocity = np.clip(velocity, self.lower, self.upper)
        return float(np.abs(velocity - self.velocity).max())

    def propose(self, target: NDArray[np.float64]) -> Proposal:
        """The next command towards ``target`` (nu,) within the normal limits."""
        target = _clip(np.asarray(target, dtype=float), self.lower, self.upper)
        return self._step(target, emergency=False)

    def propose_stop(self) -> Proposal:
        """The next command of the jerk-limited emergency stop (towards zero)."""
        return self._step(np.zeros(self.profile.nu), emergency=True)

    def commit(self, proposal: Proposal) -> None:
        """Make ``proposal`` the executed command."""
        self.velocity = proposal.velocity.copy()
        self.acceleration = proposal.acceleration.copy()

    def _step(self, target: NDArray[np.float64], *, emergency: bool) -> Proposal:
        accel_limit, jerk_limit = self._limits[emergency]
        low, high = direction_box(self.velocity, target, self.lower, self.upper, stop=emergency)
        limited = _clip(self.acceleration, -accel_limit, accel_limit)
        start = feasible_acceleration(self.velocity, limited, low, high, accel_limit, jerk_limit)
        inp = self._emergency if emergency else self._normal
        inp.current_velocity = self.velocity.tolist()
        inp.current_acceleration = start.tolist()
        inp.target_velocity = target.tolist()
        try:
            ok = self._otg.update(inp, self._out) in (Result.Working, Result.Finished)
        except (ValueError, RuntimeError):  # ruckig refused the input (it should not)
            ok = False
        if ok:
            velocity = np.array(self._out.new_velocity)
            acceleration = np.array(self._out.new_acceleration)
            ok = bool(np.isfinite(velocity).all() and np.isfinite(acceleration).all())
        if not ok:  # the last line: an acceleration-limited step, plain arithmetic
            move = np.clip(target - self.velocity, -accel_limit * self.dt, accel_limit * self.dt)
            velocity, acceleration = self.velocity + move, move / self.dt
        inside = _clip(velocity, low, high)
        cut = bool((start != limited).any() or (inside != velocity).any())
        acceleration = np.where(inside == velocity, acceleration, 0.0)
        return Proposal(inside, acceleration, ok, strong=emergency, cut=cut)


__all__ = ["CommandSmoother", "Proposal", "direction_box", "feasible_acceleration"]
