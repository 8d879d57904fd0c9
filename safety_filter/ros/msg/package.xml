<?xml version="1.0"?>
<package format="3">
  <name>people_msgs</name>
  <version>1.3.0</version>
  <description>people_msgs 1.3.0 People and Person (wg-perception/people, ros2 branch), vendored by safety-filter</description>
  <maintainer email="none@example.com">safety-filter</maintainer>
  <license>BSD</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export><build_type>ament_cmake</build_type></export>
</package>
