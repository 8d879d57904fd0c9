"""The node's logic without ROS: latest inputs, timing rules, one filter tick per control period.

The rclpy layer (:mod:`.node`) and ``safety-filter replay`` both feed :class:`NodeCore` with the
converted messages and their receive times [s] and call :meth:`NodeCore.tick` at the fixed
rate. The rules (a Nav2 user's expectations):

- odometry, people tracks or the planner's command older than ``source_timeout`` are stale;
  stale (or missing, or unusable) odometry or people -> an emergency stop, status "stop", the
  reason says which source and how old;
- odometry must be in ``odom_frame_id`` with child ``base_frame_id``; people in another frame are
  mapped into it with the transform the caller looked up (tf2), else refused (a stop naming
  both frames): they are never used in the wrong frame;
- planner silence (no command yet, nothing is published; its last command older than
  ``source_timeout``): the filter brings the robot to a stop (nominal zero, status "stop",
  reason "planner silent"), then zero is published for ``stop_pub_timeout`` and then nothing,
  until the planner speaks again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..exceptions import InvalidInputError
from ..types import Command, Person, RobotState
from . import convert
from .convert import TransformLookup
from .params import NodeParams

if TYPE_CHECKING:
    from ..filter import FilterResult

#: A translational or yaw speed below this counts as standing still [m/s, rad/s].
STOPPED = 1e-6


@dataclass(frozen=True)
class TickOutput:
    """What one tick decided.

    Attributes:
        command: the command to publish, or None to publish nothing (planner silent long enough).
        status: "free", "constrained", "stop" or "invalid_input".
        reason: why it stopped ("" otherwise).
        result: the filter's :class:`~safety_filter.filter.FilterResult` (None when the tick did
            not run the filter: a stale or unusable source).
        input_age: age of the planner's command this tick used [s] (None without one).
        stamp: the planner's command's own stamp [s] (TwistStamped; None for Twist).
    """

    command: Command | None
    status: str
    reason: str = ""
    result: FilterResult | None = None
    input_age: float | None = None
    stamp: float | None = None

    @property
    def state_text(self) -> str:
        """The state topic's text: the status, and the reason after a colon when there is one."""
        return f"{self.status}: {self.reason}" if self.reason else self.status


class NodeCore:
    """Holds the latest inputs and runs the filter at each :meth:`tick`.

    Args:
        params: the node's parameters.
        safety_filter: the filter to use (built from ``params`` when None).
    """

    def __init__(self, params: NodeParams, safety_filter=None) -> None:
        if safety_filter is None:
            from ..filter import SafetyFilter

            safety_filter = SafetyFilter(params.filter_config())
        self.params = params
        self.filter = safety_filter
        self._odometry: tuple[RobotState | None, float, str] | None = None
        self._people: tuple[list[Person], float, str] | None = None
        self._nominal: tuple[Command, float, float | None] | None = None
        self._stopped_at: float | None = None  # planner silent and the robot at rest since
        self._command_problem = ""

    @property
    def people(self) -> list[Person]:
        """The latest usable people (odom frame)."""
        return self._people[0] if self._people is not None else []

    # --- inputs (now: receive time [s] on the tick clock) ----------------------------------------
    def on_odometry(self, state: RobotState, now: float, frame_id: str, child_frame_id: str):
        """A new odometry message; refused (kept as the source's fault) in the wrong frames."""
        problem = ""
        if frame_id and frame_id != self.params.odom_frame_id:
            problem = (
                f"odometry in frame {frame_id!r}, expected odom_frame_id "
                f"{self.params.odom_frame_id!r}"
            )
        elif child_frame_id and child_frame_id != self.params.base_frame_id:
            problem = (
                f"odometry child frame {child_frame_id!r}, expected base_frame_id "
                f"{self.params.base_frame_id!r}"
            )
        self._odometry = (None if problem else state, now, problem)

    def on_people(self, people: list[Person], now: float) -> None:
        """New people tracks, already in ``odom_frame_id``."""
        self._people = (people, now, "")

    def on_people_error(self, problem: str, now: float) -> None:
        """A people message that cannot be used (wrong frame without a transform, bad tags)."""
        self._people = ([], now, problem)

    def on_command(self, command: Command, now: float, stamp: float | None = None) -> None:
        """A nominal command from the planner (``stamp``: its header stamp [s], if stamped)."""
        self._nominal = (command, now, stamp)
        self._command_problem = ""
        self._stopped_at = None

    # --- messages (duck-typed ROS messages, see :mod:`.convert`) --------------------------------
    def on_odometry_message(self, message, now: float) -> None:
        """A nav_msgs/Odometry received at ``now`` [s]."""
        try:
            state = convert.robot_state(message)
        except InvalidInputError as err:
            self._odometry = (None, now, str(err))
            return
        self.on_odometry(state, now, message.header.frame_id, message.child_frame_id)

    def on_people_message(self, message, now: float, lookup: TransformLookup | None = None):
        """A people_msgs/People received at ``now`` [s]; ``lookup`` maps another frame into
        ``odom_frame_id`` (tf2), without it such people are refused."""
        frame, world = message.header.frame_id, self.params.odom_frame_id
        transform = None
        if frame and frame != world:
            if lookup is None:
                self.on_people_error(
                    f"people in frame {frame!r}, odometry in {world!r}, and no transform "
                    "(tf2_ros is not available): refused",
                    now,
                )
                return
            transform = lookup(frame, convert.stamp_seconds(message.header.stamp))
            if transform is None:
                self.on_people_error(f"no transform from {frame!r} to {world!r}", now)
                return
        try:
            people = convert.people_of(message, transform)
        except InvalidInputError as err:
            self.on_people_error(str(err), now)
            return
        self.on_people(people, now)

    def on_command_message(self, message, now: float) -> None:
        """A geometry_msgs/Twist (TwistStamped with ``enable_stamped_cmd_vel``) at ``now`` [s];
        a malformed one (NaN, inf) gives an emergency stop until the next good one."""
        stamped = self.params.enable_stamped_cmd_vel
        stamp = convert.stamp_seconds(message.header.stamp) if stamped else None
        try:
            command = convert.command_of(message, stamped=stamped)
        except InvalidInputError as err:
            self.on_command(Command.zero(), now, stamp)
            self._command_problem = f"planner: {err}"
            return
        self.on_command(command, now, stamp)

    # --- the tick --------------------------------------------------------------------------------
    def tick(self, now: float) -> TickOutput:
        """One control period at time ``now`` [s] (strictly increasing)."""
        if self._nominal is None:
            return TickOutput(None, "stop", "planner: no command received yet")
        nominal, received, stamp = self._nominal
        age = now - received
        silent = age > self.params.source_timeout
        if silent:
            if self._stopped_at is not None:
                if now - self._stopped_at > self.params.stop_pub_timeout:
                    return TickOutput(None, "stop", self._silence(age), input_age=age)
                return TickOutput(Command.zero(), "stop", self._silence(age), input_age=age)
            nominal = Command.zero()
        problem = self._source_problem(now) or ("" if silent else self._command_problem)
        if problem:
            stopped = self.filter.stop(problem)
            out = TickOutput(stopped.command, "stop", problem, input_age=age, stamp=stamp)
        else:
            state, people = self._odometry[0], self._people[0]  # type: ignore[index]
            result = self.filter.step(nominal, state, people, t=now)
            out = TickOutput(result.command, str(result.status), result.reason, result, age, stamp)
        if silent:
            if _at_rest(out.command):
                self._stopped_at = now
            out = TickOutput(out.command, "stop", self._silence(age), out.result, age, stamp)
        return out

    def _silence(self, age: float) -> str:
        return (
            f"planner silent: last command {age:.2f} s ago "
            f"(source_timeout {self.params.source_timeout:g} s)"
        )

    def _source_problem(self, now: float) -> str:
        """Why odometry or people cannot be used now ("" when both can)."""
        timeout = self.params.source_timeout
        for name, source in (("odometry", self._odometry), ("people", self._people)):
            if source is None:
                return f"{name}: none received on {self._topic(name)}"
            age = now - source[1]
            if age > timeout:
                return f"{name} stale: last message {age:.2f} s ago (source_timeout {timeout:g} s)"
            if source[2]:
                return f"{name}: {source[2]}"
        return ""

    def _topic(self, name: str) -> str:
        return self.params.odom_topic if name == "odometry" else self.params.people_topic


def _at_rest(command: Command | None) -> bool:
    return command is None or max(abs(v) for v in command.as_tuple()) <= STOPPED


def closest_person(result) -> dict | None:
    """The filter's diagnostics entry of the nearest considered person (id, distance [m],
    d_safety [m], margin [m], zone, ...), or None."""
    people = result.diagnostics["people"] if result is not None else []
    return min(people, key=lambda p: p["distance"]) if people else None


def smallest_margin(result) -> float:
    """The smallest margin to any considered person's safety requirement [m] (inf: none)."""
    people = result.diagnostics["people"] if result is not None else []
    return min((p["margin"] for p in people), default=math.inf)


__all__ = ["STOPPED", "NodeCore", "TickOutput", "closest_person", "smallest_margin"]
