// Conversions between the wire messages and the DDS-free types the cores use. Every fromMsg
// validates: a malformed message is rejected with a reason (the caller drops and counts it).
#pragma once

#include "trustfly/common/trajectory.hpp"
#include "trustfly/common/vehicle_state.hpp"
#include "trustfly_msgs/msg/Trajectory.h"
#include "trustfly_msgs/msg/VehicleState.h"
#include "builtin_interfaces/msg/Time.h"

#include <string>

namespace trustfly::dds {

builtin_interfaces::msg::Time timeToMsg(double t_s);
double timeFromMsg(const builtin_interfaces::msg::Time& t);

void toMsg(const VehicleStateSample& in, trustfly_msgs::msg::VehicleState* out);
// False (with *why) for non-finite fields or a non-unit quaternion.
bool fromMsg(const trustfly_msgs::msg::VehicleState& in, VehicleStateSample* out,
             std::string* why);

// kind: Trajectory_Constants KIND_*.
void toMsg(const Trajectory& in, std::uint8_t kind, std::uint64_t sequence,
           std::uint64_t planned_from_sequence, double stamp_s, trustfly_msgs::msg::Trajectory* out);
// False (with *why) for inconsistent sizes, too many pieces, non-finite or non-positive values.
bool fromMsg(const trustfly_msgs::msg::Trajectory& in, Trajectory* out, std::string* why);

}  // namespace trustfly::dds
