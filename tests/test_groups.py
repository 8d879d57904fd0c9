"""Group detection (safety_filter/groups.py, docs/groups.md): synthetic formations, invariances,
a seeded property test against an independent restatement of the rules, and ETH/UCY counts."""

from __future__ import annotations

import math
import os
import random
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from safety_filter.exceptions import ConfigError
from safety_filter.groups import (
    DEFAULT_RULES,
    Group,
    GroupRules,
    detect_groups,
    find_groups,
    o_space_regions,
)
from safety_filter.sim.scenarios import shared_pedestrian_dir
from safety_filter.sim.trajectories import read_tracks
from safety_filter.types import Person

ROOT = Path(__file__).resolve().parents[1]
R = DEFAULT_RULES.body_radius
ETH_UCY = ("biwi_hotel", "crowds_zara01", "crowds_zara02", "students001", "students003")


def standing(pid, x, y, heading):
    """A standing person at (x, y) [m] with body heading [rad] (None: unknown)."""
    return Person(pid, (x, y), (0.0, 0.0), heading)


def walker(pid, x, y, vx, vy):
    """A walking person at (x, y) [m] with velocity (vx, vy) [m/s]."""
    return Person(pid, (x, y), (vx, vy))


def circle(n, gap, *, centre=(0.0, 0.0), first_id=0):
    """n people on a circle, neighbours ``gap`` [m] apart, each facing the centre."""
    radius = gap / (2.0 * math.sin(math.pi / n))
    out = []
    for k in range(n):
        angle = 2.0 * math.pi * k / n
        x = centre[0] + radius * math.cos(angle)
        y = centre[1] + radius * math.sin(angle)
        out.append(standing(first_id + k, x, y, angle + math.pi))
    return out, radius


def members(groups: Sequence[Group]) -> list[tuple[str, tuple]]:
    return [(g.kind, g.members) for g in groups]


# --- edge cases ----------------------------------------------------------------------------------


def test_no_people_and_one_person_give_no_group():
    assert find_groups([]) == []
    assert find_groups([standing(1, 0.0, 0.0, 0.0)]) == []
    assert find_groups([walker(1, 0.0, 0.0, 1.0, 0.0)]) == []
    regions = o_space_regions([])
    assert regions.shape == (0, 3)
    assert regions.dtype == np.float64


# --- conversational groups (F-formations) --------------------------------------------------------


def test_vis_a_vis_pair_shares_the_o_space_between_them():
    (group,) = find_groups([standing(1, 0.0, 0.0, 0.0), standing(2, 1.4, 0.0, math.pi)])
    assert (group.kind, group.members) == ("conversation", (1, 2))
    assert group.centre == pytest.approx((0.7, 0.0))
    assert group.radius == pytest.approx(0.7 - R)
    assert group.velocity == (0.0, 0.0)


def test_l_shape_pair_is_a_group_with_the_centre_at_the_corner():
    (group,) = find_groups([standing(1, -0.7, 0.0, 0.0), standing(2, 0.0, -0.7, math.pi / 2)])
    assert (group.kind, group.members) == ("conversation", (1, 2))
    assert group.centre == pytest.approx((0.0, 0.0), abs=1e-12)
    assert group.radius == pytest.approx(0.7 - R)


def test_side_by_side_standing_pair_shares_the_space_in_front():
    (group,) = find_groups([standing(1, 0.0, 0.0, math.pi / 2), standing(2, 0.8, 0.0, math.pi / 2)])
    assert (group.kind, group.members) == ("conversation", (1, 2))
    assert group.centre == pytest.approx((0.4, DEFAULT_RULES.stride))
    assert group.radius == pytest.approx(math.hypot(0.4, DEFAULT_RULES.stride) - R)


@pytest.mark.parametrize("n", [3, 4, 5])
def test_circle_with_gaps_of_1_2_m_is_one_group_around_its_centre(n):
    people, radius = circle(n, 1.2, centre=(3.0, -2.0), first_id=10)
    (group,) = find_groups(people)
    assert (group.kind, group.members) == ("conversation", tuple(range(10, 10 + n)))
    assert group.centre == pytest.approx((3.0, -2.0), abs=1e-9)
    assert group.radius == pytest.approx(radius - R)


def test_a_circle_larger_than_the_stride_reach_is_not_found_whole():
    # Documented limit (docs/groups.md section 2): the votes of a circle of radius above
    # stride + max_stride_offset (1.3 m) lie too far from its centre.
    people, radius = circle(7, 1.2)
    assert radius > DEFAULT_RULES.stride + DEFAULT_RULES.max_stride_offset
    assert all(len(g.members) < 7 for g in find_groups(people))


@pytest.mark.parametrize(
    "people",
    [
        # back to back
        [standing(1, 0.0, 0.0, math.pi), standing(2, 0.5, 0.0, 0.0)],
        # facing each other, far apart
        [standing(1, 0.0, 0.0, 0.0), standing(2, 5.0, 0.0, math.pi)],
        # one behind the other, facing the same way (the front one hides the centre)
        [standing(1, 0.0, 0.0, math.pi / 2), standing(2, 0.0, 0.5, math.pi / 2)],
        [standing(1, 0.0, 0.0, math.pi / 2), standing(2, 0.0, 1.0, math.pi / 2)],
        # side by side but looking away from each other
        [standing(1, 0.0, 0.0, math.pi), standing(2, 0.8, 0.0, 0.0)],
        # close, but one looks away
        [standing(1, 0.0, 0.0, 0.0), standing(2, 1.4, 0.0, 0.0)],
    ],
    ids=["back-to-back", "far-apart", "queue-0.5m", "queue-1m", "looking-away", "one-away"],
)
def test_standing_pairs_that_are_not_f_formations(people):
    assert find_groups(people) == []


def test_standing_people_without_a_body_heading_are_never_in_a_conversation():
    # docs/groups.md section 2: without orientation there is no transactional point.
    people = [standing(1, 0.0, 0.0, None), standing(2, 1.0, 0.0, None)]
    assert find_groups(people) == []
    people = [standing(1, 0.0, 0.0, 0.0), standing(2, 1.4, 0.0, None)]
    assert find_groups(people) == []


def test_people_far_apart_form_no_group():
    people = [standing(k, 10.0 * k, 0.0, 0.3 * k) for k in range(5)]
    people += [walker(10 + k, 10.0 * k, 20.0, 1.0, 0.0) for k in range(5)]
    assert find_groups(people) == []


def test_two_facing_pairs_close_together_are_one_group_of_four():
    people = [
        standing(1, 0.0, 0.0, 0.0),
        standing(2, 1.4, 0.0, math.pi),
        standing(3, 0.0, 1.0, 0.0),
        standing(4, 1.4, 1.0, math.pi),
    ]
    (group,) = find_groups(people)
    assert group.members == (1, 2, 3, 4)
    assert group.centre == pytest.approx((0.7, 0.5))


def test_a_member_hidden_behind_another_is_dropped_from_the_group():
    # 1 faces 2 (a vis-a-vis pair) and 3 stands behind 2 facing 1: the pairs (1, 2) and (1, 3)
    # pass as pairs, but in the trio 2 blocks 3's view of the o-space; 3 is dropped.
    people = [standing(1, 0.0, 0.0, 0.0), standing(2, 1.4, 0.0, math.pi)]
    people.append(standing(3, 1.9, 0.0, math.pi))
    assert members(find_groups(people)) == [("conversation", (1, 2))]
    assert members(find_groups(people[::2])) == [("conversation", (1, 3))]


# --- walking groups ------------------------------------------------------------------------------


def test_walking_pair_side_by_side():
    (group,) = find_groups([walker(1, 0.0, 0.0, 1.2, 0.0), walker(2, 0.0, 0.7, 1.1, 0.05)])
    assert (group.kind, group.members) == ("walking", (1, 2))
    assert group.centre == pytest.approx((0.0, 0.35))
    assert group.radius == pytest.approx(0.35 - R)
    assert group.velocity == pytest.approx((1.15, 0.025))


def test_walking_triad_abreast_and_in_a_v():
    line = [walker(k, 0.0, 0.7 * k, 1.0, 0.0) for k in range(3)]
    assert members(find_groups(line)) == [("walking", (0, 1, 2))]
    v_shape = [walker(0, 0.0, 0.0, 1.0, 0.0), walker(1, -0.4, 0.7, 1.0, 0.0)]
    v_shape.append(walker(2, 0.0, 1.4, 1.0, 0.0))
    (group,) = find_groups(v_shape)
    assert group.members == (0, 1, 2)
    assert group.centre == pytest.approx((-0.4 / 3, 0.7))
    assert group.radius == pytest.approx(math.hypot(0.4 / 3, 0.7) - R)


def test_walking_in_file_is_a_group_only_when_closer_than_max_along_offset():
    # docs/groups.md section 3: one behind the other at a normal following distance is not a
    # group (strangers in a corridor look the same); closer than max_along_offset it is.
    assert find_groups([walker(1, 0.0, 0.0, 1.2, 0.0), walker(2, 1.2, 0.0, 1.2, 0.0)]) == []
    (group,) = find_groups([walker(1, 0.0, 0.0, 1.2, 0.0), walker(2, 0.6, 0.0, 1.2, 0.0)])
    assert group.kind == "walking"
    assert group.radius == pytest.approx(0.3 - R)


@pytest.mark.parametrize(
    "people",
    [
        [walker(1, 0.0, 0.0, 1.2, 0.0), walker(2, 0.0, 0.7, -1.2, 0.0)],  # opposite directions
        [walker(1, 0.0, 0.0, 1.2, 0.0), walker(2, 0.0, 0.7, 0.0, 1.2)],  # crossing
        [walker(1, 0.0, 0.0, 0.6, 0.0), walker(2, 0.0, 0.7, 1.5, 0.0)],  # speeds 0.9 m/s apart
        [walker(1, 0.0, 0.0, 1.2, 0.0), walker(2, 0.0, 2.0, 1.2, 0.0)],  # 2 m apart abreast
        [walker(1, 0.0, 0.0, 1.2, 0.0), standing(2, 0.0, 0.7, 0.0)],  # one walks, one stands
    ],
    ids=["opposite", "crossing", "speed", "wide", "mixed"],
)
def test_walking_pairs_that_are_not_groups(people):
    assert find_groups(people) == []


# --- mixed scenes, ordering, invariances ---------------------------------------------------------


def planted_crowd(seed: int = 3) -> tuple[list[Person], set[tuple[str, tuple]]]:
    """A trio in conversation and a walking pair amid 30 random people at least 3 m from them."""
    rng = np.random.default_rng(seed)
    trio, _ = circle(3, 1.2, centre=(5.0, 5.0), first_id=100)
    pair = [walker(200, 12.0, 4.0, 0.1, 1.3), walker(201, 12.7, 4.1, 0.1, 1.25)]
    planted = trio + pair
    noise: list[Person] = []
    while len(noise) < 30:
        x, y = rng.uniform(-5.0, 20.0, size=2)
        if min(math.hypot(x - p.position[0], y - p.position[1]) for p in planted) < 3.0:
            continue
        if rng.random() < 0.5:
            noise.append(standing(len(noise), x, y, rng.uniform(-math.pi, math.pi)))
        else:
            speed, angle = rng.uniform(0.5, 1.6), rng.uniform(-math.pi, math.pi)
            noise.append(walker(len(noise), x, y, speed * math.cos(angle), speed * math.sin(angle)))
    expected = {("conversation", (100, 101, 102)), ("walking", (200, 201))}
    return noise + planted, expected


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_crowd_with_two_planted_groups_amid_noise(seed):
    people, expected = planted_crowd(seed)
    found = set(members(find_groups(people)))
    assert expected <= found
    planted_ids = {pid for _, ids in expected for pid in ids}
    for _, ids in found - expected:  # groups the noise happens to form stay among the noise
        assert not planted_ids & set(ids)


def test_result_does_not_depend_on_the_order_of_the_input():
    people, _ = planted_crowd(2)
    square = circle(4, 1.2, centre=(-8.0, -8.0))[0]
    people += [replace(p, id=f"c{p.id}") for p in square]  # str ids sort after ints
    reference = find_groups(people)
    firsts = [g.members[0] for g in reference]
    assert firsts == sorted(firsts, key=lambda i: (isinstance(i, str), str(i).zfill(8)))
    assert isinstance(firsts[-1], str)
    shuffler = random.Random(0)
    for _ in range(10):
        shuffled = list(people)
        shuffler.shuffle(shuffled)
        assert find_groups(shuffled) == reference


def test_members_are_in_id_order_with_mixed_id_types():
    people = [standing("b", 1.4, 0.0, math.pi), standing(7, 0.0, 0.0, 0.0)]
    people += [walker("x", 5.0, 0.0, 1.0, 0.0), walker("a", 5.0, 0.7, 1.0, 0.0)]
    assert members(find_groups(people)) == [("conversation", (7, "b")), ("walking", ("a", "x"))]


def _moved(person: Person, angle: float, shift: tuple[float, float]) -> Person:
    c, s = math.cos(angle), math.sin(angle)
    (x, y), (vx, vy) = person.position, person.velocity
    heading = None if person.heading is None else person.heading + angle
    return replace(
        person,
        position=(c * x - s * y + shift[0], s * x + c * y + shift[1]),
        velocity=(c * vx - s * vy, s * vx + c * vy),
        heading=heading,
    )


@pytest.mark.parametrize(
    "angle, shift", [(0.7, (3.0, -4.0)), (-2.5, (-10.0, 25.0)), (math.pi, (0, 0))]
)
def test_result_is_invariant_to_a_rigid_motion_of_the_scene(angle, shift):
    people, _ = planted_crowd(4)
    reference = find_groups(people)
    moved = find_groups([_moved(p, angle, shift) for p in people])
    assert members(moved) == members(reference)
    c, s = math.cos(angle), math.sin(angle)
    for a, b in zip(reference, moved, strict=True):
        x, y = a.centre
        assert b.centre == pytest.approx((c * x - s * y + shift[0], s * x + c * y + shift[1]))
        assert b.radius == pytest.approx(a.radius)
        vx, vy = a.velocity
        assert b.velocity == pytest.approx((c * vx - s * vy, s * vx + c * vy), abs=1e-12)


def test_engaged_member_marks_the_group_and_regions_pack_the_discs():
    people = [standing(1, 0.0, 0.0, 0.0), replace(standing(2, 1.4, 0.0, math.pi), engaged=True)]
    people += [walker(3, 5.0, 0.0, 1.0, 0.0), walker(4, 5.0, 0.8, 1.0, 0.0)]
    groups = find_groups(people)
    assert [g.engaged for g in groups] == [True, False]
    regions = o_space_regions(groups)
    assert regions.shape == (2, 3)
    np.testing.assert_allclose(regions[0], [0.7, 0.0, 0.7 - R], atol=1e-12)
    np.testing.assert_allclose(regions[1], [5.0, 0.4, 0.4 - R], atol=1e-12)


def test_rules_reject_negative_and_non_finite_thresholds():
    with pytest.raises(ConfigError, match="stride"):
        GroupRules(stride=-0.1)
    with pytest.raises(ConfigError, match="walking_speed"):
        GroupRules(walking_speed=math.nan)
    with pytest.raises(ConfigError, match="walking_speed"):
        GroupRules(walking_speed=0.0)
    with pytest.raises(ConfigError, match="max_facing_error"):
        GroupRules(max_facing_error=4.0)
    with pytest.raises(ConfigError, match="body_radius"):
        GroupRules(body_radius=True)


def test_tighter_rules_find_fewer_groups():
    people, _ = planted_crowd(1)
    loose = find_groups(people)
    strict = find_groups(people, GroupRules(max_lateral_separation=0.5, max_stride_offset=0.1))
    assert len(strict) < len(loose)


# --- property test: every group found satisfies the rules, restated independently ---------------


def _sight_blocked(eye, target, body, radius) -> bool:
    """Whether a body (centre ``body``) of ``radius`` [m] touches the segment eye -> target."""
    eye, target, body = np.asarray(eye), np.asarray(target), np.asarray(body)
    seg = target - eye
    t = float(np.clip((body - eye) @ seg / max(seg @ seg, 1e-300), 0.0, 1.0))
    return float(np.linalg.norm(body - (eye + t * seg))) < radius


def _satisfies_rules(group: Group, people: dict, rules: GroupRules) -> bool:
    """The group rules of docs/groups.md restated plainly (one member at a time, no shortcuts)."""
    ps = [people[pid] for pid in group.members]
    pos = np.array([p.position for p in ps])
    if group.kind == "conversation":
        if any(p.heading is None or p.speed >= rules.walking_speed for p in ps):
            return False
        heads = np.array([[math.cos(p.heading), math.sin(p.heading)] for p in ps])
        votes = pos + rules.stride * heads
        centre = votes.mean(axis=0)
        if not np.allclose(group.centre, centre, atol=1e-9):
            return False
        to_centre = np.linalg.norm(centre - pos, axis=1)
        for k, p in enumerate(ps):
            if np.linalg.norm(votes[k] - centre) > rules.max_stride_offset + 1e-9:
                return False
            bearing = math.atan2(*(centre - pos[k])[::-1])
            if abs(math.remainder(bearing - p.heading, math.tau)) > rules.max_facing_error + 1e-9:
                return False
            for other in range(len(ps)):
                nearer = to_centre[other] < to_centre[k]
                if nearer and _sight_blocked(pos[k], centre, pos[other], rules.body_radius):
                    return False
        radius = to_centre.min() - rules.body_radius
        return radius > 0 and math.isclose(group.radius, radius, abs_tol=1e-9)
    if min(p.speed for p in ps) < rules.walking_speed:
        return False
    for a in ps:
        for b in ps:
            ha = math.atan2(a.velocity[1], a.velocity[0])
            hb = math.atan2(b.velocity[1], b.velocity[0])
            if abs(math.remainder(ha - hb, math.tau)) > rules.max_direction_difference + 1e-9:
                return False
            if abs(a.speed - b.speed) > rules.max_speed_difference + 1e-9:
                return False
    centre = pos.mean(axis=0)
    radius = max(np.linalg.norm(pos - centre, axis=1).max() - rules.body_radius, 0.0)
    if not (np.allclose(group.centre, centre, atol=1e-9) and math.isclose(group.radius, radius)):
        return False
    u = sum(np.divide(p.velocity, p.speed) for p in ps)
    u = u / np.linalg.norm(u)
    along = (pos - centre) @ u
    across = np.sort((pos - centre) @ np.array([-u[1], u[0]]))
    return bool(
        along.max() - along.min() <= rules.max_along_offset + 1e-9
        and np.all(np.diff(across) <= rules.max_lateral_separation + 1e-9)
    )


@pytest.mark.parametrize("seed", range(40))
def test_random_scenes_groups_obey_the_rules_and_partition_people(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 40))
    size = float(rng.uniform(2.0, 12.0))  # from packed to sparse
    people = []
    for k in range(n):
        x, y = rng.uniform(0.0, size, size=2)
        if rng.random() < 0.5:
            heading = None if rng.random() < 0.2 else float(rng.uniform(-math.pi, math.pi))
            people.append(standing(k, x, y, heading))
        else:
            angle = float(rng.normal(0.5, 0.4))  # a loose common direction
            speed = float(rng.uniform(0.3, 1.5))
            people.append(walker(k, x, y, speed * math.cos(angle), speed * math.sin(angle)))
    groups = find_groups(people)
    seen = [pid for g in groups for pid in g.members]
    assert len(seen) == len(set(seen))
    by_id = {p.id: p for p in people}
    for group in groups:
        assert len(group.members) >= 2
        assert list(group.members) == sorted(group.members)
        assert _satisfies_rules(group, by_id, DEFAULT_RULES), group


# --- equivalence: the candidate-pair search against the all-pairs search it replaced ------------


def _equivalence_scene(rng: np.random.Generator) -> tuple[list[Person], GroupRules]:
    """A seeded scene made to meet the rules' edges: planted pairs, circles and walking rows
    jittered around their thresholds, speeds near walking_speed, coordinates on a coarse grid
    (exact ties in distance and score), mixed id types in a shuffled order, and now and then
    other rules."""
    rules = DEFAULT_RULES
    if rng.random() < 0.3:
        rules = replace(
            rules,
            stride=float(rng.uniform(0.3, 1.2)),
            max_stride_offset=float(rng.uniform(0.1, 1.0)),
            max_member_distance=float(rng.uniform(0.5, 3.0)),
            max_lateral_separation=float(rng.uniform(0.3, 2.0)),
            max_along_offset=float(rng.uniform(0.2, 1.5)),
            max_direction_difference=float(rng.uniform(0.0, math.pi)),
        )
    size = float(rng.uniform(1.0, 10.0))
    grid = float(rng.choice([0.0, 0.05, 0.1, 0.25]))  # 0: no grid

    def snap(value: float) -> float:
        return round(value / grid) * grid if grid else value

    people: list[Person] = []
    for _ in range(int(rng.integers(0, 45))):
        x, y = snap(float(rng.uniform(0, size))), snap(float(rng.uniform(0, size)))
        kind = rng.random()
        if kind < 0.45:  # standing, often in a formation with the previous person
            heading = None if rng.random() < 0.1 else float(rng.uniform(-math.pi, math.pi))
            if people and rng.random() < 0.5 and heading is not None:
                px, py = people[-1].position
                gap = float(rng.choice([rules.max_member_distance, 2 * rules.stride, 1.2]))
                gap += float(rng.choice([0.0, 1e-12, -1e-12, float(rng.normal(0, 0.2))]))
                angle = float(rng.uniform(-math.pi, math.pi))
                x, y = px + gap * math.cos(angle), py + gap * math.sin(angle)
                heading = angle + math.pi + float(rng.normal(0, 0.3))
            speed = float(rng.choice([0.0, rules.walking_speed * (1 - 1e-12), 0.1]))
            people.append(Person(0, (x, y), (speed, 0.0), heading))
        else:  # walking, often abreast of the previous walker
            speed = float(rng.choice([rules.walking_speed, rng.uniform(0.3, 1.6)]))
            angle = float(rng.normal(0.4, 0.5))
            if people and rng.random() < 0.6:
                prev = people[-1]
                offset = complex(
                    float(rng.choice([rules.max_along_offset, rng.uniform(-1, 1)])),
                    float(rng.choice([rules.max_lateral_separation, rng.uniform(-1.5, 1.5)])),
                )
                direction = complex(math.cos(angle), math.sin(angle))
                at = complex(*prev.position) + offset * direction
                x, y = snap(at.real), snap(at.imag)
                speed = math.hypot(*prev.velocity) + float(
                    rng.choice([0.0, rules.max_speed_difference, float(rng.normal(0, 0.2))])
                )
                speed = max(speed, 0.0)
            people.append(Person(0, (x, y), (speed * math.cos(angle), speed * math.sin(angle))))
    ids: list[int | str] = [int(k) for k in rng.permutation(1000)[: len(people)]]
    if rng.random() < 0.3:
        ids = [f"p{k}" if k % 3 == 0 else k for k in ids]
    people = [replace(p, id=pid) for p, pid in zip(people, ids, strict=True)]
    rng.shuffle(people)  # type: ignore[arg-type]
    return people, rules


@pytest.mark.parametrize("chunk", range(8))
def test_candidate_search_equals_the_all_pairs_search(chunk):
    """find_groups (and detect_groups on strided column views, as the filter calls it, over all
    or some of the people) gives exactly the groups of the all-pairs search it replaced
    (tests/groups_oracle.py): the same members, and bit for bit the same centres, radii and
    velocities."""
    import groups_oracle

    rng = np.random.default_rng(1200 + chunk)
    with_groups = 0
    for _ in range(150):
        people, rules = _equivalence_scene(rng)
        expected = groups_oracle.find_groups(people, rules)
        assert find_groups(people, rules) == expected
        with_groups += bool(expected)
        rows = np.array(
            [(*p.position, *p.velocity, np.nan if p.heading is None else p.heading) for p in people]
        ).reshape(len(people), 5)
        z, w = rows[:, 0:2].view(complex)[:, 0], rows[:, 2:4].view(complex)[:, 0]
        if len(people) >= 2:
            assert detect_groups(z, w, rows[:, 4], people.__getitem__, rules) == expected
            among = rng.random(len(people)) < 0.7
            some = [p for p, keep in zip(people, among, strict=True) if keep]
            found = detect_groups(z, w, rows[:, 4], people.__getitem__, rules, among=among)
            assert found == groups_oracle.find_groups(some, rules)
    assert with_groups > 50  # the scenes do meet the rules


# --- ETH/UCY -------------------------------------------------------------------------------------


def _pedestrian_file(name: str) -> Path:
    directory = shared_pedestrian_dir()
    if directory is None or not (directory / f"{name}.txt").is_file():
        pytest.skip(f"ETH/UCY data not present ($SAFETY_FILTER_PEDESTRIANS/{name}.txt)")
    return directory / f"{name}.txt"


def eth_ucy_counts(path: Path, *, every: int = 1) -> dict[str, float]:
    """Groups per annotated frame (every ``every``-th) of an ETH/UCY file."""
    tracks = read_tracks(path)
    times = np.unique(np.concatenate([track.t for track in tracks.tracks]))[::every]
    walking = conversation = 0
    distinct: set[tuple] = set()
    for t in times:
        for group in find_groups(tracks.people(float(t))):
            walking += group.kind == "walking"
            conversation += group.kind == "conversation"
            distinct.add((group.kind, group.members))
    return {
        "frames": len(times),
        "walking_per_frame": walking / len(times),
        "conversation_per_frame": conversation / len(times),
        "distinct": len(distinct),
    }


def test_eth_ucy_walking_groups_are_found():
    counts = {}
    for name in ETH_UCY:
        counts[name] = eth_ucy_counts(_pedestrian_file(name), every=5)
    for name, row in counts.items():
        print(f"{name}: {row}")
        # The files carry no body orientation: no standing person can be in a conversation.
        assert row["conversation_per_frame"] == 0
        # Less than one group per two people at the densest (students001 has ~50 per frame).
        assert row["walking_per_frame"] < 25
    # Walking pairs are common in every scene (Moussaid et al. 2010); at least one scene has
    # many of them.
    assert max(row["walking_per_frame"] for row in counts.values()) > 1.0
    assert all(row["distinct"] > 5 for row in counts.values())


# --- the figure ----------------------------------------------------------------------------------


def test_the_figure_script_writes_a_png(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "groups.png"
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1", "PYTHONPATH": path}
    done = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "groups_figure.py"), str(out)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert out.is_file() and out.stat().st_size > 10_000


def test_the_benchmark_script_runs():
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    env = {k: v for k, v in os.environ.items() if k != "SAFETY_FILTER_PEDESTRIANS"}
    env["PYTHONPATH"] = path
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "groups.py"), "--samples", "2"],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert "| mixed-50 | 50 |" in done.stdout
