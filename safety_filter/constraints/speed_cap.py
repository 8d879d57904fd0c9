"""Soft speed cap: the robot's speed stays under the Gaussian speed-limit field (paper Eq. 3).

The field f (minimum over people, 0 inside a safety zone) is linearised along the plan at the
point where step k starts, f(p_k) ~ f(p̄_k) + grad f(p̄_k) . (p_k - p̄_k), with p_0 measured
(exact) and p_k = offset_k + J_k U for k >= 1. The speed disc |v_k| <= f is replaced by an inner
polygon: v_k <= f and -v_k <= f for a unicycle; 8 directions with apothem f cos(pi/8) for a
holonomic robot. Every row of step k shares a slack sigma_k >= 0 with an L1 penalty.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .base import FILLER, ConstraintPart, TickData, lower_triangular_steps

HOLONOMIC_DIRECTIONS = 8


class SpeedCap(ConstraintPart):
    """M x N rows (M = 2 unicycle, 8 holonomic), step-major (row k*M + m)."""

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
        block = np.zeros((lay.horizon, self.per_step, lay.n))
        width = self.directions.shape[1]
        for k in range(lay.horizon):
            block[k, :, k * lay.nu : k * lay.nu + width] = self.directions
            block[k, :, lay.speed_slack.start + k] = -1.0
        return block

    def rows(self) -> int:
        return self.per_step * self.layout.horizon

    def _start_jacobian_mask(self) -> NDArray[np.bool_]:
        lay = self.layout
        # Step k starts at p_k, which depends on u_0..u_{k-1}; p_0 depends on nothing.
        mask = np.zeros((lay.horizon, lay.n_commands), dtype=bool)
        mask[1:] = lower_triangular_steps(lay)[:-1]
        return mask

    def pattern(self) -> NDArray[np.bool_]:
        lay = self.layout
        mask = self._static != 0.0
        mask[:, :, : lay.n_commands] |= self._start_jacobian_mask()[:, None, :]
        return mask.reshape(self.rows(), lay.n)

    def fill(self, data: TickData, G: NDArray[np.float64], h: NDArray[np.float64]) -> None:
        lay = self.layout
        n_steps, n_cmd = lay.horizon, lay.n_commands
        block = G.reshape(n_steps, self.per_step, lay.n)
        if not data.any_active:
            block[:] = 0.0
            h[:] = FILLER
            return
        block[:] = self._static
        start_jac = np.zeros((n_steps, 2, n_cmd))
        start_jac[1:] = data.jacobian[:-1]
        grad_j = np.einsum("kd,kdj->kj", data.field_gradient, start_jac)  # (N, N*nu)
        grad_j *= self.shrink
        block[:, :, :n_cmd] -= grad_j[:, None, :]
        ubar = data.linearization.reshape(-1)
        rhs = self.shrink * data.field_value - grad_j @ ubar
        h[:] = np.repeat(rhs, self.per_step)
