"""Robot limits: velocity bounds, acceleration between plan steps, and u_0's bounds near people.

- :func:`motion_limits`: what the tick assumes of the command sent now near people: its speed
  bound V (the oblique braking bound assumes |v_0| <= V), its yaw-rate bound (the braking rows
  assume the heading change it allows while stopping), the acceleration at the start of a stop.
- Bounds (lb <= x <= ub): every u_k within the profile's velocity range; slacks >= 0. Near people
  u_0's yaw rate is bounded by ``yaw_bound`` and its translational speed by ``speed_bound``: a
  box for the unicycle, an inscribed octagon (:class:`SpeedBound` rows) for the holonomic robot.
- :class:`Acceleration` rows: |u_b - u_{b-1}| <= a_max dt (L_{b-1} + L_b) / 2 per axis between
  successive command blocks (L: block lengths in steps; the plan is drivable). u_0 itself is not
  rate-limited here: the ruckig smoothing shapes it, and the braking rows use the executed
  command's acceleration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..config import RobotProfile
from ..stopping import rotation_during_stop
from .base import (
    FILLER,
    ConstraintPart,
    Layout,
    TickTerms,
    speeding_up,
    translational_speed,
    world_velocity,
)
from .braking import MAX_BRAKING_ROTATION

OCTAGON = 8


@dataclass(frozen=True)
class MotionLimits:
    """What the tick assumes of the command sent now.

    Attributes:
        speed_bound: V, the largest translational speed u_0 may have [m/s].
        yaw_bound: the largest |yaw rate| u_0 may have [rad/s].
        rotation: heading change the braking rows allow for while stopping [rad].
        brake_accel: acceleration towards the people assumed at the start of a stop [m/s^2].
        robot_velocity: (2,) world-frame translational velocity of the executed command [m/s].
    """

    speed_bound: float
    yaw_bound: float
    rotation: float
    brake_accel: float
    robot_velocity: tuple[float, float]


def motion_limits(
    profile: RobotProfile,
    yaw: float,
    command: NDArray[np.float64],
    accel: NDArray[np.float64],
    measured: NDArray[np.float64],
    nominal: NDArray[np.float64],
) -> MotionLimits:
    """The tick's :class:`MotionLimits` from the executed command and its rate of change, the
    measured and the nominal velocity (nu,) and the heading ``yaw`` [rad]: V is the faster
    of the nominal and the robot's present speed (never above the profile's), the yaw bound
    the faster of ``near_yaw_rate`` and the present yaw rate."""
    # the same numbers as floats: no numpy scalar for each element read
    executed, rate, robot = command.tolist(), accel.tolist(), measured.tolist()
    speed_now = max(translational_speed(executed, profile), translational_speed(robot, profile))
    yaw_axis = profile.nu - 1
    yaw_bound = max(profile.near_yaw_rate, abs(executed[yaw_axis]), abs(robot[yaw_axis]))
    rotation = rotation_during_stop(
        yaw_bound,
        decel=profile.emergency_deceleration[yaw_axis],
        jerk=profile.emergency_jerk[yaw_axis],
        reaction_time=profile.t1,
    )
    return MotionLimits(
        speed_bound=min(profile.max_speed, max(translational_speed(nominal, profile), speed_now)),
        yaw_bound=yaw_bound,
        rotation=min(rotation, MAX_BRAKING_ROTATION),
        brake_accel=speeding_up(executed, rate, profile),
        robot_velocity=world_velocity(executed, yaw, profile),
    )


def static_bounds(layout: Layout, profile) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The tick-independent bounds (n,): velocity range for every block, slacks in [0, FILLER]."""
    n_cmd = layout.n_commands
    lb, ub = np.empty(layout.n), np.empty(layout.n)
    lb[:n_cmd] = np.tile(profile.min_velocity, layout.n_blocks)
    ub[:n_cmd] = np.tile(profile.max_velocity, layout.n_blocks)
    lb[n_cmd:] = 0.0
    ub[n_cmd:] = FILLER
    return lb, ub


def fill_bounds(
    layout: Layout,
    motion: MotionLimits | None,
    lb: NDArray[np.float64],
    ub: NDArray[np.float64],
    command_box: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> None:
    """Narrow the variable bounds ``lb``, ``ub`` (n,) (holding :func:`static_bounds`, or those
    already narrowed by a box) to this tick's: ``command_box`` per-axis (low, high) (nu,) for
    every block command, e.g. the nominal's direction (None: none); ``motion`` u_0's bounds
    near people (None: none)."""
    if command_box is not None:
        n_cmd, blocks = layout.n_commands, layout.n_blocks
        np.maximum(lb[:n_cmd], np.tile(command_box[0], blocks), out=lb[:n_cmd])
        np.minimum(ub[:n_cmd], np.tile(command_box[1], blocks), out=ub[:n_cmd])
    if motion is None:
        return
    yaw = layout.nu - 1
    lb[yaw] = max(lb[yaw], -motion.yaw_bound)
    ub[yaw] = min(ub[yaw], motion.yaw_bound)
    if layout.nu == 2:
        lb[0] = max(lb[0], -motion.speed_bound)
        ub[0] = min(ub[0], motion.speed_bound)


class Acceleration(ConstraintPart):
    """2 nu (B-1) rows: +-(u_b - u_{b-1}) <= a_max dt (L_{b-1} + L_b) / 2 (constant)."""

    name = "acceleration"
    hard = True

    def tick_rows(self, tick: TickTerms) -> tuple[ca.SX, ca.SX]:
        lay = self.layout
        steps, nu = lay.n_blocks - 1, lay.nu
        diff: NDArray[np.float64] = np.zeros((steps, nu, lay.n))
        for k in range(steps):
            diff[k, :, lay.command(k + 1)] = np.eye(nu)
            diff[k, :, lay.command(k)] -= np.eye(nu)
        lengths = np.asarray(lay.blocks, dtype=float)
        gaps = (lengths[:-1] + lengths[1:]) / 2 * self.dt  # (B-1,) [s]
        step = gaps[:, None] * np.asarray(self.profile.max_acceleration)[None, :]
        G = np.concatenate([diff.reshape(steps * nu, lay.n), -diff.reshape(steps * nu, lay.n)])
        return ca.SX(ca.sparsify(ca.DM(G))), ca.SX(ca.DM(np.tile(step.reshape(-1), 2)))


class SpeedBound(ConstraintPart):
    """Holonomic only: u_0's translational speed inside an octagon inscribed in radius V."""

    name = "speed_bound"
    hard = True

    def tick_rows(self, tick: TickTerms) -> tuple[ca.SX, ca.SX]:
        if self.layout.nu != 3:
            return ca.SX(0, self.layout.n), ca.SX(0, 1)
        angles = 2 * math.pi * np.arange(OCTAGON) / OCTAGON
        G = np.zeros((OCTAGON, self.layout.n))
        G[:, 0], G[:, 1] = np.cos(angles), np.sin(angles)
        h = tick.speed_bound * math.cos(math.pi / OCTAGON) * ca.SX.ones(OCTAGON)
        return ca.SX(ca.sparsify(ca.DM(G))), h
