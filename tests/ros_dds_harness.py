"""Closed loop over real DDS: fake planner, tracker and base around the ``safety-filter ros``
node, run by tests/test_ros_dds.py inside a network namespace (loopback only).

Usage: ``python ros_dds_harness.py OUT_DIR [RUN ...]`` -> OUT_DIR/result.json. Every time is on the
machine's monotonic clock (shared by the node's process) unless named wall.

Run 1 (Twist, one person): free driving; stale odometry; stale tracks; planner silence; then
an engaged person walks 4 m towards the robot at 0.8 m/s and stops, the planner driving at
0.8 m/s towards them. Run 2 (TwistStamped, 20 people standing near the path, the output
remapped with --ros-args): latency of each output message (its stamp is the input's) and
output rate. Run 1 ends the node with SIGTERM, run 2 with SIGINT (driving at 0.3 m/s): each
time the node's last command must be a zero one.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from people_msgs.msg import People, Person
from rclpy.node import Node
from std_msgs.msg import String

SOURCE_TIMEOUT = 0.5
STOP_PUB_TIMEOUT = 1.0
RATE = 20.0


class World(Node):
    """The fake planner (20 Hz), tracker (20 Hz) and base (50 Hz, integrates the node's output
    exactly and publishes odometry)."""

    def __init__(self, stamped: bool, out_topic: str = "cmd_vel") -> None:
        super().__init__("world")
        self.stamped = stamped
        self.x = self.y = self.yaw = 0.0
        self.v = self.w = 0.0
        self.nominal = 0.5
        self.planner_on = self.odom_on = self.tracker_on = True
        self.people = lambda t: []  # t -> [(name, x, y, vx, vy, tags)]
        self.last = {"odom": 0.0, "people": 0.0, "cmd": 0.0, "out": 0.0}
        self.outputs: list[tuple[float, float, float]] = []  # (t, vx, wall latency or nan)
        self.states: list[tuple[float, str]] = []
        self.diagnostics: dict = {}
        self.tick_times: list[float] = []
        self.input_ages: list[float] = []  # the planner command's age at each tick [s]
        cmd_type = TwistStamped if stamped else Twist
        self.cmd_pub = self.create_publisher(cmd_type, "cmd_vel_nav", 10)
        self.odom_pub = self.create_publisher(Odometry, "odom", 10)
        self.people_pub = self.create_publisher(People, "people", 10)
        self.create_subscription(cmd_type, out_topic, self._on_out, 1)  # the newest only
        self.create_subscription(String, "safety_filter_state", self._on_state, 10)
        self.create_subscription(DiagnosticArray, "diagnostics", self._on_diag, 10)
        self.create_timer(0.02, self._base)
        self.create_timer(0.05, self._planner)
        self.create_timer(0.05, self._tracker)
        self._last_base = time.monotonic()

    # --- fakes ---------------------------------------------------------------------------------
    def _base(self) -> None:
        now = time.monotonic()
        dt, self._last_base = now - self._last_base, now
        self.x += self.v * math.cos(self.yaw) * dt
        self.y += self.v * math.sin(self.yaw) * dt
        self.yaw += self.w * dt
        if not self.odom_on:
            return
        odom = Odometry()
        odom.header.stamp = self.get_clock().now().to_msg()
        odom.header.frame_id, odom.child_frame_id = "odom", "base_link"
        odom.pose.pose.position.x, odom.pose.pose.position.y = self.x, self.y
        odom.pose.pose.orientation.z = math.sin(self.yaw / 2)
        odom.pose.pose.orientation.w = math.cos(self.yaw / 2)
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = self.v, self.w
        self.odom_pub.publish(odom)
        self.last["odom"] = now

    def _planner(self) -> None:
        if not self.planner_on:
            return
        twist = Twist()
        twist.linear.x = self.nominal
        if self.stamped:
            message = TwistStamped()
            wall = time.time()
            message.header.stamp.sec = int(wall)
            message.header.stamp.nanosec = int((wall % 1) * 1e9)
            message.header.frame_id = "base_link"
            message.twist = twist
            twist = message
        self.cmd_pub.publish(twist)
        self.last["cmd"] = time.monotonic()

    def _tracker(self) -> None:
        if not self.tracker_on:
            return
        now = time.monotonic()
        message = People()
        message.header.stamp = self.get_clock().now().to_msg()
        message.header.frame_id = "odom"
        for name, x, y, vx, vy, tags in self.people(now):
            entry = Person(name=name, reliability=1.0)
            entry.position.x, entry.position.y = x, y
            entry.velocity.x, entry.velocity.y = vx, vy
            entry.tagnames, entry.tags = list(tags), list(tags.values())
            message.people.append(entry)
        self.people_pub.publish(message)
        self.last["people"] = now

    # --- the node's outputs ----------------------------------------------------------------------
    def _on_out(self, message, info) -> None:
        """The node's command; with stamps, the latency from the planner's stamp (wall clock)
        to the message's arrival here (the middleware's receive time, so not this process's
        own lag)."""
        now = time.monotonic()
        latency = math.nan
        if self.stamped:
            stamp = message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec
            latency = info["received_timestamp"] * 1e-9 - stamp
            message = message.twist
        self.v, self.w = message.linear.x, message.angular.z
        self.outputs.append((now, self.v, latency))
        self.last["out"] = now

    def _on_state(self, message) -> None:
        if not self.states or self.states[-1][1] != message.data:
            self.states.append((time.monotonic(), message.data))

    def _on_diag(self, message) -> None:
        values = {kv.key: kv.value for kv in message.status[0].values}
        self.diagnostics = values
        if values.get("tick_time"):
            self.tick_times.append(float(values["tick_time"]))
        if values.get("input_age"):
            self.input_ages.append(float(values["input_age"]))

    # --- waiting ---------------------------------------------------------------------------------
    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(self, timeout_sec=0.005)

    def spin_until(self, condition, timeout: float) -> float | None:
        """Spin until ``condition()``; the monotonic time it became true (None: timed out)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            rclpy.spin_once(self, timeout_sec=0.005)
            if condition():
                return time.monotonic()
        return None

    def state_since(self, prefix: str, since: float):
        return next((t for t, s in self.states if t >= since and s.startswith(prefix)), None)


def start_node(out: Path, name: str, stamped: bool, *ros_args: str) -> subprocess.Popen:
    """``safety-filter ros`` with the harness's timeouts; ``ros_args`` after ``--ros-args``."""
    params = out / f"{name}.yaml"
    params.write_text(
        "safety_filter:\n  ros__parameters:\n"
        f"    source_timeout: {SOURCE_TIMEOUT}\n    stop_pub_timeout: {STOP_PUB_TIMEOUT}\n"
        f"    rate: {RATE}\n    enable_stamped_cmd_vel: {str(stamped).lower()}\n"
    )
    log = (out / f"{name}.log").open("w")
    return subprocess.Popen(
        [sys.executable, "-m", "safety_filter.cli", "ros", "--params", str(params)]
        + (["--ros-args", *ros_args] if ros_args else []),
        stdout=log,
        stderr=subprocess.STDOUT,
    )


def stop_node(process: subprocess.Popen, signum: int = signal.SIGINT) -> int:
    """``signum`` to the node by its PID, then SIGKILL after 10 s."""
    if process.poll() is None:
        os.kill(process.pid, signum)
        try:
            return process.wait(10)
        except subprocess.TimeoutExpired:
            os.kill(process.pid, signal.SIGKILL)
            return process.wait(5)
    return process.returncode


def stop_node_listening(world: World, process: subprocess.Popen, signum: int) -> dict:
    """Stop the node with ``signum``; its exit code, the vx commanded when the signal was sent
    and that of the last command the world received after it (None: none came)."""
    signalled, before = time.monotonic(), world.v
    code = stop_node(process, signum)
    world.spin_for(0.5)
    after = [vx for t, vx, _ in world.outputs if t >= signalled]
    return {"exit": code, "command_before": before, "final_command": after[-1] if after else None}


def moving(world: World, speed: float):
    return lambda: abs(world.v - speed) < 1e-3


def pause(world: World, source: str, flag: str) -> dict:
    """Stop one source while the robot drives; when the stop came, and the braking time."""
    setattr(world, flag, False)
    world.spin_for(0.01)
    last = world.last[source]
    detected = world.spin_until(
        lambda: world.state_since(f"stop: {source_reason(source)}", last), 5.0
    )
    stopped = world.spin_until(lambda: abs(world.v) < 1e-6, 5.0)
    setattr(world, flag, True)
    recovered = world.spin_until(lambda: world.states[-1][1] == "free", 5.0)
    world.spin_until(moving(world, world.nominal), 10.0)
    return {
        "detection_latency": None if detected is None else detected - last,
        "braking_time": None if stopped is None or detected is None else stopped - detected,
        "recovery": None if recovered is None else recovered - last,
    }


def source_reason(source: str) -> str:
    return {"odom": "odometry stale", "people": "people stale", "cmd": "planner silent"}[source]


def run_one_person(out: Path) -> dict:
    world = World(stamped=False)
    node = start_node(out, "run1", stamped=False)
    result: dict = {}
    try:
        world.people = lambda t: [("far", world.x - 30.0, 0.0, 0.0, 0.0, {})]
        started = world.spin_until(moving(world, 0.5), 60.0)
        result["started"] = started is not None
        if not started:
            return result
        result["stale_odometry"] = pause(world, "odom", "odom_on")
        result["stale_people"] = pause(world, "people", "tracker_on")
        # planner silence
        world.planner_on = False
        world.spin_for(0.01)
        last = world.last["cmd"]
        detected = world.spin_until(lambda: world.state_since("stop: planner silent", last), 5)
        zero = world.spin_until(lambda: abs(world.v) < 1e-6, 5.0)
        world.spin_until(lambda: time.monotonic() - world.last["out"] > 1.0, 10.0)
        result["planner_silence"] = {
            "detection_latency": None if detected is None else detected - last,
            "braking_time": None if zero is None or detected is None else zero - detected,
            "zero_published_for": None if zero is None else world.last["out"] - zero,
            "quiet_after": time.monotonic() - world.last["out"],
        }
        # approach: an engaged person walks 4 m towards the robot at 0.8 m/s and stops
        world.nominal = 0.8
        world.planner_on = True
        start_x, t0 = world.x, time.monotonic()

        def walker(t: float):
            walked = min(0.8 * (t - t0), 4.0)
            speed = -0.8 if walked < 4.0 else 0.0
            return [
                (
                    "alice",
                    start_x + 10.0 - walked,
                    0.0,
                    speed,
                    0.0,
                    {"engaged": "true", "heading": str(math.pi), "height": "1.70"},
                )
            ]

        world.people = walker
        samples = []
        still_since = None
        end = t0 + 30.0
        while time.monotonic() < end:
            world.spin_for(0.02)
            now = time.monotonic()
            px = walker(now)[0][1]
            diag = world.diagnostics
            samples.append(
                {
                    "t": now - t0,
                    "distance": math.hypot(px - world.x, world.y),
                    "v": world.v,
                    "d_safety": float(diag["closest_d_safety"])
                    if diag.get("closest_d_safety")
                    else None,
                    "zone": diag.get("closest_zone", ""),
                    "state": world.states[-1][1],
                }
            )
            if now - t0 > 6.0 and abs(world.v) < 1e-3:
                still_since = still_since or now
                if now - still_since > 1.5:
                    break
            else:
                still_since = None
        result["approach"] = {"samples": samples, "final_diagnostics": dict(world.diagnostics)}
    finally:
        result["node_end"] = stop_node_listening(world, node, signal.SIGTERM)
        world.destroy_node()
    return result


def run_twenty_people(out: Path) -> dict:
    world = World(stamped=True, out_topic="cmd_vel_safe")
    node = start_node(out, "run2", True, "-r", "cmd_vel:=cmd_vel_safe", "-p", "rate:=20.0")
    result: dict = {}
    try:
        world.nominal = 0.3
        # 20 people standing 2.2-2.8 m to the sides, from 2 m behind to 1.8 m ahead of the
        # robot (they keep that place: every one of them inside a public zone all the time)
        crowd = [
            (f"p{i}", -2.0 + 0.2 * i, (2.2 + 0.3 * (i % 3)) * (1 if i % 2 else -1))
            for i in range(20)
        ]
        world.people = lambda t: [(n, world.x + x, y, 0.0, 0.0, {}) for n, x, y in crowd]
        started = world.spin_until(lambda: len(world.outputs) > 5, 60.0)
        result["started"] = started is not None
        if started:
            world.spin_for(1.0)
            first = len(world.outputs)
            ticks_first = len(world.tick_times)
            t_start = time.monotonic()
            world.spin_for(8.0)
            span = time.monotonic() - t_start
            window = world.outputs[first:]
            result.update(
                messages=len(window),
                rate=len(window) / span,
                latencies=[lat for _, _, lat in window],
                tick_times=world.tick_times[ticks_first:],
                input_ages=world.input_ages[ticks_first:],
                people_considered=world.diagnostics.get("people_considered"),
                final_diagnostics=dict(world.diagnostics),
                statuses=sorted({s for _, s in world.states}),
            )
    finally:
        result["node_end"] = stop_node_listening(world, node, signal.SIGINT)
        world.destroy_node()
    return result


RUNS = {"one_person": run_one_person, "twenty_people": run_twenty_people}


def main() -> int:
    out = Path(sys.argv[1])
    rclpy.init()
    try:
        runs = sys.argv[2:] or ["one_person", "twenty_people"]
        result = {name: RUNS[name](out) for name in runs}
    finally:
        rclpy.try_shutdown()
    (out / "result.json").write_text(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
