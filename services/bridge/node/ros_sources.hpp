// The ROS-facing topics trustfly-bridge serves and trustfly-record records: every topic of the
// registry (common/dds topics.hpp) with a standard ROS 2 type, with its DDS names, QoS intent,
// the ROS type and its ros2msg schema (services/bridge/core ros2_schemas).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace trustfly::bridge {

struct RosSource {
  std::string ros_name;   // e.g. "/trustfly/odom"
  std::string dds_name;   // e.g. "rt/trustfly/odom"
  std::string dds_type;   // e.g. "nav_msgs::msg::dds_::Odometry_"
  std::string intent;     // QoS intent (profiles "<intent>_reader" / "_writer")
  std::string ros_type;   // e.g. "nav_msgs/msg/Odometry"
  std::string schema;     // ros2msg text with its dependencies
  std::uint32_t max_size{0};  // the generated type's maximum serialized size
};

// /clock, /tf, odometry, trust, the planned and candidate paths, the forest, the occupancy,
// cloud and ESDF-slice clouds, in this order. Throws std::logic_error when a type lacks a
// schema (a programming error: the unit tests cover every type).
std::vector<RosSource> rosFacingSources();

}  // namespace trustfly::bridge
