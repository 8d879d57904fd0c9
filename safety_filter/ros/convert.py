"""Message <-> library conversions, duck-typed: they read and fill attributes by their ROS names,
so rclpy messages and rosbags' deserialised messages both work (no ROS import here).

Frames follow REP-103/REP-105: odometry pose in the odom (world) frame, its twist in the child
(body) frame; commands in the body frame; people_msgs/People positions and velocities in the
message's header frame, on the ground plane (z ignored).

Person attributes from people_msgs/Person ``tagnames``/``tags`` (pairs, case-sensitive names):

- ``height``: body height [m] (the rubber-sheet model's cm are converted here);
- ``age``: [years];
- ``gender``: ``female`` or ``male``;
- ``engaged``: ``true``/``false`` (also ``1``/``0``): the person the robot is to approach;
- ``radius``: bounding-box radius [m];
- ``heading``: body orientation in the message's frame [rad].

Other tags are ignored. The person's ``name`` is the track id (an empty name gets ``#<index>``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from ..exceptions import InvalidInputError
from ..types import Command, Person, RobotState

#: A planar rigid transform (x [m], y [m], yaw [rad]) taking points of one frame into another.
Transform2D = tuple[float, float, float]

_TRUE = ("true", "1", "yes")
_FALSE = ("false", "0", "no")


def stamp_seconds(stamp) -> float:
    """builtin_interfaces/Time -> [s]."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def yaw_of(q) -> float:
    """Yaw [rad] of a geometry_msgs/Quaternion (rotation about z, REP-103)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def robot_state(odometry) -> RobotState:
    """nav_msgs/Odometry -> RobotState in the odometry's frame (twist rotated to that frame)."""
    pose = odometry.pose.pose
    yaw = yaw_of(pose.orientation)
    twist = odometry.twist.twist
    c, s = math.cos(yaw), math.sin(yaw)
    bx, by = twist.linear.x, twist.linear.y
    return RobotState(
        position=(pose.position.x, pose.position.y),
        yaw=yaw,
        velocity=(c * bx - s * by, s * bx + c * by),
        yaw_rate=twist.angular.z,
    )


def command_of(message, *, stamped: bool) -> Command:
    """geometry_msgs/Twist (or TwistStamped when ``stamped``) -> Command (body frame)."""
    twist = message.twist if stamped else message
    return Command(twist.linear.x, twist.linear.y, twist.angular.z)


def fill_twist(twist, command: Command) -> None:
    """Write ``command`` into a geometry_msgs/Twist (the other components set to 0)."""
    twist.linear.x, twist.linear.y, twist.linear.z = command.vx, command.vy, 0.0
    twist.angular.x, twist.angular.y, twist.angular.z = 0.0, 0.0, command.wz


def _tag_number(name: str, pid: str, text: str) -> float:
    where = f"person {pid!r} tag {name}"
    try:
        value = float(text)
    except ValueError as err:
        raise InvalidInputError(where, f"expected a number, got {text!r}") from err
    if not math.isfinite(value):
        raise InvalidInputError(where, f"must be finite, got {text!r}")
    return value


def person_attributes(pid: str, tagnames: Sequence[str], tags: Sequence[str]) -> dict:
    """Person keyword arguments from the ``tagnames``/``tags`` pairs (see the module docstring)."""
    if len(tagnames) != len(tags):
        raise InvalidInputError(
            f"person {pid!r} tags", f"{len(tagnames)} tagnames but {len(tags)} tags"
        )
    out: dict = {}
    for name, text in zip(tagnames, tags, strict=True):
        if name == "height":
            out["height_cm"] = 100.0 * _tag_number(name, pid, text)
        elif name in ("age", "radius", "heading"):
            out[name] = _tag_number(name, pid, text)
        elif name == "gender":
            out["gender"] = text.strip().lower()
        elif name == "engaged":
            flag = text.strip().lower()
            if flag not in _TRUE + _FALSE:
                raise InvalidInputError(
                    f"person {pid!r} tag engaged", f"expected true or false, got {text!r}"
                )
            out["engaged"] = flag in _TRUE
    return out


def people_of(message, transform: Transform2D | None = None) -> list[Person]:
    """people_msgs/People -> Persons, mapped by ``transform`` into the world frame when given.

    Raises InvalidInputError naming the person and field on a malformed entry.
    """
    x0, y0, turn = transform if transform is not None else (0.0, 0.0, 0.0)
    c, s = math.cos(turn), math.sin(turn)
    people = []
    for index, entry in enumerate(message.people):
        pid = entry.name or f"#{index}"
        extra = person_attributes(pid, list(entry.tagnames), list(entry.tags))
        if "heading" in extra:
            extra["heading"] = math.remainder(extra["heading"] + turn, math.tau)
        px, py = entry.position.x, entry.position.y
        vx, vy = entry.velocity.x, entry.velocity.y
        people.append(
            Person(
                pid,
                position=(x0 + c * px - s * py, y0 + s * px + c * py),
                velocity=(c * vx - s * vy, s * vx + c * vy),
                **extra,
            )
        )
    return people


def transform_of(translation, rotation) -> Transform2D:
    """A geometry_msgs/Transform's translation and rotation -> planar (x, y, yaw)."""
    return (translation.x, translation.y, yaw_of(rotation))


#: Looks up the transform from a frame (first argument) into the world frame at the message's
#: stamp [s] (second); returns None when it cannot.
TransformLookup = Callable[[str, float], Transform2D | None]


__all__ = [
    "Transform2D",
    "TransformLookup",
    "command_of",
    "fill_twist",
    "people_of",
    "person_attributes",
    "robot_state",
    "stamp_seconds",
    "transform_of",
    "yaw_of",
]
