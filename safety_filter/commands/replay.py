"""``safety-filter replay``: a rosbag2 (sqlite3 or mcap) through the filter, offline."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "replay",
        help="run a recorded rosbag2 through the filter: new bag, report, figure, metrics",
        description=(
            "Reads a rosbag2 (sqlite3 or mcap) with rosbags, runs the node's logic at its fixed "
            "rate on the recorded commands, people and odometry in recorded order, and writes "
            "to --out a new bag (originals plus /safety_filter/cmd_vel and /safety_filter/state), "
            "report.md, replay.png and metrics.json. Needs the extra 'ros' (no ROS install)."
        ),
    )
    parser.add_argument("bag", type=Path, metavar="BAG", help="rosbag2 folder")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--params", type=Path, help="the node's ROS 2 parameter YAML")
    parser.add_argument("--cmd-topic", help="nominal command topic (default cmd_vel_in_topic)")
    parser.add_argument("--people-topic", help="people_msgs/People topic (default people_topic)")
    parser.add_argument("--odom-topic", help="nav_msgs/Odometry topic (default odom_topic)")
    parser.add_argument("--json", action="store_true", help="print the metrics as JSON")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..ros.params import NodeParams
    from ..ros.replay import replay

    params = NodeParams.from_yaml(args.params) if args.params else NodeParams()
    result = replay(
        args.bag,
        args.out,
        params,
        cmd_topic=args.cmd_topic,
        people_topic=args.people_topic,
        odom_topic=args.odom_topic,
    )
    m = result.metrics
    if args.json:
        print(json.dumps(m, indent=2))
        return 0
    margin = "none" if m["min_margin"] is None else f"{m['min_margin']:+.3f} m"
    print(
        f"safety-filter replay: {m['ticks']} ticks, statuses {m['statuses']}, "
        f"smallest margin {margin}; wrote {args.out}/report.md and {m['output_bag']}"
    )
    return 0
