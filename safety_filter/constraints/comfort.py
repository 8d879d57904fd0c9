"""Soft comfort-zone preference: keep out of each person's near-social zone (paper section 3.1).

The paper's robot stays in the middle social zone for non-physical interaction, i.e. outside
d_safety * phi^2. For person i and check step k, with the half-plane normal of
:mod:`.separation`:

    n_ik . (p_k - q_ik) >= R_ik - tau,     tau >= 0 penalised (L1 + small quadratic)

One slack tau for everybody: the cost sees the deepest intrusion into anyone's comfort zone
(a per-person slack doubles the dual active-set iterations for a crowd, measured: ~4x solve
time with K = 20).

R_ik = d_safety_ik * phi^2 plus the footprint beyond robot_size, but never more than the current
distance: a robot already inside someone's comfort zone is asked not to go deeper, not to flee.
The engaged person (the robot is to reach them) has no comfort rows.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .base import FILLER, ConstraintPart, TickData, check_dependency


class Comfort(ConstraintPart):
    """K x B rows, person-major, one shared slack."""

    name = "comfort"
    hard = False

    def rows(self) -> int:
        return self.layout.people * self.layout.n_blocks

    def pattern(self) -> NDArray[np.bool_]:
        lay = self.layout
        mask = np.zeros((lay.people, lay.n_blocks, lay.n), dtype=bool)
        mask[:, :, : lay.n_commands] = check_dependency(lay)[None]
        mask[:, :, lay.comfort_slack] = True
        return mask.reshape(self.rows(), lay.n)

    def fill(self, data: TickData, G: NDArray[np.float64], h: NDArray[np.float64]) -> None:
        lay = self.layout
        n_cmd = lay.n_commands
        block = G.reshape(lay.people, lay.n_blocks, lay.n)
        footprint = data.required_pred - data.d_safety_pred
        radius = data.d_safety_pred * data.params.phi**2 + footprint
        radius = np.minimum(radius, data.distance[:, None])
        rhs = data.normal_offset - radius
        drop = ~(data.active & ~data.engaged)  # (K,) people without comfort rows
        np.negative(data.normal_coeff, out=block[:, :, :n_cmd])
        block[:, :, n_cmd:] = 0.0
        block[:, :, lay.comfort_slack.start] = -1.0
        block[drop] = 0.0
        rows = h.reshape(lay.people, lay.n_blocks)
        rows[:] = rhs
        rows[drop] = FILLER
