"""Hard rows: the robot never enters a group's o-space (docs/groups.md).

A conversational group's o-space (the space its members face into) and the space between the
members of a walking group are one region each (:func:`~safety_filter.groups.find_groups`), a
disc of radius r around a centre c moving with the group's velocity. For group g and check point
k, with n_gk the unit vector from the disc's predicted centre c_gk to the robot's linearisation
point p̄_k:

    n_gk . (p_k - c_gk) >= r_g + reach        p_k = offset_k + J_k U   (linearised model)

reach being the footprint's largest reach (its farthest corner): any plan satisfying the rows
keeps the whole footprint out of the disc, even where the gap between two members would let the
robot through physically. A row that standing still already violates (the robot, or a check
point of its plan, is inside the disc: the disc moved, grew, or the robot drifted in) becomes
"no deeper than standing still", ``n_gk . (p_k - p_k(U = 0)) >= 0``: the robot may leave or move
along the boundary but never further in, and standing still stays feasible (a group that forms
around the robot does not trap it). Unused slots are filler.
"""

from __future__ import annotations

import casadi as ca

from .base import FILLER, ConstraintPart, TickTerms


class GroupSpace(ConstraintPart):
    """B rows per group slot (row g*B + c: group g at the end of block c)."""

    name = "group_space"
    hard = True

    def tick_rows(self, tick: TickTerms) -> tuple[ca.SX, ca.SX]:
        rows, rhs = [], []
        for group in tick.groups:
            for coefficients, offset in zip(group.coefficients, group.offsets, strict=True):
                gap = offset - group.radius  # -coefficients . U <= offset - radius
                use = group.used > 0.5
                rows.append(ca.if_else(use, -coefficients, 0.0))
                # inside already (gap < 0): no deeper than standing still
                rhs.append(ca.if_else(use, ca.fmax(gap, 0.0), FILLER))
        if not rows:
            return ca.SX(0, self.layout.n), ca.SX(0, 1)
        return self.full_rows(ca.vertcat(*rows)), ca.vertcat(*rhs)
