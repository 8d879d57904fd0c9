"""Soft speed cap: the robot's speed stays under the Gaussian speed-limit field (paper Eq. 3).

The field f (minimum over people, 0 inside a safety zone) is linearised along the plan at the
point where command block b starts, f(p_b) ~ f(p̄_b) + grad f(p̄_b) . (p_b - p̄_b), with p_0
measured (exact) and p_b linear in U for b >= 1. The speed disc |v_b| <= f is replaced by an
inner polygon: v_b <= f and -v_b <= f for a unicycle; 8 directions with apothem f cos(pi/8) for
a holonomic robot. Every row of block b shares a slack sigma_b >= 0 with an L1 penalty.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .base import ConstraintPart, TickData, start_dependency

HOLONOMIC_DIRECTIONS = 8


class SpeedCap(ConstraintPart):
    """M x B rows (M = 2 unicycle, 8 holonomic), block-major (row b*M + m)."""

    name = "speed_cap"
    hard = False

    def __init__(self, layout) -> None:
        super().__init__(layout)
        if layout.nu == 2:
            self.directions = np.array([[1.0], [-1.0]])
            self.shrink = 1.0
        else:
            angles = 2 * math.pi * np.arange(HOLONOMIC_DIRECTIONS) / HOLONOMIC_DIRECTIONS
            self.directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
            self.shrink = math.cos(math.pi / HOLONOMIC_DIRECTIONS)
        self.per_step = self.directions.shape[0]
        self._static = self._static_block()

    def _static_block(self) -> NDArray[np.float64]:
        """The tick-independent entries: velocity directions of u_k and the slack -sigma_k."""
        lay = self.layout
        block = np.zeros((lay.n_blocks, self.per_step, lay.n))
        width = self.directions.shape[1]
        for k in range(lay.n_blocks):
            block[k, :, k * lay.nu : k * lay.nu + width] = self.directions
            block[k, :, lay.speed_slack.start + k] = -1.0
        return block

    def rows(self) -> int:
        return self.per_step * self.layout.n_blocks

    def pattern(self) -> NDArray[np.bool_]:
        lay = self.layout
        mask = self._static != 0.0
        mask[:, :, : lay.n_commands] |= start_dependency(lay)[:, None, :]
        return mask.reshape(self.rows(), lay.n)

    def expressions(self, field, field_jacobian, linearization):
        """The rows (casadi) from the field (B,) where each block starts, its Jacobian
        (B, B*nu) and the linearisation commands (B*nu,): command coefficients (rows, B*nu)
        and right-hand sides (rows,), block-major."""
        n_cmd = self.layout.n_commands
        static = ca.DM(self._static[:, :, :n_cmd].reshape(self.rows(), n_cmd))
        grad_j = self.shrink * field_jacobian
        rhs = self.shrink * field - ca.mtimes(grad_j, linearization)
        repeat = np.repeat(np.arange(self.layout.n_blocks), self.per_step).tolist()
        return static - grad_j[repeat, :], rhs[repeat]

    def static(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self._static.reshape(self.rows(), self.layout.n).copy(), np.zeros(self.rows())

    def fill(self, data: TickData, G: NDArray[np.float64], h: NDArray[np.float64]) -> None:
        G[:, : self.layout.n_commands], h[:] = data.rows[self.name]
