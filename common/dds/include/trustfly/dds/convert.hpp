// Conversions between the wire messages and the DDS-free types the cores use, and the one place
// every received message is validated (docs/reliability.md, "Bad input"). Every fromMsg and every
// validate* checks: a malformed message is rejected with a reason (the caller drops and counts
// it). None of them throws or allocates beyond *why; all are safe on any bit pattern (a message
// deserialised from arbitrary bytes, see tests/fuzz/).
#pragma once

#include "trustfly/common/trajectory.hpp"
#include "trustfly/common/vehicle_state.hpp"
#include "trustfly_msgs/msg/LocalEsdf.h"
#include "trustfly_msgs/msg/OperatorInput.h"
#include "trustfly_msgs/msg/PlannerStatus.h"
#include "trustfly_msgs/msg/PointCloud.h"
#include "trustfly_msgs/msg/Trajectory.h"
#include "trustfly_msgs/msg/TrustState.h"
#include "trustfly_msgs/msg/VehicleState.h"
#include "builtin_interfaces/msg/Time.h"

#include <cstddef>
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

// ---- Validators of the messages read as they are (no DDS-free twin) ---------------------------
// Each returns false with *why (if non-null) naming the first problem found.

// A stamp is valid when nanosec < 1e9 (builtin_interfaces/Time).
bool validStamp(const builtin_interfaces::msg::Time& t);

// The range an OperatorInput must lie in: the widest any operator source publishes (sources
// clamp into their own limits before publishing). Inclusive, with a 1e-9 tolerance.
struct OperatorInputLimits {
  double min_forward_mps{0.0};
  double max_forward_mps{2.0};
  double max_yaw_rate_radps{1.0};
  double max_vertical_mps{0.75};
};
// False for a bad stamp, an unknown source, a non-finite or an out-of-range command.
bool validateOperatorInput(const trustfly_msgs::msg::OperatorInput& msg,
                           const OperatorInputLimits& limits, std::string* why);

// False for a bad stamp, a non-finite field, *_since_update sequences of different lengths or
// longer than max_since_update (the consumer's trust window).
bool validateTrustState(const trustfly_msgs::msg::TrustState& msg, std::size_t max_since_update,
                        std::string* why);

// False unless: every size >= 2, size_x * size_y * size_z <= LocalEsdf CAPACITY (no overflow),
// finite origin, finite resolution > 0, a valid stamp and finite distances in the used voxels
// (a scan of at most CAPACITY floats, ~0.1 ms). A valid sample can be read through an EsdfView.
bool validateLocalEsdf(const trustfly_msgs::msg::LocalEsdf& msg, std::string* why);

// What can be checked before a cloud is read: point_count <= PointCloud CAPACITY (else the points
// would be read past the sample) and a valid stamp. The points and the sensor origin are the
// mapper's to check (its `non_finite_points` policy).
bool validatePointCloud(const trustfly_msgs::msg::PointCloud& msg, std::string* why);

// False for a bad stamp, an unknown result code, a non-finite trust, cycle time, weight, safety
// distance or command echo, an infinite trust_spread (NaN is valid: not computed), a negative
// cycle time, or more obstacle_active_samples than optimizer_samples.
bool validatePlannerStatus(const trustfly_msgs::msg::PlannerStatus& msg, std::string* why);

}  // namespace trustfly::dds
