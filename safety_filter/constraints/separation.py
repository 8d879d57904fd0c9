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

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..config import RobotProfile
from .base import FILLER, ConstraintPart, TickData, check_dependency


def reaches(profile: RobotProfile, considered, margin, person_speed, horizon_time: float):
    """Whether the robot and the person can close ``margin`` [m] within the horizon (casadi
    0/1): a considered person outside the required distance and near enough for rows."""
    reach = (profile.max_speed + person_speed) * horizon_time
    return ca.logic_and(considered > 0.5, ca.logic_and(margin > 0, margin < reach))


def separation_row(coeff, offset, required, keep):
    """One half-plane row (casadi) on the commands: ``-coeff . U <= offset - required``, filler
    when the person is not kept (:func:`reaches`) or standing still already violates it."""
    rhs = offset - required
    use = ca.logic_and(keep, rhs >= 0.0)
    return ca.if_else(use, -coeff, 0.0), ca.if_else(use, rhs, FILLER)


class Separation(ConstraintPart):
    """K x B rows: person-major (row i*B + c is person i at the end of block c), evaluated by
    the per-tick casadi function (:func:`separation_row`)."""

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
        G[:, : self.layout.n_commands], h[:] = data.rows[self.name]
