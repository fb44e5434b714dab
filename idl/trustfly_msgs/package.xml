<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- trustfly_msgs as a ROS 2 interface package: `colcon build` it in a ROS 2 workspace to
     echo, record and visualise every trustfly topic (see docs/ros2.md). The standard messages
     under idl/<pkg>/msg are for trustfly's own build only; ROS 2 users take their distro's. -->
<package format="3">
  <name>trustfly_msgs</name>
  <version>0.1.0</version>
  <description>Messages of trustfly, trust-aware assistive teleoperation for quadrotors: vehicle
    state, trust state, trajectories, planner status, local ESDF, point clouds, the forest world
    and operator input.</description>
  <maintainer email="trustfly@example.com">trustfly maintainers</maintainer>
  <license>TODO: License declaration</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
