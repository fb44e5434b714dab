# ROS 2 (colcon / ament) build of trustfly_msgs. Used only by ROS 2 users in their own workspace
# (docs/ros2.md); trustfly's own build generates these IDL files with fastddsgen from
# idl/CMakeLists.txt and never reads this file. Keep the list equal to msg/*.idl: the unit test
# ros2_msgs.trustfly_msgs_package checks it.
cmake_minimum_required(VERSION 3.8)
project(trustfly_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/CollisionEvent.idl"
  "msg/ForestWorld.idl"
  "msg/LocalEsdf.idl"
  "msg/OperatorInput.idl"
  "msg/PlannerStatus.idl"
  "msg/PointCloud.idl"
  "msg/Trajectory.idl"
  "msg/Tree.idl"
  "msg/TrustState.idl"
  "msg/VehicleState.idl"
  DEPENDENCIES builtin_interfaces geometry_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
