"""Group detection: standing conversational groups (F-formations) and walking groups.

Each tick's people (:class:`~safety_filter.types.Person`, world frame, SI units) are split into
*standing* (speed below :attr:`GroupRules.walking_speed`) and *walking* people; the two kinds of
group are found separately, and a person belongs to at most one group. The rules, thresholds and
their sources are in docs/groups.md (sections 1-4); in short:

- **conversation** (Kendon's F-formation): standing people whose body orientation is known each
  have a transactional point :attr:`~GroupRules.stride` ahead of them; a set of them is a group
  when all those points lie near their mean (the o-space centre), everyone faces that centre, no
  member stands in it and no member hides it from another. A standing person without a body
  heading cannot be placed in an F-formation and is never a member (docs/groups.md section 2).
- **walking**: walking people side by side (small lateral separation, small along-track offset
  in their common direction of motion) with similar speed and direction. Pairs one behind the
  other further apart than :attr:`~GroupRules.max_along_offset` are not a group
  (docs/groups.md section 3).

The search is a graph one (docs/groups.md section 4): a pair is linked when it passes the rule
as a group of two; the connected components are checked as whole groups, and a component that
fails loses its worst member until the rest passes (the removed members are searched again among
themselves). Array tests of necessary conditions first find the candidate pairs (most ticks have
none, and end there); only their people are sorted by id and only they get the pair test, so the
search sees the numbers, in the order, of one over all pairs of people sorted by id. The result
does not depend on the order of the input, and members and groups are reported in id order.
:func:`detect_groups` is the search over arrays (the filter's entry point), :func:`find_groups`
the same over :class:`~safety_filter.types.Person` objects.

:func:`o_space_regions` packs the groups' regions as the (G, 3) rows ``(cx, cy, radius)`` that a
keep-out constraint reads. Nothing here validates the people (the filter does that); zero or one
person gives no group.
"""

from __future__ import annotations

import functools
import itertools
import math
import statistics
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, fields
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from .exceptions import ConfigError
from .types import Person

GroupKind = Literal["conversation", "walking"]
#: The kinds of group (``Group.kind``).
GROUP_KINDS: tuple[str, ...] = ("conversation", "walking")

# Points and vectors of the plane are complex numbers here, x + iy [m] or [m/s]: one array op
# per formula instead of one per axis (the per-tick cost is mostly numpy call overhead).
_Points = NDArray[np.complex128]
_Index = NDArray[np.intp]
#: A group found: (member indices, centre x + iy [m], radius [m]).
_Found = tuple[list[int], complex, float]
#: check(members) -> (passes, per-member violation score, centre x + iy [m], radius [m])
_Checked = tuple[bool, list[float], complex, float]
_Check = Callable[[list[int]], _Checked]
#: key(k) -> the sort key of person k's id (:func:`_id_key`)
_Key = Callable[[int], tuple[int, int, str]]

#: Margin of the candidate-pair test over the pair thresholds (relative, and absolute in m,
#: m/s or cosine): far above the rounding by which its all-pairs evaluation may differ from the
#: pair test's, so every pair the pair test links is a candidate.
_LOOSE = 1e-9


@dataclass(frozen=True)
class GroupRules:
    """Thresholds of the group rules, SI units (docs/groups.md sections 1-3 give their sources).

    Attributes:
        walking_speed: a person at or above this speed [m/s] is walking, below it standing
            (0.3: above the speed noise of a tracked standing person, below a slow stroll).
        body_radius: radius of a body [m] when measuring the free o-space and line of sight
            between members (0.25: about half a shoulder width; ``Person.radius``, a bounding-box
            size for the safety distance, is not used here).
        stride: distance [m] ahead of a standing person, along their body heading, of their
            transactional point, their vote for the o-space centre (0.7: about a step).
        max_stride_offset: largest distance [m] between a member's transactional point and the
            o-space centre (0.6; with ``stride`` it bounds the o-space: the votes of a circle
            up to 1.3 m in radius, of a side-by-side pair up to 1.2 m apart meet).
        max_facing_error: largest angle [rad] between a member's body heading and the direction
            from them to the o-space centre (60 degrees).
        max_member_distance: largest distance [m] between two standing people for them to be
            linked directly (2.0: the near end of Hall's social distance); members of a larger
            circle are linked through their neighbours.
        max_lateral_separation: largest distance [m] across the common direction of motion
            between two walkers side by side (1.2; walking pairs keep about 0.5-0.9 m).
        max_along_offset: largest distance [m] along the common direction of motion between
            two walkers, and the largest along-track extent of a walking group (0.8).
        max_speed_difference: largest difference between two walkers' speeds [m/s] (0.3).
        max_direction_difference: largest angle [rad] between two walkers' directions of
            motion (30 degrees).
        hold: how long [s] the filter keeps out of a group after the detector last reported
            it (:class:`~safety_filter.group_memory.GroupMemory`; 0.5: ten ticks at 20 Hz, longer
            than the detector's misses under 5 cm of tracker noise, shorter than a group takes
            to break up).
    """

    walking_speed: float = 0.3
    body_radius: float = 0.25
    stride: float = 0.7
    max_stride_offset: float = 0.6
    max_facing_error: float = math.radians(60.0)
    max_member_distance: float = 2.0
    max_lateral_separation: float = 1.2
    max_along_offset: float = 0.8
    max_speed_difference: float = 0.3
    max_direction_difference: float = math.radians(30.0)
    hold: float = 0.5

    def __post_init__(self) -> None:
        for item in fields(self):
            value = getattr(self, item.name)
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ConfigError(f"GroupRules.{item.name}: expected a number, got {value!r}")
            if not math.isfinite(value) or value < 0:
                raise ConfigError(f"GroupRules.{item.name}: must be finite and >= 0, got {value}")
        if self.walking_speed <= 0:
            raise ConfigError("GroupRules.walking_speed: must be > 0 (a walker needs a direction)")
        for name in ("max_facing_error", "max_direction_difference"):
            if getattr(self, name) > math.pi:
                raise ConfigError(f"GroupRules.{name}: must lie in [0, pi] rad")


#: The default rules (a module constant so it can be a default argument).
DEFAULT_RULES: GroupRules = GroupRules()


@dataclass(frozen=True)
class Group:
    """A detected group, in the world frame.

    Attributes:
        kind: "conversation" (a standing F-formation) or "walking".
        members: the members' person ids, in id order (ints before strings).
        centre: (x, y) [m]: the o-space centre (conversation) or the members' centroid (walking).
        radius: radius [m] of the disc around ``centre`` the robot should not enter: the free
            o-space, nearest member minus ``body_radius`` (conversation); the space between the
            members, farthest member minus ``body_radius`` but not below 0 (walking).
        velocity: (vx, vy) [m/s], the members' mean velocity for a walking group, (0, 0) for a
            conversation (the disc moves with it: ``centre + velocity * t``).
        engaged: True when a member is the engaged person (the robot is meant to approach them,
            so a keep-out region for this group may need an exception).
    """

    kind: GroupKind
    members: tuple[int | str, ...]
    centre: tuple[float, float]
    radius: float
    velocity: tuple[float, float] = (0.0, 0.0)
    engaged: bool = False


def _id_key(person_id: int | str) -> tuple[int, int, str]:
    """Sort key of a person id: ints numerically, then strings lexicographically."""
    if isinstance(person_id, str):
        return (1, 0, person_id)
    return (0, person_id, "")


def find_groups(people: Sequence[Person], rules: GroupRules = DEFAULT_RULES) -> list[Group]:
    """The conversational and walking groups among ``people`` (docs/groups.md).

    Args:
        people: one tick's people (validated, ids unique, world frame).
        rules: the thresholds.

    Returns:
        The groups, each person in at most one, sorted by their first member's id; members in id
        order. Empty for fewer than two people.
    """
    z = np.array([complex(*p.position) for p in people])
    w = np.array([complex(*p.velocity) for p in people])
    heading = np.array([math.nan if p.heading is None else p.heading for p in people])
    return detect_groups(z, w, heading, people.__getitem__, rules)


def detect_groups(
    z: _Points,
    w: _Points,
    heading: NDArray[np.float64],
    person: Callable[[int], Person],
    rules: GroupRules = DEFAULT_RULES,
    among: NDArray[np.bool_] | None = None,
) -> list[Group]:
    """:func:`find_groups` over arrays, in any order: positions ``z`` (x + iy [m]), velocities
    ``w`` (vx + i vy [m/s]) and body headings ``heading`` [rad] (NaN: unknown) of n people,
    ``person(k)`` the person of entry k, and ``among`` the entries to search (None: all).
    ``person`` is called only for the people of candidate pairs (their ids order the search)
    and of the groups found (ids, velocity, engaged), so a tick in which no two people are near
    and alike costs a few array operations only, and fewer than two people none."""
    if len(z) < 2:  # no group
        return []
    speed = np.abs(w)
    walking = speed >= rules.walking_speed
    known = heading == heading  # the body heading is known
    if among is not None:
        walking &= among
        known &= among
    found: list[tuple[GroupKind, list[int], complex, float]] = []
    talkers = known.nonzero()[0]
    if len(talkers) >= 2:
        talkers = talkers[~walking[talkers]]  # standing
    if len(talkers) >= 2:
        talker_rows = talkers.tolist()

        def talker_key(k: int) -> tuple[int, int, str]:
            return _id_key(person(talker_rows[k]).id)

        for who, centre, radius in _conversations(z[talkers], heading[talkers], talker_key, rules):
            found.append(("conversation", [talker_rows[m] for m in who], centre, radius))
    walkers = walking.nonzero()[0]
    if len(walkers) >= 2:
        walker_rows = walkers.tolist()

        def walker_key(k: int) -> tuple[int, int, str]:
            return _id_key(person(walker_rows[k]).id)

        for who, centre, radius in _walking(
            z[walkers], w[walkers], speed[walkers], walker_key, rules
        ):
            found.append(("walking", [walker_rows[m] for m in who], centre, radius))
    groups = []
    for kind, who, centre, radius in found:
        members = [person(k) for k in who]
        mean = (
            sum([p.velocity[0] for p in members]) / len(members),
            sum([p.velocity[1] for p in members]) / len(members),
        )
        groups.append(
            Group(
                kind=kind,
                members=tuple([p.id for p in members]),
                centre=(centre.real, centre.imag),
                radius=radius,
                velocity=mean if kind == "walking" else (0.0, 0.0),
                engaged=any([p.engaged for p in members]),
            )
        )
    groups.sort(key=lambda g: _id_key(g.members[0]))
    return groups


def o_space_regions(groups: Sequence[Group]) -> NDArray[np.float64]:
    """The groups' keep-out discs as a (G, 3) array of rows (cx [m], cy [m], radius [m]).

    (0, 3) for no group. The disc of a walking group is where it is now; it moves with
    ``Group.velocity``.
    """
    out = np.empty((len(groups), 3), dtype=float)
    for row, group in enumerate(groups):
        out[row] = (group.centre[0], group.centre[1], group.radius)
    return out


# --- conversation (docs/groups.md section 2) ---------------------------------------------------


def _conversations(
    z: _Points, heading: NDArray[np.float64], key: _Key, rules: GroupRules
) -> list[_Found]:
    """F-formations among standing people at ``z`` with body ``heading`` [rad], ``key(k)`` the
    sort key of person k: (member indices, o-space centre, radius)."""
    a, b = _near_pairs(z, rules.max_member_distance)
    if len(a) == 0:
        return []
    facing = np.exp(1j * heading)
    votes = z + rules.stride * facing  # transactional points: votes for the o-space centre
    # Only pairs whose votes meet can link (a pair's centre is the mean of their votes).
    meet = np.abs(votes[a] - votes[b]) <= _loose(2.0 * rules.max_stride_offset)
    nodes, i, j = _candidates(a[meet], b[meet], key)
    if len(i) == 0:
        return []
    z, facing, votes = z[nodes], facing[nodes], votes[nodes]
    cos_facing = math.cos(rules.max_facing_error)
    r = rules.body_radius

    # Every pair near enough, tested as a group of two (vectorised over the pairs); its centre
    # is the mean of the two votes.
    c = 0.5 * (votes[i] + votes[j])
    to_c_i, to_c_j = c - z[i], c - z[j]
    reach_i, reach_j = np.abs(to_c_i), np.abs(to_c_j)
    between = z[j] - z[i]
    link = (
        (np.abs(z[i] - z[j]) <= rules.max_member_distance)
        & (0.5 * np.abs(votes[j] - votes[i]) <= rules.max_stride_offset)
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

    return _found(nodes, _partition(len(z), i[link], j[link], check))


# --- walking (docs/groups.md section 3) --------------------------------------------------------


def _walking(
    z: _Points, w: _Points, speed: NDArray[np.float64], key: _Key, rules: GroupRules
) -> list[_Found]:
    """Walking groups among walking people at ``z`` with velocities ``w``, ``key(k)`` the sort
    key of person k: (member indices, centroid, radius)."""
    along_limit, lateral_limit = rules.max_along_offset, rules.max_lateral_separation
    limit = math.hypot(along_limit, lateral_limit)
    a, b = _near_pairs(z, limit)
    if len(a) == 0:
        return []
    cos_direction = math.cos(rules.max_direction_difference)
    a, b = _alike_pairs(a, b, w, speed, cos_direction, rules.max_speed_difference)
    nodes, i, j = _candidates(a, b, key)
    if len(i) == 0:
        return []
    z, w, speed = z[nodes], w[nodes], speed[nodes]
    direction = w / speed
    r = rules.body_radius

    # Every pair near enough, tested as a group of two (vectorised over the pairs): similar
    # velocities, and the offset between them in their mean direction of motion (a pair walking
    # in opposite directions has none: it is not alike unless max_direction_difference is pi).
    mean_dir = direction[i] + direction[j]
    norm = np.abs(mean_dir)
    offset = (z[j] - z[i]) * mean_dir.conj() / np.maximum(norm, 1e-12)  # (along, across)
    link = (
        (np.abs(z[i] - z[j]) <= limit)
        & ((direction[i] * direction[j].conj()).real >= cos_direction)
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

    return _found(nodes, _partition(len(z), i[link], j[link], check))


# --- small geometry helpers ----------------------------------------------------------------------


def _loose(limit: float) -> float:
    """``limit`` widened by :data:`_LOOSE` (relative and absolute) for the candidate test."""
    return limit * (1.0 + _LOOSE) + _LOOSE


@functools.cache
def _all_pairs(n: int) -> tuple[_Index, _Index]:
    """Index arrays (i, j), i < j, of all pairs of n points, in increasing (i, j) order
    (read-only, cached per n)."""
    i, j = np.triu_indices(n, 1)
    i.flags.writeable = j.flags.writeable = False
    return i, j


def _near_pairs(z: _Points, limit: float) -> tuple[_Index, _Index]:
    """Index arrays (a, b), a < b, of the pairs of points at most ``limit`` [m] apart (with
    the candidate test's margin), in increasing (a, b) order."""
    i, j = _all_pairs(len(z))
    near = (np.abs(z[i] - z[j]) <= _loose(limit)).nonzero()[0]
    return i[near], j[near]


_NO_PAIR: _Index = np.zeros(0, dtype=np.intp)
_NO_PAIR.flags.writeable = False

#: Up to this many pairs, :func:`_alike_pairs` tests them one by one in plain Python (cheaper
#: than a dozen array operations); above it, over arrays.
_FEW_PAIRS = 24


def _alike_pairs(
    a: _Index, b: _Index, w: _Points, speed: NDArray[np.float64], cos_limit: float, pace: float
) -> tuple[_Index, _Index]:
    """The pairs (a[k], b[k]) of walkers whose velocities ``w`` may be alike: speeds within
    ``pace`` [m/s] and directions within the angle whose cosine is ``cos_limit`` (with the
    candidate test's margin)."""
    pace, cos_limit = _loose(pace), cos_limit - _LOOSE
    if len(a) > _FEW_PAIRS:
        sa, sb = speed[a], speed[b]
        alike = (np.abs(sa - sb) <= pace) & ((w[a] * w[b].conj()).real >= cos_limit * sa * sb)
        return a[alike], b[alike]
    ws, sp = w.tolist(), speed.tolist()
    keep = [
        k
        for k, (p, q) in enumerate(zip(a.tolist(), b.tolist(), strict=True))
        if abs(sp[p] - sp[q]) <= pace
        and (ws[p] * ws[q].conjugate()).real >= cos_limit * sp[p] * sp[q]
    ]
    if not keep:
        return _NO_PAIR, _NO_PAIR
    index = np.array(keep, dtype=np.intp)
    return a[index], b[index]


def _candidates(a: _Index, b: _Index, key: _Key) -> tuple[list[int], _Index, _Index]:
    """The pairs that may link, (a[k], b[k]): their people ``nodes`` in the order of ``key``
    (id order), and the pairs as index arrays (i, j) into ``nodes``, i < j, in increasing
    (i, j) order: the order in which the search meets them when it runs over all people sorted
    by id (docs/groups.md section 4)."""
    if len(a) == 0:
        return [], a, b
    a_list, b_list = a.tolist(), b.tolist()
    nodes = sorted(set(a_list) | set(b_list), key=key)
    rank = {node: position for position, node in enumerate(nodes)}
    pairs = sorted(
        (min(rank[p], rank[q]), max(rank[p], rank[q])) for p, q in zip(a_list, b_list, strict=True)
    )
    i = np.array([p for p, _ in pairs], dtype=np.intp)
    j = np.array([q for _, q in pairs], dtype=np.intp)
    return nodes, i, j


def _found(nodes: list[int], found: list[_Found]) -> list[_Found]:
    """``found``, its member indices into ``nodes`` mapped to the people of ``nodes``."""
    return [([nodes[m] for m in members], centre, radius) for members, centre, radius in found]


def _on_segment(point: _Points, end: _Points, r: float) -> NDArray[np.bool_]:
    """Whether each ``point`` lies within ``r`` [m] of the segment from 0 to ``end``."""
    t = np.clip((point * end.conj()).real / np.maximum(np.abs(end) ** 2, 1e-24), 0.0, 1.0)
    return np.abs(point - t * end) < r


def _segment_distance(point: complex, end: complex) -> float:
    """Distance [m] from ``point`` to the segment from 0 to ``end``."""
    length2 = end.real * end.real + end.imag * end.imag
    t = max(0.0, min(1.0, (point * end.conjugate()).real / length2)) if length2 > 0.0 else 0.0
    return abs(point - t * end)


# --- the graph search (docs/groups.md section 4) -----------------------------------------------


def _components(neighbours: Sequence[list[int]], nodes: Iterable[int]) -> list[list[int]]:
    """Connected components (of two or more nodes) of the graph with adjacency lists
    ``neighbours`` restricted to ``nodes``, each in increasing order, listed by their smallest
    node (a depth-first search from each node in increasing order)."""
    inside = set(nodes)
    seen: set[int] = set()
    parts = []
    for start in sorted(inside):
        if start in seen:
            continue
        seen.add(start)
        part, stack = [start], [start]
        while stack:
            for other in neighbours[stack.pop()]:
                if other in inside and other not in seen:
                    seen.add(other)
                    part.append(other)
                    stack.append(other)
        if len(part) >= 2:
            part.sort()
            parts.append(part)
    return parts


def _partition(n: int, i: _Index, j: _Index, check: _Check) -> list[_Found]:
    """Groups among ``n`` nodes from the pair graph with edges ``(i[k], j[k])``: each connected
    component that passes ``check``; one that fails drops its highest-scoring member (the first
    on a tie) until it passes or splits, and the dropped members are searched again among
    themselves. Every set searched is smaller than the one it came from, so this ends."""
    neighbours: list[list[int]] = [[] for _ in range(n)]
    for a, b in zip(i.tolist(), j.tolist(), strict=True):
        neighbours[a].append(b)
        neighbours[b].append(a)
    accepted: list[_Found] = []
    pending = deque(_components(neighbours, range(n)))
    while pending:
        component = pending.popleft()
        members = list(component)
        worst: list[int] = []  # dropped for their score
        loose: list[int] = []  # left without a link after a drop
        while True:
            passes, score, centre, radius = check(members)
            if passes:
                accepted.append((members, centre, radius))
                break
            worst.append(members.pop(score.index(max(score))))
            parts = _components(neighbours, members)
            if len(parts) == 1 and len(parts[0]) == len(members):
                continue
            pending.extend(parts)
            kept = {node for part in parts for node in part}
            loose += [node for node in members if node not in kept]
            break
        # At most len(component) - 1 members are dropped for their score.
        again = worst + loose if len(worst) + len(loose) < len(component) else worst
        if len(again) >= 2:
            pending.extend(_components(neighbours, again))
    accepted.sort(key=lambda item: item[0][0])
    return accepted


__all__ = [
    "DEFAULT_RULES",
    "GROUP_KINDS",
    "Group",
    "GroupKind",
    "GroupRules",
    "detect_groups",
    "find_groups",
    "o_space_regions",
]
