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

Cost: a step runs on plain Python floats (ruckig's lists in and out, no numpy on the 2-3 axes)
whenever its inputs are ordinary, about 5-8 us of which ruckig's own call is 1-1.5 us
(python -m benchmarks.hot_path); the array arithmetic, the same bit for bit, takes the rest. The
proposal's velocity and acceleration are (nu,) float64 arrays either way.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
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


#: Largest |value| of the executed command, its acceleration and the target [m/s, m/s^2, ...]
#: for which a step runs on plain floats (:meth:`CommandSmoother._float_step`); beyond it (or
#: for NaN, inf, another shape or type) the step runs on arrays, the reference arithmetic.
_ORDINARY = 1e6

_PLANNED = (Result.Working, Result.Finished)
_new = object.__new__
_FLOAT64 = np.dtype(np.float64)


class CommandSmoother:
    """ruckig velocity-interface smoothing for one robot profile and control period ``dt`` [s].

    The executed command is :attr:`velocity` and :attr:`acceleration`, (nu,) arrays replaced
    (never written into) by :meth:`reset` and :meth:`commit`.

    Each step runs on plain Python floats when its inputs are ordinary (finite floats within
    ``_ORDINARY``: every command the filter shapes), else on numpy arrays (:func:`direction_box`,
    :func:`feasible_acceleration`). Both give the same result bit for bit: the float arithmetic
    is the array arithmetic operation by operation (same order, same ties:
    ``np.maximum(a, b)`` is ``a if a > b else b``), and ruckig gets the same lists
    (tests/test_smoothing_replay.py replays recorded closed loops and random sequences through
    both).
    """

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
        # The same numbers as Python floats, per axis, for the float step.
        self._nu = nu
        self._zero_target = [0.0] * nu
        self._axes = range(nu)
        self._lower_f = self.lower.tolist()
        self._upper_f = self.upper.tolist()
        self._limits_f = {
            emergency: (
                [float(x) for x in accel],
                [float(x) for x in jerk],
                [float(x) * dt for x in accel],
            )
            for emergency, (accel, jerk) in self._limits.items()
        }
        # Absurd limits (beyond _ORDINARY) could overflow where arrays would warn: arrays only.
        numbers = [*profile.max_velocity, *profile.min_velocity, *profile.max_acceleration]
        numbers += [*profile.max_jerk, *profile.emergency_deceleration, *profile.emergency_jerk]
        self._floats = all(abs(float(x)) <= _ORDINARY for x in numbers)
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
        inp.target_velocity = [0.0] * nu  # the emergency stop's, set once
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
        self.velocity = _clip(velocity, self.lower, self.upper)
        return float(np.abs(velocity - self.velocity).max())

    def propose(self, target: NDArray[np.float64] | Sequence[float]) -> Proposal:
        """The next command towards ``target`` (nu,: an array, or a list or tuple of floats)
        within the normal limits."""
        proposal = self._float_step(target, False)
        if proposal is not None:
            return proposal
        target = _clip(np.asarray(target, dtype=float), self.lower, self.upper)
        return self._step(target, emergency=False)

    def propose_stop(self) -> Proposal:
        """The next command of the jerk-limited emergency stop (towards zero)."""
        proposal = self._float_step(None, True)
        if proposal is not None:
            return proposal
        return self._step(np.zeros(self.profile.nu), emergency=True)

    def commit(self, proposal: Proposal) -> None:
        """Make ``proposal`` the executed command."""
        self.velocity = proposal.velocity.copy()
        self.acceleration = proposal.acceleration.copy()

    def _float_step(self, target: object, emergency: bool) -> Proposal | None:
        """:meth:`propose` (``target``) or :meth:`propose_stop` (``emergency``, no target) on
        Python floats; None, before anything happened, when an input is not ordinary (the
        executed command, its acceleration or the target not a (nu,) float64 array within
        ``_ORDINARY``; the target may also be a list or tuple of floats): then the arrays
        take the step. Each line is the array arithmetic of :meth:`_step` on one axis."""
        velocity, current = self.velocity, self.acceleration
        if not (
            self._floats
            and type(velocity) is np.ndarray
            and type(current) is np.ndarray
            and velocity.dtype is _FLOAT64
            and current.dtype is _FLOAT64
        ):
            return None
        v_all, a_all = velocity.tolist(), current.tolist()
        nu = self._nu
        if emergency:
            t_all = self._zero_target
        elif type(target) is np.ndarray and target.dtype is _FLOAT64:
            t_all = target.tolist()
        elif type(target) is list or type(target) is tuple:
            t_all = list(target)
        else:
            return None
        if len(v_all) != nu or len(a_all) != nu or len(t_all) != nu:
            return None
        accel_limit, jerk_limit, step_limit = self._limits_f[emergency]
        lower, upper = self._lower_f, self._upper_f
        size = 0.0  # sum of |inputs|: not finite, or beyond _ORDINARY, when one is
        lows: list[float] = []
        highs: list[float] = []
        start: list[float] = []
        cut = False
        for i in self._axes:
            v, a, t = v_all[i], a_all[i], t_all[i]
            if type(v) is not float or type(a) is not float or type(t) is not float:
                return None
            size += abs(v) + abs(a) + abs(t)
            limit = accel_limit[i]
            if emergency:  # direction_box(stop=True)
                low = v if v < 0.0 else 0.0  # np.minimum(v, 0.0): ties give the second
                high = v if v > 0.0 else 0.0  # np.maximum(v, 0.0)
            else:  # np.minimum(np.maximum(t, lower), upper), then direction_box
                bound = lower[i]
                t = t if t > bound else bound
                bound = upper[i]
                t = t if t < bound else bound
                t_all[i] = t
                low = lower[i] if (t < 0.0 or v < 0.0) else 0.0
                high = upper[i] if (t > 0.0 or v > 0.0) else 0.0
            lows.append(low)
            highs.append(high)
            # _clip(a, -limit, limit), then feasible_acceleration
            a = a if a > -limit else -limit
            limited = a if a < limit else limit
            gap = high - v
            up = math.sqrt(2.0 * jerk_limit[i] * (gap if gap > 0.0 else 0.0))
            gap = v - low
            down = math.sqrt(2.0 * jerk_limit[i] * (gap if gap > 0.0 else 0.0))
            bound = -(down if down < limit else limit)
            a = limited if limited > bound else bound
            bound = up if up < limit else limit
            a = a if a < bound else bound
            if a != limited:
                cut = True
            start.append(a)
        if not size <= _ORDINARY:
            return None
        inp = self._emergency if emergency else self._normal
        inp.current_velocity = v_all
        inp.current_acceleration = start
        if not emergency:  # the emergency input's target is zero, set once
            inp.target_velocity = t_all
        out = self._out
        try:
            ok = self._otg.update(inp, out) in _PLANNED
        except (ValueError, RuntimeError):  # ruckig refused the input (it should not)
            ok = False
        if ok:
            new_velocity, new_acceleration = out.new_velocity, out.new_acceleration
            isfinite = math.isfinite
            for i in self._axes:
                if not (isfinite(new_velocity[i]) and isfinite(new_acceleration[i])):
                    ok = False
        if not ok:  # the last line: an acceleration-limited step, plain arithmetic
            new_velocity, new_acceleration = [], []
            dt = self.dt
            for i in self._axes:
                move = t_all[i] - v_all[i]  # _clip(move, -step, step): step > 0, no zero tie
                step = step_limit[i]
                move = -step if move < -step else (step if move > step else move)
                new_velocity.append(v_all[i] + move)
                new_acceleration.append(move / dt)
        # _clip(velocity, low, high); the acceleration 0 where that changed the velocity
        for i in self._axes:
            v = new_velocity[i]
            w = lows[i]
            w = v if v > w else w
            bound = highs[i]
            w = w if w < bound else bound
            if w != v:
                new_velocity[i] = w
                new_acceleration[i] = 0.0
                cut = True
        proposal = _new(Proposal)
        fields = proposal.__dict__  # the frozen dataclass's fields, without its slow __init__
        fields["velocity"] = np.array(new_velocity)
        fields["acceleration"] = np.array(new_acceleration)
        fields["ok"] = ok
        fields["strong"] = emergency
        fields["cut"] = cut
        return proposal

    def _step(self, target: NDArray[np.float64], *, emergency: bool) -> Proposal:
        """One step on arrays (the reference; used when an input is not ordinary)."""
        accel_limit, jerk_limit = self._limits[emergency]
        low, high = direction_box(self.velocity, target, self.lower, self.upper, stop=emergency)
        limited = _clip(self.acceleration, -accel_limit, accel_limit)
        start = feasible_acceleration(self.velocity, limited, low, high, accel_limit, jerk_limit)
        inp = self._emergency if emergency else self._normal
        inp.current_velocity = self.velocity.tolist()
        inp.current_acceleration = start.tolist()
        inp.target_velocity = target.tolist()
        try:
            ok = self._otg.update(inp, self._out) in _PLANNED
        except (ValueError, RuntimeError):  # ruckig refused the input (it should not)
            ok = False
        if ok:
            velocity = np.array(self._out.new_velocity)
            acceleration = np.array(self._out.new_acceleration)
            ok = bool(np.isfinite(velocity).all() and np.isfinite(acceleration).all())
        if not ok:  # the last line: an acceleration-limited step, plain arithmetic
            move = _clip(target - self.velocity, -accel_limit * self.dt, accel_limit * self.dt)
            velocity, acceleration = self.velocity + move, move / self.dt
        inside = _clip(velocity, low, high)
        cut = bool((start != limited).any() or (inside != velocity).any())
        acceleration = np.where(inside == velocity, acceleration, 0.0)
        return Proposal(inside, acceleration, ok, strong=emergency, cut=cut)


__all__ = ["CommandSmoother", "Proposal", "direction_box", "feasible_acceleration"]
