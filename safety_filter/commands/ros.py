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
            "Arguments after --ros-args go to ROS (remapping, logging)."
        ),
    )
    parser.add_argument("--params", type=Path, help="ROS 2 parameter YAML (ros__parameters)")
    parser.add_argument("ros_args", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..ros.node import main
    from ..ros.params import NodeParams

    params = NodeParams.from_yaml(args.params) if args.params else NodeParams()
    return main(params, list(args.ros_args))
