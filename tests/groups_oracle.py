"""The group search as it stood before the candidate-pair fast path (safety_filter/groups.py at
the start of issue 12), kept as the reference of tests/test_groups.py's equivalence test: every
pair of people sorted by id, tested as a pair and searched over components, with no candidate
test in front. Its results must equal :func:`safety_filter.groups.find_groups`'s exactly (members,
centres, radii, velocities: the same floating-point numbers). The geometry helpers and the graph
search over components (``_on_segment``, ``_segment_distance``, ``_partition``) did not change
and are the package's own."""

from __future__ import annotations

import itertools
import math
import statistics
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from safety_filter.groups import (
    DEFAULT_RULES,
    Group,
    GroupKind,
    GroupRules,
    _id_key,
    _on_segment,
    _partition,
    _segment_distance,
)
from safety_filter.types import Person

_Points = NDArray[np.complex128]
_Index = NDArray[np.intp]
_Found = tuple[list[int], complex, float]
_Checked = tuple[bool, list[float], complex, float]


def find_groups(people: Sequence[Person], rules: GroupRules = DEFAULT_RULES) -> list[Group]:
    """The conversational and walking groups among ``people`` (docs/groups.md).

    Args:
        people: one tick's people (validated, ids unique, world frame).
        rules: the thresholds.

    Returns:
        The groups, each person in at most one, sorted by their first member's id; members in id
        order. Empty for fewer than two people.
    """
    if len(people) < 2:
        return []
    ordered = sorted(people, key=lambda p: _id_key(p.id))
    z = np.array([complex(*p.position) for p in ordered])
    w = np.array([complex(*p.velocity) for p in ordered])
    speed = np.abs(w)
    walking = (speed >= rules.walking_speed).tolist()
    standing = [k for k, p in enumerate(ordered) if not walking[k] and p.heading is not None]
    movers = [k for k in range(len(ordered)) if walking[k]]
    found: list[tuple[GroupKind, list[int], complex, float]] = []
    if len(standing) >= 2:
        heading = np.array([ordered[k].heading for k in standing], dtype=float)
        for members, centre, radius in _conversations(z[standing], heading, rules):
            found.append(("conversation", [standing[m] for m in members], centre, radius))
    if len(movers) >= 2:
        for members, centre, radius in _walking(z[movers], w[movers], speed[movers], rules):
            found.append(("walking", [movers[m] for m in members], centre, radius))
    groups = []
    for kind, who, centre, radius in found:
        mean = (
            sum([ordered[k].velocity[0] for k in who]) / len(who),
            sum([ordered[k].velocity[1] for k in who]) / len(who),
        )
        groups.append(
            Group(
                kind=kind,
                members=tuple([ordered[k].id for k in who]),
                centre=(centre.real, centre.imag),
                radius=radius,
                velocity=mean if kind == "walking" else (0.0, 0.0),
                engaged=any([ordered[k].engaged for k in who]),
            )
        )
    groups.sort(key=lambda g: _id_key(g.members[0]))
    return groups


# --- conversation (docs/groups.md section 2) ---------------------------------------------------


def _conversations(z: _Points, heading: NDArray[np.float64], rules: GroupRules) -> list[_Found]:
    """F-formations among standing people at ``z`` with body ``heading`` [rad]:
    (member indices, o-space centre, radius)."""
    i, j = _near_pairs(z, rules.max_member_distance)
    if len(i) == 0:
        return []
    facing = np.exp(1j * heading)
    votes = z + rules.stride * facing  # transactional points: votes for the o-space centre
    cos_facing = math.cos(rules.max_facing_error)
    r = rules.body_radius

    # Every pair near enough, tested as a group of two (vectorised over the pairs); its centre
    # is the mean of the two votes.
    c = 0.5 * (votes[i] + votes[j])
    to_c_i, to_c_j = c - z[i], c - z[j]
    reach_i, reach_j = np.abs(to_c_i), np.abs(to_c_j)
    between = z[j] - z[i]
    link = (
        (0.5 * np.abs(votes[j] - votes[i]) <= rules.max_stride_offset)
        & ((to_c_i * facing[i].conj()).real >= cos_facing * reach_i)
        & ((to_c_j * facing[j].conj()).real >= cos_facing * reach_j)
        & (np.minimum(reach_i, reach_j) > r)
        & ~(_on_segment(between, to_c_i, r) & (reach_j < reach_i))  # j hides the centre from i
        & ~(_on_segment(-between, to_c_j, r) & (reach_i < reach_j))  # i hides it from j
    )
    pairs = dict(
        zip(
            zip(i[link].tolist(), j[link].tolist(), strict=True),
            zip(c[link].tolist(), (np.minimum(reach_i, reach_j)[link] - r).tolist(), strict=True),
            strict=True,
        )
    )
    zs, us, vs = z.tolist(), facing.tolist(), votes.tolist()

    def check(members: list[int]) -> _Checked:
        if len(members) == 2:  # the pair test is the whole rule
            centre, radius = pairs[members[0], members[1]]
            return True, [], centre, radius
        # A few members: plain Python complex arithmetic beats numpy's call overhead here.
        centre = sum([vs[m] for m in members]) / len(members)
        off = [abs(vs[m] - centre) for m in members]
        dist = [abs(centre - zs[m]) for m in members]
        err = [
            math.acos(max(-1.0, min(1.0, ((centre - zs[m]) * us[m].conjugate()).real / d)))
            if d > 0.0
            else math.pi
            for m, d in zip(members, dist, strict=True)
        ]
        radius = min(dist) - r
        hidden = [  # another member's body on the line of sight from a to the centre
            any(
                dist[b] < dist[a] and _segment_distance(zs[mb] - zs[ma], centre - zs[ma]) < r
                for b, mb in enumerate(members)
            )
            for a, ma in enumerate(members)
        ]
        if (
            max(off) <= rules.max_stride_offset
            and max(err) <= rules.max_facing_error
            and radius > 0.0
            and not any(hidden)
        ):
            return True, [], centre, radius
        score = [
            max(o / max(rules.max_stride_offset, 1e-12), e / max(rules.max_facing_error, 1e-12))
            + (2.0 if h or d <= r else 0.0)
            for o, e, h, d in zip(off, err, hidden, dist, strict=True)
        ]
        return False, score, centre, radius

    return _partition(len(z), i[link], j[link], check)


# --- walking (docs/groups.md section 3) --------------------------------------------------------


def _walking(z: _Points, w: _Points, speed: NDArray[np.float64], rules: GroupRules) -> list[_Found]:
    """Walking groups among walking people at ``z`` with velocities ``w``:
    (member indices, centroid, radius)."""
    along_limit, lateral_limit = rules.max_along_offset, rules.max_lateral_separation
    i, j = _near_pairs(z, math.hypot(along_limit, lateral_limit))
    if len(i) == 0:
        return []
    direction = w / speed
    cos_direction = math.cos(rules.max_direction_difference)
    r = rules.body_radius

    # Every pair near enough, tested as a group of two (vectorised over the pairs): similar
    # velocities, and the offset between them in their mean direction of motion (a pair walking
    # in opposite directions has none: it is not alike unless max_direction_difference is pi).
    mean_dir = direction[i] + direction[j]
    norm = np.abs(mean_dir)
    offset = (z[j] - z[i]) * mean_dir.conj() / np.maximum(norm, 1e-12)  # (along, across)
    link = (
        ((direction[i] * direction[j].conj()).real >= cos_direction)
        & (np.abs(speed[i] - speed[j]) <= rules.max_speed_difference)
        & (norm > 1e-6)
        & (np.abs(offset.real) <= along_limit)
        & (np.abs(offset.imag) <= lateral_limit)
    )
    if not link.any():  # no pair walks together
        return []
    zs, ds, sp = z.tolist(), direction.tolist(), speed.tolist()

    def alike(a: int, b: int) -> bool:
        return (ds[a] * ds[b].conjugate()).real >= cos_direction and abs(
            sp[a] - sp[b]
        ) <= rules.max_speed_difference

    def check(members: list[int]) -> _Checked:
        centre = sum([zs[m] for m in members]) / len(members)
        radius = max(max([abs(zs[m] - centre) for m in members]) - r, 0.0)
        if len(members) == 2:  # the pair test is the whole rule
            return True, [], centre, radius
        # A few members: plain Python complex arithmetic beats numpy's call overhead here.
        mismatched = [sum([not alike(a, b) for b in members if b != a]) for a in members]
        u = sum([ds[m] for m in members])
        u = u / abs(u) if abs(u) > 0.0 else 1.0 + 0.0j
        rel = [(zs[m] - centre) * u.conjugate() for m in members]  # (along, across)
        along = [q.real for q in rel]
        across = sorted(q.imag for q in rel)
        if (
            not any(mismatched)
            and max(along) - min(along) <= along_limit
            and all(hi - lo <= lateral_limit for lo, hi in itertools.pairwise(across))
        ):
            return True, [], centre, radius
        mid_along = statistics.median(along)
        mid_across = statistics.median(q.imag for q in rel)
        score = [
            n
            + max(
                abs(q.real - mid_along) / max(along_limit, 1e-12),
                abs(q.imag - mid_across) / max(lateral_limit, 1e-12),
            )
            for n, q in zip(mismatched, rel, strict=True)
        ]
        return False, score, centre, radius

    return _partition(len(z), i[link], j[link], check)


# --- small geometry helpers ----------------------------------------------------------------------


def _near_pairs(z: _Points, limit: float) -> tuple[_Index, _Index]:
    """Index arrays (i, j), i < j, of the pairs of points at most ``limit`` [m] apart."""
    i, j = np.nonzero(np.abs(z[:, None] - z[None, :]) <= limit)
    upper = i < j
    return i[upper], j[upper]
