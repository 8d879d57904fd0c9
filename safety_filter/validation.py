"""What one tick's input must be for the filter to use it (else: status "invalid_input").

The constructors of :class:`~.types.Command`, :class:`~.types.RobotState` and
:class:`~.types.Person` validate their fields, but a caller can change a frozen dataclass behind
their back, so :func:`tick_problem` checks every field the filter reads, every tick, and also
rejects values that are finite but meaningless (the bounds below, documented in the README):

- positions (robot and people) within :data:`MAX_COORDINATE` of the origin;
- yaw and headings within :data:`MAX_ANGLE` (beyond it the spacing of doubles exceeds 1e-6 rad
  and bearings lose their meaning);
- the robot's measured speed and yaw rate within :data:`MEASURED_SPEED_FACTOR` times the
  profile's largest command;
- people at most :data:`MAX_PERSON_SPEED` fast, radius at most :data:`MAX_PERSON_RADIUS`,
  height, age and gender within :data:`HEIGHT_RANGE_CM`, :data:`AGE_RANGE` and
  :data:`~.types.GENDERS`;
- the time ``t`` within :data:`MAX_TIME`, strictly increasing, and, once a tick had a time,
  every later tick has one (until :meth:`~.filter.SafetyFilter.reset`).
"""

from __future__ import annotations

import math
from numbers import Real

from .config import RobotProfile
from .types import GENDERS, Command, Person, RobotState

#: Largest |x|, |y| of a position [m] (the workspace bound).
MAX_COORDINATE = 1e6
#: Largest |yaw|, |heading| [rad]: 2^32, where the spacing of doubles is 9.5e-7 rad.
MAX_ANGLE = 2.0**32
#: The measured speed and yaw rate may exceed the profile's largest command by this factor [1].
MEASURED_SPEED_FACTOR = 10.0
#: Largest speed of a tracked person [m/s] (beyond any human's sprint).
MAX_PERSON_SPEED = 15.0
#: Largest bounding-box radius of a person [m].
MAX_PERSON_RADIUS = 5.0
#: Accepted body height [cm] and age [years].
HEIGHT_RANGE_CM = (0.0, 300.0)
AGE_RANGE = (0.0, 150.0)
#: Largest |t| [s] (the spacing of doubles there is 1.9e-6 s; Unix time is about 1.8e9 s).
MAX_TIME = 1e10


def _number(value: object, bound: float) -> bool:
    """``value`` is a finite real number (not a bool) with |value| <= bound."""
    if type(value) is float:  # the constructors' type: the fast path (NaN fails, inf - inf is NaN)
        return value - value == 0.0 and -bound <= value <= bound
    if isinstance(value, bool) or not isinstance(value, Real):
        return False
    try:
        number = float(value)
    except OverflowError:  # an int beyond any float
        return False
    return math.isfinite(number) and abs(number) <= bound


def _pair(value: object, bound: float) -> bool:
    return (
        type(value) is tuple
        and len(value) == 2
        and _number(value[0], bound)
        and _number(value[1], bound)
    )


def _optional(value: object, low: float, high: float) -> bool:
    if value is None:
        return True
    return _number(value, math.inf) and low <= float(value) <= high  # type: ignore[arg-type]


def _robot_problem(robot: object, profile: RobotProfile) -> str:
    if not isinstance(robot, RobotState):
        return f"robot: expected a RobotState, got {type(robot).__name__}"
    if not _pair(robot.position, MAX_COORDINATE):
        return f"robot.position: expected finite (x, y) within {MAX_COORDINATE:g} m"
    if not _number(robot.yaw, MAX_ANGLE):
        return f"robot.yaw: expected a finite angle within {MAX_ANGLE:g} rad"
    speed_limit = MEASURED_SPEED_FACTOR * profile.max_speed
    if not _pair(robot.velocity, speed_limit) or math.hypot(*robot.velocity) > speed_limit:
        return (
            f"robot.velocity: expected a finite measured speed within {speed_limit:g} m/s "
            f"({MEASURED_SPEED_FACTOR:g}x the robot's largest)"
        )
    yaw_limit = MEASURED_SPEED_FACTOR * profile.max_yaw_rate
    if not _number(robot.yaw_rate, yaw_limit):
        return f"robot.yaw_rate: expected a finite yaw rate within {yaw_limit:g} rad/s"
    return ""


def _plainly_usable(person: Person) -> bool:
    """The fast path: every field of the types the constructor gives, within the bounds."""
    position, velocity, heading, radius = (
        person.position,
        person.velocity,
        person.heading,
        person.radius,
    )
    if not (type(position) is tuple and type(velocity) is tuple):
        return False
    if not (len(position) == 2 and len(velocity) == 2):
        return False
    x, y = position
    vx, vy = velocity
    if not (type(x) is float and type(y) is float and type(vx) is float and type(vy) is float):
        return False
    height, age, gender = person.height_cm, person.age, person.gender
    return (
        -MAX_COORDINATE <= x <= MAX_COORDINATE
        and -MAX_COORDINATE <= y <= MAX_COORDINATE
        and vx * vx + vy * vy <= MAX_PERSON_SPEED * MAX_PERSON_SPEED
        and (heading is None or (type(heading) is float and -MAX_ANGLE <= heading <= MAX_ANGLE))
        and (radius is None or (type(radius) is float and 0.0 <= radius <= MAX_PERSON_RADIUS))
        and (
            height is None
            or (type(height) is float and HEIGHT_RANGE_CM[0] <= height <= HEIGHT_RANGE_CM[1])
        )
        and (age is None or (type(age) is float and AGE_RANGE[0] <= age <= AGE_RANGE[1]))
        and (gender is None or gender in GENDERS)
        and person.engaged.__class__ is bool
    )


def _person_problem(person: Person) -> str:
    """The first unusable field of ``person`` ("" when usable)."""
    if not _pair(person.position, MAX_COORDINATE):
        return f"position: expected finite (x, y) within {MAX_COORDINATE:g} m"
    if not _pair(person.velocity, MAX_PERSON_SPEED) or person.speed > MAX_PERSON_SPEED:
        return f"velocity: expected a finite speed within {MAX_PERSON_SPEED:g} m/s"
    if person.heading is not None and not _number(person.heading, MAX_ANGLE):
        return f"heading: expected None or a finite angle within {MAX_ANGLE:g} rad"
    if not _optional(person.radius, 0.0, MAX_PERSON_RADIUS):
        return f"radius: expected None or a number in [0, {MAX_PERSON_RADIUS:g}] m"
    if not _optional(person.height_cm, *HEIGHT_RANGE_CM):
        return "height_cm: expected None or a number in [{:g}, {:g}] cm".format(*HEIGHT_RANGE_CM)
    if not _optional(person.age, *AGE_RANGE):
        return "age: expected None or a number in [{:g}, {:g}] years".format(*AGE_RANGE)
    if person.gender is not None and (
        type(person.gender) is not str or person.gender not in GENDERS
    ):
        return f"gender: expected None or one of {GENDERS}"
    if person.engaged.__class__ is not bool:
        return "engaged: expected a bool"
    return ""


def tick_problem(
    nominal: object,
    robot: object,
    people: object,
    t: object,
    last_t: float | None,
    profile: RobotProfile,
) -> str:
    """ "" when one tick's inputs are usable, else the reason naming the field.

    ``last_t`` is the previous accepted tick's time (None: no tick had a time yet).
    """
    if not isinstance(nominal, Command):
        return f"nominal: expected a Command, got {type(nominal).__name__}"
    for axis in ("vx", "vy", "wz"):
        if not _number(getattr(nominal, axis, None), math.inf):
            return f"nominal.{axis}: expected a finite number"
    if profile.kinematics == "unicycle" and nominal.vy != 0.0:
        return f"nominal.vy: {nominal.vy} but {profile.name} cannot move sideways"
    problem = _robot_problem(robot, profile)
    if problem:
        return problem
    if t is None:
        if last_t is not None:
            return f"t: None after timed ticks (last t = {last_t}); give every tick a time"
    elif not _number(t, MAX_TIME):
        return f"t: expected a finite time within {MAX_TIME:g} s, got {t!r}"
    elif last_t is not None and float(t) <= last_t:  # type: ignore[arg-type]
        return f"t: time must increase (got {t} after {last_t})"
    if not isinstance(people, (list, tuple)):
        return f"people: expected a list of Person, got {type(people).__name__}"
    ids: set = set()
    for index, person in enumerate(people):
        if not isinstance(person, Person):
            return f"people[{index}]: expected a Person, got {type(person).__name__}"
        pid = person.id
        if pid.__class__ not in (int, str):  # bool (a subclass of int) is not an id
            return f"people[{index}].id: invalid id {pid!r}"
        if pid in ids:
            return f"people[{index}].id: duplicate id {pid!r}"
        ids.add(pid)
        problem = "" if _plainly_usable(person) else _person_problem(person)
        if problem:
            return f"people[{index}].{problem} (id {pid!r})"
    return ""


__all__ = [
    "AGE_RANGE",
    "HEIGHT_RANGE_CM",
    "MAX_ANGLE",
    "MAX_COORDINATE",
    "MAX_PERSON_RADIUS",
    "MAX_PERSON_SPEED",
    "MAX_TIME",
    "MEASURED_SPEED_FACTOR",
    "tick_problem",
]
