"""Compatibility with the authors' public code: ``ZoneCalculation.CalculateZone`` (GRIZoD-HRI).

:func:`calculate_zone` returns the same ``(speed, closest_distance)`` as the original for the same
tracked objects, quirks included (docs/model.md section 7). It is for users migrating from that code
and for comparing against it; the library's own model is :func:`~safety_filter.proxemics.
speed_limit`, which follows the paper instead. Differences from the paper, kept on purpose here:

- the ZED camera frame (RIGHT_HANDED_Y_UP): only x and z are used, the field is evaluated at
  (x, -z), phi is 1.618, robot_size 0.2 m, and the amplitude is ``1 + v`` instead of the robot's
  maximum speed;
- a bounding box whose first corner lies farther than 0.45 m from the centroid (ground plane)
  raises the minimum safety distance for that object *and every later object* of the call;
- the output is not the minimum over people: an object that is not slower than the running minimum
  resets the output to that minimum, which also overrides an earlier "inside a safety zone" stop;
- the closest distance starts at 10 m, so objects 10 m or farther never count (and with none closer
  the returned distance is 0); with no objects the result is (0, 0).

Each object needs ``position`` and ``velocity`` (x, y, z) [m, m/s], ``bounding_box`` (a possibly
empty list of (x, y, z) corners [m]) and ``tracking_state`` whose ``.name`` (or the value itself,
if a string) is "TERMINATE" for objects to skip.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from ..exceptions import InvalidInputError

#: The reference implementation's constants.
PHI = 1.618
SIGMA_0 = 1.4  # [m]
F_VEL_X = 0.2
F_VEL_Y = 1.0
A0 = 1.0  # [m/s]
T1 = 0.15  # [s]
T2 = 1.0  # [s]
DEFAULT_SAFETY_DISTANCE = 0.45  # [m]
ROBOT_SIZE = 0.2  # [m]
START_CLOSEST = 10.0  # [m]
START_SPEED = 1.0  # [m/s]


def _point(where: str, value: Any) -> tuple[float, float, float]:
    try:
        x, y, z = (float(value[i]) for i in range(3))
    except (TypeError, ValueError, IndexError, KeyError) as err:
        raise InvalidInputError(where, f"expected (x, y, z), got {value!r}") from err
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise InvalidInputError(where, "must be finite")
    return x, y, z


def _objects(objects: Any) -> list[Any]:
    items = getattr(objects, "extendedObjectsList", objects)
    if not isinstance(items, Iterable):
        raise InvalidInputError(
            "objects", "expected a list of tracked objects or .extendedObjectsList"
        )
    return list(items)


def calculate_zone(objects: Any, *, annotate: bool = False) -> tuple[float, float]:
    """The reference ``CalculateZone``: ``(speed [m/s], closest distance [m])``.

    Args:
        objects: tracked objects (see the module docstring), or an object holding them in
            ``.extendedObjectsList``.
        annotate: also store on each processed object what the original stores: ``safety_zone``
            [m], ``zone_a`` / ``zone_b`` (the five boundaries along / across the motion [m]) and
            ``bodyMovementAngle`` [deg]. Off by default: the objects are left untouched.
    Raises:
        InvalidInputError: a missing or non-finite field, named as ``objects[i].field``.
    """
    min_safety = DEFAULT_SAFETY_DISTANCE + ROBOT_SIZE
    closest_so_far, closest = START_CLOSEST, 0.0
    running_min, output = START_SPEED, 0.0
    for index, item in enumerate(_objects(objects)):
        where = f"objects[{index}]"
        try:
            state = item.tracking_state
            position, velocity, box = item.position, item.velocity, item.bounding_box
        except AttributeError as err:
            raise InvalidInputError(where, f"not a tracked object: {err}") from err
        if getattr(state, "name", state) == "TERMINATE":
            continue
        x, _, z = _point(f"{where}.position", position)
        vx, _, vz = _point(f"{where}.velocity", velocity)
        v = math.sqrt(vx**2 + vz**2)
        distance = math.sqrt(x**2 + z**2)
        px, py = x, -z

        if len(box) > 0:
            cx, _, cz = _point(f"{where}.bounding_box[0]", box[0])
            r_bbox = math.sqrt((cx - x) ** 2 + (cz - z) ** 2)
            if r_bbox > DEFAULT_SAFETY_DISTANCE:
                min_safety = r_bbox + ROBOT_SIZE  # carried over to later objects
        safety_zone = v * (T1 + T2) + min_safety

        # Heading: degrees and back as the original does, so the result matches to the last bit.
        motion_deg = math.degrees(math.atan2(vz, vx))
        theta_g = math.radians(motion_deg + 90.0)
        if abs(theta_g) < math.pi / 2:
            f_head = float(np.interp(abs(theta_g), [0.0, math.pi / 2], [F_VEL_X, F_VEL_Y]))
            sigma_y = SIGMA_0 + v * F_VEL_Y * f_head
        else:
            sigma_y = SIGMA_0 + v * F_VEL_Y
        sigma_x = SIGMA_0 + v * F_VEL_X

        amplitude = A0 + v
        c, s = np.cos(theta_g), np.sin(theta_g)
        term1 = (px * c + py * s) ** 2 / (2 * sigma_x**2)
        term2 = (-px * s + py * c) ** 2 / (2 * sigma_y**2)
        speed = float(amplitude - amplitude * np.exp(-(term1 + term2)))

        if speed < running_min:
            running_min = output = speed
        else:
            output = running_min
        if distance < closest_so_far:
            closest_so_far = closest = distance
            if closest <= safety_zone:
                output = 0.0

        if annotate:
            along = v * F_VEL_Y * (T1 + T2) + min_safety
            across = v * F_VEL_X * (T1 + T2) + min_safety
            item.safety_zone = safety_zone
            item.zone_a = [along * PHI**i for i in range(5)]
            item.zone_b = [across * PHI**i for i in range(5)]
            item.bodyMovementAngle = motion_deg
    return output, closest


__all__ = ["calculate_zone"]
