"""``safety-filter ros``: the filter as a ROS 2 node (rclpy) between a planner and the robot."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "ros",
        help="run the filter as a ROS 2 node (needs rclpy and the message packages)",
        description=(
            "Starts the rclpy node 'safety_filter': nominal command, odometry and people in; "
            "safe command, state, diagnostics and zone markers out, at a fixed rate. "
            "Arguments after --ros-args go to ROS."
        ),
    )
    parser.add_argument("--params", type=Path, help="ROS 2 parameter YAML (ros__parameters)")
    parser.add_argument(
        "--build-people-msgs",
        type=Path,
        metavar="PREFIX",
        help="build the vendored people_msgs into PREFIX (cmake, compiler, rosidl generators) "
        "and print the environment to use it, instead of starting the node",
    )
    parser.add_argument(
        "--ros-args",
        dest="ros_args",
        nargs=argparse.REMAINDER,
        default=[],
        help="everything after it goes to ROS (remapping -r, parameters -p, logging)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.build_people_msgs is not None:
        from ..ros.msgbuild import build_people_msgs, site_packages

        prefix = build_people_msgs(args.build_people_msgs)
        print(f"export PYTHONPATH={site_packages(prefix)}:$PYTHONPATH")
        print(f"export LD_LIBRARY_PATH={prefix / 'lib'}:$LD_LIBRARY_PATH")
        print(f"export AMENT_PREFIX_PATH={prefix}:$AMENT_PREFIX_PATH")
        return 0
    from ..ros.node import main
    from ..ros.params import NodeParams

    params = NodeParams.from_yaml(args.params) if args.params else NodeParams()
    return main(params, ["--ros-args", *args.ros_args] if args.ros_args else [])
