# Parameters of the safety_filter node (safety-filter ros --params safety_filter.yaml).
# Names shared with Nav2's collision monitor mean the same. Times in s, rate in Hz.
safety_filter:
  ros__parameters:
    cmd_vel_in_topic: cmd_vel_nav        # the planner's (Nav2 controller's) output
    cmd_vel_out_topic: cmd_vel           # to the base
    enable_stamped_cmd_vel: false        # true: TwistStamped in and out
    state_topic: safety_filter_state     # std_msgs/String: free / constrained / stop: <reason>
    people_topic: people                 # people_msgs/People
    odom_topic: odom                     # nav_msgs/Odometry
    diagnostics_topic: diagnostics       # diagnostic_msgs/DiagnosticArray
    markers_topic: safety_filter_zones   # visualization_msgs/MarkerArray for rviz
    base_frame_id: base_link             # the odometry's child frame
    odom_frame_id: odom                  # the filter's world frame; people are mapped into it
    source_timeout: 0.5                  # odometry, people or commands older than this: stale
    stop_pub_timeout: 2.0                # zero published this long after a planner silence
    robot: scout_mini                    # scout_mini, go1, or a robot-profile TOML file
    solver: daqp                         # QP backend
    rate: 20.0                           # control rate
