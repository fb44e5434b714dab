// The vehicle state every service sees (the content of trustfly_msgs/VehicleState), DDS-free so
// the batch mission and the DDS nodes hand the very same values to the cores.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>

namespace trustfly {

struct VehicleStateSample {
  double time_s{0.0};              // sim time
  std::uint64_t sequence{0};       // state tick: time_s = sequence * state period
  Eigen::Vector3d position_W{Eigen::Vector3d::Zero()};      // m, map frame
  Eigen::Vector3d velocity_W{Eigen::Vector3d::Zero()};      // m/s
  Eigen::Vector3d acceleration_W{Eigen::Vector3d::Zero()};  // m/s^2
  Eigen::Quaterniond attitude_WB{Eigen::Quaterniond::Identity()};
  Eigen::Vector3d body_rates_B{Eigen::Vector3d::Zero()};    // rad/s
  double yaw_rad{0.0};
  std::uint32_t collision_count{0};
  bool failsafe_hover{false};
};

// Heading of the body x axis projected on the ground plane [rad].
inline double yawOf(const Eigen::Quaterniond& attitude_WB) {
  const Eigen::Vector3d x = attitude_WB * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

}  // namespace trustfly
