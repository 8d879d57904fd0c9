"""The rclpy layer: subscriptions and publishers around :class:`~.core.NodeCore`.

Everything that decides lives in :mod:`.core` and :mod:`.outputs`; this module only moves
messages. Receive times and the control timer use the steady clock (wall-clock jumps and
simulated time do not change the timing rules). The safe command's TwistStamped header carries
the nominal command's stamp (so its consumer can measure the input-to-output latency) and
``base_frame_id``. Works with rclpy from apt (Humble, Jazzy) or from the pip wheels.
"""

from __future__ import annotations

import time
from typing import cast

from ..exceptions import ConfigError, MissingDependencyError, SafetyFilterError
from ..types import Command
from . import convert, outputs
from .core import NodeCore, TickOutput
from .params import NODE_NAME, NodeParams

#: Longest wait [s] for the callbacks between checks for SIGINT/SIGTERM (the executor returns as
#: soon as a callback is ready, so this bounds only how late a signal is seen).
SIGNAL_POLL = 0.1
#: Longest wait [s] for every reliable subscriber to acknowledge the final zero command.
FINAL_STOP_WAIT = 1.0


def _import_ros():
    """The ROS modules the node needs, with a one-line error naming what is missing."""
    try:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
        from geometry_msgs.msg import Twist, TwistStamped
        from nav_msgs.msg import Odometry
        from std_msgs.msg import String
        from visualization_msgs.msg import Marker, MarkerArray
    except ImportError as err:
        raise MissingDependencyError(err.name or "rclpy", "ros", "the ROS 2 node") from err
    try:
        from people_msgs.msg import People
    except ImportError as err:
        raise SafetyFilterError(
            "people_msgs is not installed: apt install ros-$ROS_DISTRO-people-msgs, or build "
            "the definition shipped in safety_filter/ros/msg (README, 'Using it with ROS 2')"
        ) from err
    return rclpy, {
        "DiagnosticArray": DiagnosticArray,
        "DiagnosticStatus": DiagnosticStatus,
        "KeyValue": KeyValue,
        "Twist": Twist,
        "TwistStamped": TwistStamped,
        "Odometry": Odometry,
        "String": String,
        "Marker": Marker,
        "MarkerArray": MarkerArray,
        "People": People,
    }


def make_node(params: NodeParams):
    """The rclpy node (rclpy must be initialised). Parameters given with ``--ros-args`` (``-p``,
    ``--params-file``) override ``params``."""
    rclpy, msgs = _import_ros()
    from rclpy.clock import Clock, ClockType  # rclpy.clock_type exists only from Iron on
    from rclpy.exceptions import ParameterException
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    class SafetyFilterNode(Node):
        """Nominal command, odometry, people in; safe command, state, diagnostics, zones out."""

        def __init__(self) -> None:
            super().__init__(NODE_NAME)
            try:
                declared = self.declare_parameters("", list(params.to_mapping().items()))
            except ParameterException as err:
                raise ConfigError(f"parameter: {err}") from err
            self.params = NodeParams.from_mapping({p.name: p.value for p in declared})
            p = self.params
            self.core = NodeCore(p)
            self._lookup = self._tf_lookup()
            cmd_type = msgs["TwistStamped"] if p.enable_stamped_cmd_vel else msgs["Twist"]
            self.cmd_out = self.create_publisher(cmd_type, p.cmd_vel_out_topic, 10)
            self.state_out = self.create_publisher(msgs["String"], p.state_topic, 10)
            self.diag_out = self.create_publisher(msgs["DiagnosticArray"], p.diagnostics_topic, 10)
            self.zones_out = self.create_publisher(msgs["MarkerArray"], p.markers_topic, 10)
            # Keep only the newest message of each input: a node that falls behind for a moment
            # must not work through a queue of old ones (a depth of 10 at 20 Hz is 0.5 s late).
            latest = QoSProfile(depth=1)
            sensor = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
            self.create_subscription(cmd_type, p.cmd_vel_in_topic, self._on_cmd, latest)
            self.create_subscription(msgs["Odometry"], p.odom_topic, self._on_odom, sensor)
            self.create_subscription(msgs["People"], p.people_topic, self._on_people, sensor)
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            self.timer = self.create_timer(p.period, self._tick, clock=steady)
            self._shown = 0  # markers published last tick

        def _tf_lookup(self):
            try:
                import tf2_ros
            except ImportError:
                self.get_logger().warning(
                    "tf2_ros not available: people outside "
                    f"{self.params.odom_frame_id!r} will be refused"
                )
                return None
            self._tf_buffer = tf2_ros.Buffer()
            self._tf_listener = tf2_ros.TransformListener(self._tf_buffer, self)
            world = self.params.odom_frame_id

            def lookup(frame: str, stamp: float):
                """The transform at the people's stamp (0: the latest), None if tf has none."""
                when = rclpy.time.Time(nanoseconds=round(stamp * 1e9))
                try:
                    tf = self._tf_buffer.lookup_transform(world, frame, when)
                except tf2_ros.TransformException:
                    return None
                return convert.transform_of(tf.transform.translation, tf.transform.rotation)

            return lookup

        def _on_cmd(self, message) -> None:
            self.core.on_command_message(message, time.monotonic())

        def _on_odom(self, message) -> None:
            self.core.on_odometry_message(message, time.monotonic())

        def _on_people(self, message) -> None:
            self.core.on_people_message(message, time.monotonic(), self._lookup)

        def _tick(self) -> None:
            out = self.core.tick(time.monotonic())
            stamp = self.get_clock().now().to_msg()
            if out.command is not None:
                self.cmd_out.publish(self._command_message(out, stamp))
            self.state_out.publish(msgs["String"](data=out.state_text))
            self.diag_out.publish(self._diagnostics(out, stamp))
            self.zones_out.publish(self._markers(out, stamp))

        def _command_message(self, out: TickOutput, stamp):
            if not self.params.enable_stamped_cmd_vel:
                message = msgs["Twist"]()
                convert.fill_twist(message, cast(Command, out.command))  # published: set
                return message
            message = msgs["TwistStamped"]()
            if out.stamp is not None:
                sec = int(out.stamp // 1)
                message.header.stamp.sec = sec
                message.header.stamp.nanosec = round((out.stamp - sec) * 1e9) % 1_000_000_000
            else:
                message.header.stamp = stamp
            message.header.frame_id = self.params.base_frame_id
            convert.fill_twist(message.twist, cast(Command, out.command))
            return message

        def _diagnostics(self, out: TickOutput, stamp):
            level, text, values = outputs.diagnostic_values(out)
            status = msgs["DiagnosticStatus"](
                level=bytes([level]), name=NODE_NAME, message=text, hardware_id=self.params.robot
            )
            status.values = [msgs["KeyValue"](key=k, value=v) for k, v in values]
            array = msgs["DiagnosticArray"](status=[status])
            array.header.stamp = stamp
            return array

        def _markers(self, out: TickOutput, stamp):
            marker_type = msgs["Marker"]
            array = msgs["MarkerArray"]()
            clear = marker_type(action=marker_type.DELETEALL)
            clear.header.frame_id = self.params.odom_frame_id
            array.markers.append(clear)
            phi = self.core.filter.params.phi
            for index, ring in enumerate(outputs.zone_rings(out, self.core.people, phi)):
                marker = marker_type(type=marker_type.CYLINDER, action=marker_type.ADD, id=index)
                marker.header.frame_id = self.params.odom_frame_id
                marker.header.stamp = stamp
                marker.ns = f"{ring.person}/{ring.zone}"
                marker.pose.position.x, marker.pose.position.y = ring.x, ring.y
                marker.pose.orientation.w = 1.0
                marker.scale.x = marker.scale.y = 2.0 * ring.radius
                marker.scale.z = 0.02
                marker.color.r, marker.color.g, marker.color.b, marker.color.a = ring.rgba
                array.markers.append(marker)
            return array

    return SafetyFilterNode()


def main(params: NodeParams, ros_args: list[str]) -> int:
    """Run the node until SIGINT or SIGTERM (``safety-filter ros``), then leave the robot
    commanded to stop: one zero command, waited for until every reliable subscriber has it (at
    most :data:`FINAL_STOP_WAIT`).

    rclpy's own signal handlers are not installed: they shut the context down the moment the
    signal arrives, so the zero command raced the shutdown and could not be published ("context
    is invalid", seen under load). Here SIGINT raises KeyboardInterrupt (Python's default), and
    so does SIGTERM under the command line (:class:`~safety_filter.cli.Terminated`); the
    executor wakes at least every :data:`SIGNAL_POLL` seconds so Python can run the handler."""
    rclpy, _ = _import_ros()
    from rclpy.duration import Duration
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=["safety-filter", *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    executor = SingleThreadedExecutor()
    node = None
    try:
        node = make_node(params)
        executor.add_node(node)
        while rclpy.ok():
            executor.spin_once(timeout_sec=SIGNAL_POLL)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if rclpy.ok():  # not shut down by someone else: the context still publishes
                stop = node._command_message(
                    TickOutput(Command.zero(), "stop", "node shutting down"),
                    node.get_clock().now().to_msg(),
                )
                node.cmd_out.publish(stop)
                if not node.cmd_out.wait_for_all_acked(Duration(seconds=FINAL_STOP_WAIT)):
                    node.get_logger().warning(
                        f"the final zero command was not acknowledged within {FINAL_STOP_WAIT} s"
                    )
            executor.shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


__all__ = ["main", "make_node"]
