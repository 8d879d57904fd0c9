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

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .base import FILLER, ConstraintPart, TickData, check_dependency


def comfort_row(coeff, offset, d_safety, required, distance_now, keep, phi: float):
    """One comfort row (casadi): command coefficients, slack coefficient and right-hand side of
    ``-coeff . U - tau <= offset - R`` (filler when ``keep`` is false: not considered, or the
    engaged person); ``required`` - ``d_safety`` is the footprint beyond robot_size [m]."""
    radius = ca.fmin(d_safety * phi**2 + (required - d_safety), distance_now)
    return (
        ca.if_else(keep, -coeff, 0.0),
        ca.if_else(keep, -1.0, 0.0),
        ca.if_else(keep, offset - radius, FILLER),
    )


class Comfort(ConstraintPart):
    """K x B rows, person-major, one shared slack, evaluated by the per-tick casadi function
    (:func:`comfort_row`)."""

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
        commands, h[:] = data.rows[self.name]
        G[:, :n_cmd] = commands[:, :n_cmd]
        G[:, lay.comfort_slack.start] = commands[:, n_cmd]
