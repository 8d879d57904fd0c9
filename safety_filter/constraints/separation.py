"""Hard separation: a half-plane per person and step, a convex inner approximation of the disc.

For person i and check step k (the end of each command block), with n_ik the unit vector from
the person's predicted position q_ik to the robot's linearisation point p̄_k:

    n_ik . (p_k - q_ik) >= D_ik        p_k = offset_k + J_k U   (linearised model)

D_ik is the required distance at step k (direction-dependent safety distance plus footprint).
Any plan satisfying the rows keeps every predicted person outside D_ik. Rows that standing still
(U = 0) already violates are relaxed to filler (someone walking up to the robot must not trap it:
the braking rows then forbid approaching), and so are absent people and people the robot cannot
reach within the horizon.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .base import FILLER, ConstraintPart, TickData, check_dependency


class Separation(ConstraintPart):
    """K x B rows: person-major (row i*B + c is person i at the end of block c)."""

    name = "separation"
    hard = True

    def rows(self) -> int:
        return self.layout.people * self.layout.n_blocks

    def pattern(self) -> NDArray[np.bool_]:
        lay = self.layout
        mask = np.zeros((self.rows(), lay.n), dtype=bool)
        mask[:, : lay.n_commands] = np.tile(check_dependency(lay), (lay.people, 1))
        return mask

    def fill(self, data: TickData, G: NDArray[np.float64], h: NDArray[np.float64]) -> None:
        lay = self.layout
        n_cmd = lay.n_commands
        coeff = data.normal_coeff  # (K, B, B*nu)
        rhs = data.normal_offset - data.required_pred
        horizon_time = lay.horizon * data.dt
        speed = np.hypot(data.person_velocity[:, 0], data.person_velocity[:, 1])
        reach = (data.profile.max_speed + speed) * horizon_time
        keep = data.active & (data.margin > 0) & (data.margin < reach)
        drop = ~(keep[:, None] & (rhs >= 0.0)).reshape(-1)
        np.negative(coeff.reshape(-1, n_cmd), out=G[:, :n_cmd])
        G[:, n_cmd:] = 0.0
        G[drop] = 0.0
        h[:] = rhs.reshape(-1)
        h[drop] = FILLER
