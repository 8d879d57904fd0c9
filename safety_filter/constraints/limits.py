"""Robot limits: velocity bounds, acceleration between plan steps, and u_0's bounds near people.

- Bounds (lb <= x <= ub): every u_k within the profile's velocity range; slacks >= 0. Near people
  u_0's yaw rate is bounded by ``yaw_bound`` (the braking rows assume it) and its translational
  speed by ``speed_bound`` V (the oblique braking bound assumes |v_0| <= V): a box for the
  unicycle, an inscribed octagon (rows here) for the holonomic robot.
- Rows: |u_b - u_{b-1}| <= a_max dt (L_{b-1} + L_b) / 2 per axis between successive command
  blocks (L: block lengths in steps; the plan is drivable). u_0 itself is not rate-limited
  here: the ruckig smoothing shapes it, and the braking rows use the executed command's
  acceleration.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .base import FILLER, ConstraintPart, Layout, TickData

OCTAGON = 8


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
    data: TickData,
    lb: NDArray[np.float64],
    ub: NDArray[np.float64],
    static: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    command_box: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> None:
    """Write the variable bounds of this tick into ``lb``, ``ub`` (n,) (``static``: the
    precomputed :func:`static_bounds`; ``command_box``: per-axis (low, high) (nu,) for every
    block command, e.g. the nominal's direction)."""
    low, high = static if static is not None else static_bounds(layout, data.profile)
    lb[:] = low
    ub[:] = high
    if command_box is not None:
        n_cmd, blocks = layout.n_commands, layout.n_blocks
        np.maximum(lb[:n_cmd], np.tile(command_box[0], blocks), out=lb[:n_cmd])
        np.minimum(ub[:n_cmd], np.tile(command_box[1], blocks), out=ub[:n_cmd])
    yaw = layout.nu - 1
    lb[yaw] = max(lb[yaw], -data.yaw_bound)
    ub[yaw] = min(ub[yaw], data.yaw_bound)
    if layout.nu == 2:
        lb[0] = max(lb[0], -data.speed_bound)
        ub[0] = min(ub[0], data.speed_bound)


class Acceleration(ConstraintPart):
    """2 nu (B-1) rows: +-(u_b - u_{b-1}) <= a_max dt (L_{b-1} + L_b) / 2."""

    name = "acceleration"
    hard = True

    def __init__(self, layout: Layout) -> None:
        super().__init__(layout)
        self._fixed = self._matrix()
        self._rhs: tuple[float, tuple, NDArray[np.float64]] | None = None

    def rows(self) -> int:
        return 2 * self.layout.nu * (self.layout.n_blocks - 1)

    def _matrix(self) -> NDArray[np.float64]:
        lay = self.layout
        steps, nu = lay.n_blocks - 1, lay.nu
        diff: NDArray[np.float64] = np.zeros((steps, nu, lay.n))
        for k in range(steps):
            diff[k, :, lay.command(k + 1)] = np.eye(nu)
            diff[k, :, lay.command(k)] -= np.eye(nu)
        diff = diff.reshape(steps * nu, lay.n)
        return np.concatenate([diff, -diff])

    def pattern(self) -> NDArray[np.bool_]:
        return self._fixed != 0.0

    def static(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self._fixed.copy(), np.zeros(self.rows())

    def fill(self, data: TickData, G: NDArray[np.float64], h: NDArray[np.float64]) -> None:
        key = (data.dt, data.profile.max_acceleration)
        if self._rhs is None or self._rhs[:2] != key:
            lengths = np.asarray(self.layout.blocks, dtype=float)
            gaps = (lengths[:-1] + lengths[1:]) / 2 * data.dt  # (B-1,) [s]
            step = gaps[:, None] * np.asarray(data.profile.max_acceleration)[None, :]
            self._rhs = (*key, np.tile(step.reshape(-1), 2))
        h[:] = self._rhs[2]


class SpeedBound(ConstraintPart):
    """Holonomic only: u_0's translational speed inside an octagon inscribed in radius V."""

    name = "speed_bound"
    hard = True

    def __init__(self, layout: Layout) -> None:
        super().__init__(layout)
        angles = 2 * math.pi * np.arange(OCTAGON) / OCTAGON
        self.directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)

    def rows(self) -> int:
        return OCTAGON if self.layout.nu == 3 else 0

    def pattern(self) -> NDArray[np.bool_]:
        mask = np.zeros((self.rows(), self.layout.n), dtype=bool)
        mask[:, :2] = self.layout.nu == 3
        return mask

    def static(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        G = np.zeros((self.rows(), self.layout.n))
        G[:, :2] = self.directions[: self.rows()]
        return G, np.zeros(self.rows())

    def fill(self, data: TickData, G: NDArray[np.float64], h: NDArray[np.float64]) -> None:
        h[:] = data.speed_bound * math.cos(math.pi / OCTAGON)
