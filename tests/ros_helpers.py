"""Helpers of the ROS tests: small rosbag2 bags written with rosbags, plain message stand-ins."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace as NS

import numpy as np

from safety_filter.ros import bags


def stamp(t: float) -> NS:
    sec = math.floor(t)
    return NS(sec=sec, nanosec=round((t - sec) * 1e9))


def header(t: float, frame: str = "odom") -> NS:
    return NS(stamp=stamp(t), frame_id=frame)


def vector(x=0.0, y=0.0, z=0.0) -> NS:
    return NS(x=x, y=y, z=z)


def twist(vx=0.0, vy=0.0, wz=0.0) -> NS:
    return NS(linear=vector(vx, vy), angular=vector(z=wz))


def odometry(x=0.0, y=0.0, yaw=0.0, vx=0.0, wz=0.0, t=0.0, frame="odom", child="base_link"):
    orientation = NS(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
    return NS(
        header=header(t, frame),
        child_frame_id=child,
        pose=NS(pose=NS(position=vector(x, y), orientation=orientation)),
        twist=NS(twist=twist(vx, 0.0, wz)),
    )


def person(name, x, y, vx=0.0, vy=0.0, tags=None) -> NS:
    tags = tags or {}
    return NS(
        name=name,
        position=vector(x, y),
        velocity=vector(vx, vy),
        reliability=1.0,
        tagnames=list(tags),
        tags=list(tags.values()),
    )


def people(entries, t=0.0, frame="odom") -> NS:
    return NS(header=header(t, frame), people=list(entries))


def write_approach_bag(
    path: Path,
    storage: str,
    *,
    duration: float = 6.0,
    speed: float = 0.8,
    person_x: float = 4.0,
    people_gap: tuple[float, float] | None = None,
    stamped: bool = False,
    extra_topic: bool = True,
) -> Path:
    """A recorded approach: the robot drives at ``speed`` [m/s] along x from 0 towards a person
    standing at ``person_x`` [m]; commands at 20 Hz on /cmd_vel_nav, odometry at 50 Hz on
    /odom, people at 10 Hz on /people (none during ``people_gap`` [s]), and a /chatter topic
    the replay must copy. Receive timestamps start at 1000 s."""
    store = bags.typestore()
    T = store.types
    start = 1000.0

    def time_msg(t):
        sec = math.floor(t)
        return T["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((t - sec) * 1e9))

    def head(t, frame):
        return T["std_msgs/msg/Header"](stamp=time_msg(t), frame_id=frame)

    def vec(x=0.0, y=0.0, z=0.0):
        return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)

    def point(x=0.0, y=0.0):
        return T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0)

    events = []
    for i in range(round(duration * 20)):
        t = i / 20
        tw = T["geometry_msgs/msg/Twist"](linear=vec(speed), angular=vec())
        if stamped:
            tw = T["geometry_msgs/msg/TwistStamped"](header=head(start + t, "base_link"), twist=tw)
        events.append((t, "/cmd_vel_nav", tw))
    for i in range(round(duration * 50)):
        t = i / 50
        cov = np.zeros(36)
        odom = T["nav_msgs/msg/Odometry"](
            header=head(start + t, "odom"),
            child_frame_id="base_link",
            pose=T["geometry_msgs/msg/PoseWithCovariance"](
                pose=T["geometry_msgs/msg/Pose"](
                    position=point(speed * t),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
                ),
                covariance=cov,
            ),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](linear=vec(speed), angular=vec()),
                covariance=cov,
            ),
        )
        events.append((t + 0.001, "/odom", odom))
    for i in range(round(duration * 10)):
        t = i / 10
        if people_gap and people_gap[0] <= t < people_gap[1]:
            continue
        tags = T["people_msgs/msg/Person"](
            name="alice",
            position=point(person_x),
            velocity=point(),
            reliability=1.0,
            tagnames=["height", "engaged"],
            tags=["1.70", "false"],
        )
        events.append(
            (t + 0.002, "/people", T["people_msgs/msg/People"](head(start + t, "odom"), [tags]))
        )
    if extra_topic:
        events += [(t, "/chatter", T["std_msgs/msg/String"](data=f"hello {t}")) for t in (0.5, 1.5)]
    events.sort(key=lambda event: event[0])
    with bags.writer(path, storage) as writer:
        connections = {}
        for _, topic, message in events:
            if topic not in connections:
                connections[topic] = writer.add_connection(
                    topic, message.__msgtype__, typestore=store
                )
        for t, topic, message in events:
            raw = store.serialize_cdr(message, message.__msgtype__)
            writer.write(connections[topic], round((start + t) * 1e9), raw)
    return path


def read_bag(path: Path) -> dict[str, list]:
    """Topic -> [(timestamp [ns], message)] of a bag."""
    rosbag2, _ = bags.rosbags()
    store = bags.typestore()
    out: dict[str, list] = {}
    with rosbag2.Reader(path) as reader:
        for connection, timestamp, raw in reader.messages():
            message = store.deserialize_cdr(raw, connection.msgtype)
            out.setdefault(connection.topic, []).append((timestamp, message))
    return out
