"""The simulated robot base: follows the velocity command within its limits.

A unicycle (Scout Mini) moves along its heading only (body vy = 0); a holonomic base (Go1) moves
in any body direction and turns independently. Each tick the actual body velocity moves towards
the command by at most ``accel * dt`` when speeding up and ``decel * dt`` when slowing down (per
axis, yaw rate included), is clipped to the velocity range, and the pose is integrated
with the average of the old and new velocity over the tick, at the mid-tick heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..exceptions import ConfigError
from ..types import Command, RobotState

KINEMATICS: tuple[str, ...] = ("unicycle", "holonomic")


@dataclass(frozen=True)
class BaseLimits:
    """What the simulated base can do, per body axis (vx [m/s], vy [m/s], wz [rad/s]).

    Attributes:
        kinematics: "unicycle" (vy is always 0) or "holonomic".
        max_velocity: largest velocity per axis. min_velocity: smallest (negative: reverse).
        accel: speeding-up limit per axis [m/s^2, m/s^2, rad/s^2].
        decel: slowing-down limit per axis [m/s^2, m/s^2, rad/s^2].
    """

    kinematics: str
    max_velocity: tuple[float, float, float]
    min_velocity: tuple[float, float, float]
    accel: tuple[float, float, float]
    decel: tuple[float, float, float]

    def __post_init__(self) -> None:
        if self.kinematics not in KINEMATICS:
            raise ConfigError(f"BaseLimits.kinematics: expected one of {KINEMATICS}")
        for name in ("max_velocity", "min_velocity", "accel", "decel"):
            values = tuple(float(v) for v in getattr(self, name))
            if len(values) != 3 or not all(math.isfinite(v) for v in values):
                raise ConfigError(f"BaseLimits.{name}: expected 3 finite numbers")
            if name in ("accel", "decel") and min(values) < 0:
                raise ConfigError(f"BaseLimits.{name}: must be >= 0")
            object.__setattr__(self, name, values)

    @classmethod
    def from_profile(cls, profile) -> BaseLimits:
        """Limits of a :class:`~safety_filter.config.RobotProfile`: its velocity range, its
        normal acceleration for speeding up and its emergency deceleration for slowing down."""

        def three(values) -> tuple[float, float, float]:
            values = tuple(values)
            return (values[0], 0.0, values[1]) if profile.kinematics == "unicycle" else values

        return cls(
            kinematics=profile.kinematics,
            max_velocity=three(profile.max_velocity),
            min_velocity=three(profile.min_velocity),
            accel=three(profile.max_acceleration),
            decel=three(profile.emergency_deceleration),
        )


def _approach(current: float, target: float, accel: float, decel: float, dt: float) -> float:
    """Move ``current`` towards ``target`` within the speeding-up / slowing-down limits.

    Reversing first brakes to 0 (at ``decel``), then speeds up the other way (at ``accel``).
    """
    if target * current < 0:
        return current - math.copysign(min(abs(current), decel * dt), current)
    step = (decel if abs(target) < abs(current) else accel) * dt
    return current + max(-step, min(step, target - current))


class SimulatedBase:
    """A robot base integrating body-frame velocity commands (see the module docstring).

    Args:
        limits: the base's limits. state: initial state (world frame).
    """

    def __init__(self, limits: BaseLimits, state: RobotState) -> None:
        self.limits = limits
        self.pose = (state.position[0], state.position[1], state.yaw)
        vx, vy = state.body_velocity()
        self.body = (vx, 0.0 if limits.kinematics == "unicycle" else vy, state.yaw_rate)

    @property
    def state(self) -> RobotState:
        """The current state (world-frame velocity)."""
        x, y, yaw = self.pose
        vx, vy, wz = self.body
        c, s = math.cos(yaw), math.sin(yaw)
        return RobotState((x, y), yaw, (c * vx - s * vy, s * vx + c * vy), wz)

    def step(self, command: Command, dt: float) -> RobotState:
        """Apply ``command`` for ``dt`` [s] and return the new state."""
        lim = self.limits
        old = self.body
        target = (command.vx, 0.0 if lim.kinematics == "unicycle" else command.vy, command.wz)
        vx, vy, wz = (
            min(
                lim.max_velocity[i],
                max(
                    lim.min_velocity[i],
                    _approach(old[i], target[i], lim.accel[i], lim.decel[i], dt),
                ),
            )
            for i in range(3)
        )
        vx0, vy0, wz0 = old
        x, y, yaw = self.pose
        yaw_mid = yaw + 0.5 * (wz0 + wz) / 2 * dt
        c, s = math.cos(yaw_mid), math.sin(yaw_mid)
        bx, by = (vx0 + vx) / 2, (vy0 + vy) / 2
        x += (c * bx - s * by) * dt
        y += (s * bx + c * by) * dt
        yaw = math.remainder(yaw + (wz0 + wz) / 2 * dt, math.tau)
        self.pose = (x, y, yaw)
        self.body = (vx, vy, wz)
        return self.state


__all__ = ["KINEMATICS", "BaseLimits", "SimulatedBase"]
