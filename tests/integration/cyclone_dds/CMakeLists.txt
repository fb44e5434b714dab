# Cross-vendor interop with the DDS that rmw_cyclonedds_cpp uses, no ROS 2 installation needed.
#   trustfly_cyclone_peer  a ROS 2 stand-in on Cyclone DDS, built by idlc from the same IDL files
#                          under idl/ that trustfly's Fast DDS build uses (cyclone_peer.cpp)
#   test_cyclone_interop   standalone: trustfly::dds publishes odom/clock/tf and reads cmd_vel,
#                          the peer (a child process) checks what it got and sends cmd_vel
# Against a running mission: `trustfly_cyclone_peer --timeout 60` (docs/ros2.md); as the pilot of
# a live mission: tests/system/ros2_mission.
find_package(CycloneDDS REQUIRED)

# The closure of the five message types under their includes (PlannerStatus for the live-mission
# pilot test, tests/system/ros2_mission): idlc compiles only the file it is
# given, so every included file is listed too. Notes on idlc 0.10 with ROS 2 IDL:
#   - includes resolve with -I idl; -b idl (BASE_DIR) mirrors <pkg>/msg/ in the output, which
#     the generated "#include <pkg>/msg/X.h" lines need;
#   - "case-sensitive" is required: IDL identifiers are case-insensitive, so Clock's member
#     `clock` collides with the struct `Clock` ("Declaration 'clock' collides ...") otherwise;
#   - `@default` (Quaternion's w = 1) only warns: the C generator ignores explicit defaults, so
#     a zero-initialised Quaternion is not the identity on the Cyclone side;
#   - type names come out as "nav_msgs::msg::Odometry": the peer registers its descriptors under
#     the ROS 2 names "nav_msgs::msg::dds_::Odometry_"; NO_TYPE_INFO keeps XTypes type
#     information out of discovery (final types, XCDR1, as ROS 2 types are).
set(_idl_root ${PROJECT_SOURCE_DIR}/idl)
set(_cyclone_idl
  builtin_interfaces/msg/Time
  std_msgs/msg/Header
  geometry_msgs/msg/Point
  geometry_msgs/msg/Quaternion
  geometry_msgs/msg/Vector3
  geometry_msgs/msg/Pose
  geometry_msgs/msg/PoseWithCovariance
  geometry_msgs/msg/Twist
  geometry_msgs/msg/TwistWithCovariance
  geometry_msgs/msg/Transform
  geometry_msgs/msg/TransformStamped
  nav_msgs/msg/Odometry
  rosgraph_msgs/msg/Clock
  tf2_msgs/msg/TFMessage
  trustfly_msgs/msg/PlannerStatus)
set(_cyclone_idl_files "")
set(_cyclone_generated "")
foreach(_msg ${_cyclone_idl})
  list(APPEND _cyclone_idl_files ${_idl_root}/${_msg}.idl)
  list(APPEND _cyclone_generated ${CMAKE_CURRENT_BINARY_DIR}/${_msg}.c)
endforeach()
idlc_generate(TARGET trustfly_cyclone_idl
  FILES ${_cyclone_idl_files}
  BASE_DIR ${_idl_root}
  INCLUDES ${_idl_root}
  FEATURES case-sensitive
  DEFAULT_EXTENSIBILITY final
  NO_TYPE_INFO)
# The generated C in a library of its own, without trustfly::options: generated code is not ours
# to warn about, and the options carry C++-only flags (cc1 warns about -Wnon-virtual-dtor).
# The sources are listed directly (not through the INTERFACE target idlc_generate makes, whose
# INTERFACE_SOURCES would be compiled again into every dependant).
set_source_files_properties(${_cyclone_generated} PROPERTIES GENERATED TRUE)
add_library(trustfly_cyclone_msgs STATIC ${_cyclone_generated})
add_dependencies(trustfly_cyclone_msgs trustfly_cyclone_idl_generate)
target_include_directories(trustfly_cyclone_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(trustfly_cyclone_msgs PUBLIC CycloneDDS::ddsc)

add_executable(trustfly_cyclone_peer cyclone_peer.cpp)
target_link_libraries(trustfly_cyclone_peer PRIVATE trustfly_cyclone_msgs trustfly::options)

trustfly_add_gtest(NAME test_cyclone_interop
  SOURCES test_cyclone_interop.cpp
  LIBS trustfly::dds
  LABELS integration
  TIMEOUT 90
  DDS)
target_compile_definitions(test_cyclone_interop PRIVATE
  TRUSTFLY_CYCLONE_PEER="$<TARGET_FILE:trustfly_cyclone_peer>")
add_dependencies(test_cyclone_interop trustfly_cyclone_peer)
