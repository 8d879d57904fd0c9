"""The CalculateZone-compatible function on hand-worked cases (docs/model.md section 7).

Conventions of the reference: ZED frame, only x and z used; the field is evaluated at (x, -z);
sigma_0 = 1.4, so for a still person 2 sigma^2 = 3.92 and A = 1; still people have
theta_g = atan2(0, 0) + pi/2 = pi/2 (the "else" branch); safety zone = v * 1.15 + 0.65.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from safety_filter.exceptions import InvalidInputError
from safety_filter.proxemics.reference import calculate_zone


def obj(position, velocity=(0.0, 0.0, 0.0), box=(), state="OK"):
    return SimpleNamespace(
        position=position,
        velocity=velocity,
        bounding_box=list(box),
        tracking_state=SimpleNamespace(name=state),
    )


def still_speed(x, z):
    # theta_g = pi/2: c = 0, s = 1 -> term1 = z^2 / 3.92, term2 = x^2 / 3.92.
    return 1.0 - math.exp(-(x**2 + z**2) / 3.92)


def test_empty_and_all_terminated():
    assert calculate_zone([]) == (0, 0)
    assert calculate_zone([obj((0, 0, 1.0), state="TERMINATE")]) == (0, 0)
    assert calculate_zone(SimpleNamespace(extendedObjectsList=[])) == (0, 0)


def test_single_still_person():
    # (0, 0, 2): distance 2 > 0.65; speed = 1 - exp(-4 / 3.92) = 1 - 0.360448 = 0.639552.
    speed, closest = calculate_zone([obj((0.0, 0.0, 2.0))])
    assert speed == pytest.approx(0.639552211402179, rel=1e-12)
    assert closest == 2.0


def test_wrapper_object_and_string_state():
    wrapped = SimpleNamespace(extendedObjectsList=[obj((0.0, 0.0, 2.0))])
    assert calculate_zone(wrapped) == calculate_zone([obj((0.0, 0.0, 2.0))])
    plain = obj((0.0, 0.0, 2.0))
    plain.tracking_state = "OK"
    assert calculate_zone([plain]) == calculate_zone([obj((0.0, 0.0, 2.0))])


def test_inside_safety_zone_stops():
    # (0.3, 0, 0.4): distance 0.5 <= 0.65 -> 0, although the field gives 1 - exp(-0.25/3.92).
    assert calculate_zone([obj((0.3, 0.0, 0.4))]) == (0.0, 0.5)


def test_terminated_objects_are_skipped():
    close_but_terminated = obj((0.0, 0.0, 0.3), state="TERMINATE")
    speed, closest = calculate_zone([close_but_terminated, obj((0.0, 0.0, 2.0))])
    assert (speed, closest) == calculate_zone([obj((0.0, 0.0, 2.0))])


def test_bounding_box_carries_over_to_later_objects():
    # Object 1 at (0, 0, 5) with first corner (0.6, 1.0, 5.0): r_bbox = 0.6 > 0.45 ->
    # min_safety = 0.6 + 0.2 = 0.8 from now on. Object 2 at (0, 0, 0.7), no box: its safety zone
    # is 0.8 (carried over), 0.7 <= 0.8 -> output 0.
    boxed = obj((0.0, 0.0, 5.0), box=[(0.6, 1.0, 5.0), (-0.6, 1.0, 5.0)])
    near = obj((0.0, 0.0, 0.7))
    assert calculate_zone([boxed, near]) == (0.0, 0.7)
    # Alone (or before the boxed one) it keeps 0.65: 0.7 > 0.65, speed = 1 - exp(-0.49/3.92).
    alone = calculate_zone([near])
    assert alone[0] == pytest.approx(0.11750309741540454, rel=1e-12)
    assert calculate_zone([near, boxed]) == alone


def test_small_or_empty_bounding_box_keeps_default():
    # Corner 0.3 m from the centroid: not above 0.45, the default stays; an empty box is ignored.
    small = obj((0.0, 0.0, 0.6), box=[(0.3, 0.0, 0.6)])
    assert calculate_zone([small]) == (0.0, 0.6)  # 0.6 <= 0.65
    out = calculate_zone([obj((0.0, 0.0, 0.7), box=[])])
    assert out[0] == pytest.approx(0.11750309741540454, rel=1e-12)


def test_later_object_overrides_an_earlier_stop():
    # Object 1 at (0, 0, 0.5): inside (0.5 <= 0.65) -> output 0, running minimum
    # 1 - exp(-0.25/3.92) = 0.061784. Object 2 at (0, 0, 3): 1 - exp(-9/3.92) = 0.899 is not below
    # the running minimum -> output reset to 0.061784; 3 is not closer than 0.5.
    speed, closest = calculate_zone([obj((0.0, 0.0, 0.5)), obj((0.0, 0.0, 3.0))])
    assert speed == pytest.approx(0.06178440428089216, rel=1e-12)
    assert closest == 0.5


def test_far_objects_never_count_as_closest():
    # (0, 0, 12): field 1 - exp(-144/3.92) = 1 - 1.1e-16 (just below the start 1.0, so it is the
    # output); 12 >= 10 -> the closest distance stays 0. At (0, 0, 30) the field rounds to 1.0,
    # not below the start: the output is the start value 1.0.
    assert calculate_zone([obj((0.0, 0.0, 12.0))]) == (1.0 - math.exp(-144 / 3.92), 0.0)
    assert calculate_zone([obj((0.0, 0.0, 30.0))]) == (1.0, 0.0)


def test_moving_person_heading_interpolation():
    # velocity (0.6, 0, -0.8): v = 1, theta_g = atan2(-0.8, 0.6) + pi/2 = 0.643501 rad
    # (|theta_g| < pi/2): f_head = 0.2 + 0.8 * 0.643501 / (pi/2) = 0.527732,
    # sigma_y = 1.4 + 1 * 1 * f_head = 1.927732, sigma_x = 1.4 + 0.2 = 1.6, A = 1 + v = 2.
    # At (0, 0, 1.9): point (0, -1.9), c = 0.8, s = 0.6:
    # term1 = (-1.9 * 0.6)^2 / (2 * 1.6^2) = 1.2996 / 5.12 = 0.253828
    # term2 = (-1.9 * 0.8)^2 / (2 * 1.927732^2) = 2.3104 / 7.432305 = 0.310859
    # speed = 2 - 2 exp(-0.564687) = 2 - 2 * 0.568538 = 0.862924; distance 1.9 > 1.15 + 0.65.
    theta_g = math.atan2(-0.8, 0.6) + math.pi / 2
    f_head = 0.2 + 0.8 * theta_g / (math.pi / 2)
    sigma_y, sigma_x = 1.4 + f_head, 1.6
    exponent = (1.9 * 0.6) ** 2 / (2 * sigma_x**2) + (1.9 * 0.8) ** 2 / (2 * sigma_y**2)
    expected = 2.0 - 2.0 * math.exp(-exponent)
    speed, closest = calculate_zone([obj((0.0, 0.0, 1.9), velocity=(0.6, 0.0, -0.8))])
    assert expected == pytest.approx(0.862924, abs=1e-6)
    assert speed == pytest.approx(expected, rel=1e-12)
    assert closest == pytest.approx(1.9)
    # The same person 0.1 m closer is inside its 1.8 m safety zone.
    assert calculate_zone([obj((0.0, 0.0, 1.75), velocity=(0.6, 0.0, -0.8))])[0] == 0.0


def test_amplitude_grows_with_speed_above_the_start_value():
    # velocity (0, 0, -1): theta_g = 0, f_head = 0.2 -> sigma_x = sigma_y = 1.6, A = 2.
    # At (1, 0, 2): exponent = (1 + 4) / 5.12 = 0.9765625, field = 2 - 2 * 0.376611 = 1.2468,
    # which is not below the start 1.0 -> the output is 1.0 (the paper's field would cap at A0).
    speed, closest = calculate_zone([obj((1.0, 0.0, 2.0), velocity=(0.0, 0.0, -1.0))])
    assert speed == 1.0
    assert closest == pytest.approx(math.sqrt(5.0))


def test_annotate_writes_the_reference_attributes():
    person = obj((0.0, 0.0, 2.0), velocity=(0.0, 0.0, -1.0))
    calculate_zone([person])
    assert not hasattr(person, "safety_zone")
    calculate_zone([person], annotate=True)
    # along: 1 * 1.0 * 1.15 + 0.65 = 1.8; across: 1 * 0.2 * 1.15 + 0.65 = 0.88; phi = 1.618.
    assert person.safety_zone == pytest.approx(1.8)
    assert person.zone_a == pytest.approx([1.8 * 1.618**i for i in range(5)])
    assert person.zone_b == pytest.approx([0.88 * 1.618**i for i in range(5)])
    assert person.bodyMovementAngle == pytest.approx(-90.0)


def test_bad_objects_raise_naming_the_field():
    with pytest.raises(InvalidInputError) as info:
        calculate_zone([obj((0.0, 0.0, 2.0)), obj((math.nan, 0.0, 1.0))])
    assert info.value.field == "objects[1].position"
    with pytest.raises(InvalidInputError) as info:
        calculate_zone([obj((0.0, 0.0, 2.0), velocity=(0.0, math.inf))])
    assert info.value.field == "objects[0].velocity"
    with pytest.raises(InvalidInputError) as info:
        calculate_zone([SimpleNamespace(position=(0, 0, 1))])
    assert info.value.field == "objects[0]"
    with pytest.raises(InvalidInputError):
        calculate_zone(42)
