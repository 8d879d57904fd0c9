"""ROS 2 integration (extra ``ros``): a filter node between a planner and the robot, and offline
replay of rosbag2 bags. The core library never imports this package.

- :mod:`.params`: the node's parameters (ROS 2 parameter YAML, Nav2's names);
- :mod:`.convert`: message <-> library conversions (duck-typed, no ROS import);
- :mod:`.core`: the node's logic and timing rules, without ROS;
- :mod:`.node`: the thin rclpy layer (imports rclpy);
- :mod:`.replay`, :mod:`.bags`: ``safety-filter replay`` with ``rosbags``.

People tracks are people_msgs/People; the vendored definition (``msg/``) is people_msgs 1.3.0
of wg-perception/people's ros2 branch (Person: name, position, velocity, reliability, tagnames,
tags), without the PositionMeasurement messages.
"""
