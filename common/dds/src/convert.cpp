#include "trustfly/dds/convert.hpp"

#include "trustfly/common/wire_time.hpp"

#include <cmath>
#include <cstdint>

namespace trustfly::dds {

namespace {

bool fail(std::string* why, const char* reason) {
  if (why != nullptr) *why = reason;
  return false;
}

bool finite(double v) { return std::isfinite(v); }

}  // namespace

bool validStamp(const builtin_interfaces::msg::Time& t) { return t.nanosec() < 1000000000u; }

builtin_interfaces::msg::Time timeToMsg(double t_s) {
  const WireTime w = splitWireTime(t_s);
  builtin_interfaces::msg::Time t;
  t.sec(w.sec);
  t.nanosec(w.nanosec);
  return t;
}

double timeFromMsg(const builtin_interfaces::msg::Time& t) {
  return joinWireTime({t.sec(), t.nanosec()});
}

void toMsg(const VehicleStateSample& in, trustfly_msgs::msg::VehicleState* out) {
  out->stamp(timeToMsg(in.time_s));
  out->sequence_number(in.sequence);
  out->position().x(in.position_W.x());
  out->position().y(in.position_W.y());
  out->position().z(in.position_W.z());
  out->velocity().x(in.velocity_W.x());
  out->velocity().y(in.velocity_W.y());
  out->velocity().z(in.velocity_W.z());
  out->acceleration().x(in.acceleration_W.x());
  out->acceleration().y(in.acceleration_W.y());
  out->acceleration().z(in.acceleration_W.z());
  out->orientation().x(in.attitude_WB.x());
  out->orientation().y(in.attitude_WB.y());
  out->orientation().z(in.attitude_WB.z());
  out->orientation().w(in.attitude_WB.w());
  out->angular_velocity().x(in.body_rates_B.x());
  out->angular_velocity().y(in.body_rates_B.y());
  out->angular_velocity().z(in.body_rates_B.z());
  out->yaw(in.yaw_rad);
  out->collision_count(in.collision_count);
  out->failsafe_hover(in.failsafe_hover);
}

bool fromMsg(const trustfly_msgs::msg::VehicleState& in, VehicleStateSample* out,
             std::string* why) {
  if (!validStamp(in.stamp())) {
    return fail(why, "vehicle state stamp nanosec is not below 1e9");
  }
  VehicleStateSample v;
  v.time_s = timeFromMsg(in.stamp());
  v.sequence = in.sequence_number();
  v.position_W = {in.position().x(), in.position().y(), in.position().z()};
  v.velocity_W = {in.velocity().x(), in.velocity().y(), in.velocity().z()};
  v.acceleration_W = {in.acceleration().x(), in.acceleration().y(), in.acceleration().z()};
  v.attitude_WB = Eigen::Quaterniond(in.orientation().w(), in.orientation().x(),
                                     in.orientation().y(), in.orientation().z());
  v.body_rates_B = {in.angular_velocity().x(), in.angular_velocity().y(),
                    in.angular_velocity().z()};
  v.yaw_rad = in.yaw();
  v.collision_count = in.collision_count();
  v.failsafe_hover = in.failsafe_hover();
  if (!v.position_W.allFinite() || !v.velocity_W.allFinite() || !v.acceleration_W.allFinite() ||
      !v.attitude_WB.coeffs().allFinite() || !v.body_rates_B.allFinite() ||
      !std::isfinite(v.yaw_rad) || !std::isfinite(v.time_s)) {
    if (why) *why = "vehicle state has a non-finite field";
    return false;
  }
  if (std::abs(v.attitude_WB.norm() - 1.0) > 1e-6) {
    if (why) *why = "vehicle state orientation is not a unit quaternion";
    return false;
  }
  *out = v;
  return true;
}

void toMsg(const Trajectory& in, std::uint8_t kind, std::uint64_t sequence,
           std::uint64_t planned_from_sequence, double stamp_s,
           trustfly_msgs::msg::Trajectory* out) {
  out->stamp(timeToMsg(stamp_s));
  out->sequence_number(sequence);
  out->planned_from_sequence(planned_from_sequence);
  out->start_time_s(in.startTime());
  out->kind(kind);
  auto& durations = out->durations_s();
  auto& coeffs = out->coefficients();
  durations.clear();
  coeffs.clear();
  for (const auto& piece : in.pieces()) {
    durations.push_back(piece.duration_s);
    for (int axis = 0; axis < 3; ++axis) {
      for (int k = 0; k < kNumPolynomialCoeffs; ++k) {
        coeffs.push_back(piece.coeffs_W(axis, k));
      }
    }
  }
}

bool fromMsg(const trustfly_msgs::msg::Trajectory& in, Trajectory* out, std::string* why) {
  if (!validStamp(in.stamp())) {
    return fail(why, "trajectory stamp nanosec is not below 1e9");
  }
  if (!(in.start_time_s() >= 0.0)) {
    // Sim time starts at 0: a negative (or NaN) start lies before any present.
    return fail(why, "trajectory start time is negative or not finite");
  }
  const auto& durations = in.durations_s();
  const auto& coeffs = in.coefficients();
  const size_t pieces = durations.size();
  if (pieces == 0 || pieces > static_cast<size_t>(kMaxTrajectoryPieces)) {
    if (why) *why = "trajectory piece count is 0 or above 32";
    return false;
  }
  if (coeffs.size() != pieces * 3 * kNumPolynomialCoeffs) {
    if (why) *why = "trajectory coefficient count does not match its pieces";
    return false;
  }
  std::vector<PolynomialPiece> parts(pieces);
  for (size_t i = 0; i < pieces; ++i) {
    parts[i].duration_s = durations[i];
    for (int axis = 0; axis < 3; ++axis) {
      for (int k = 0; k < kNumPolynomialCoeffs; ++k) {
        parts[i].coeffs_W(axis, k) = coeffs[(i * 3 + static_cast<size_t>(axis)) * kNumPolynomialCoeffs + static_cast<size_t>(k)];
      }
    }
  }
  Trajectory t(in.start_time_s(), std::move(parts));
  const char* reason = nullptr;
  if (!t.isValid(&reason)) {
    if (why) *why = reason;
    return false;
  }
  *out = std::move(t);
  return true;
}

bool validateOperatorInput(const trustfly_msgs::msg::OperatorInput& m,
                           const OperatorInputLimits& limits, std::string* why) {
  namespace C = trustfly_msgs::msg::OperatorInput_Constants;
  if (!validStamp(m.stamp())) {
    return fail(why, "operator input stamp nanosec is not below 1e9");
  }
  if (m.source() > C::SOURCE_ROS2) {
    return fail(why, "operator input has an unknown source");
  }
  const double vx = m.forward_velocity_mps(), w = m.yaw_rate_radps(),
               vz = m.vertical_velocity_mps();
  if (!finite(vx) || !finite(w) || !finite(vz)) {
    return fail(why, "operator input has a non-finite command");
  }
  constexpr double kTol = 1e-9;
  if (vx < limits.min_forward_mps - kTol || vx > limits.max_forward_mps + kTol) {
    return fail(why, "operator input forward_velocity_mps is out of range");
  }
  if (std::abs(w) > limits.max_yaw_rate_radps + kTol) {
    return fail(why, "operator input yaw_rate_radps is out of range");
  }
  if (std::abs(vz) > limits.max_vertical_mps + kTol) {
    return fail(why, "operator input vertical_velocity_mps is out of range");
  }
  return true;
}

bool validateTrustState(const trustfly_msgs::msg::TrustState& m, std::size_t max_since_update,
                        std::string* why) {
  if (!validStamp(m.stamp())) {
    return fail(why, "trust state stamp nanosec is not below 1e9");
  }
  const auto& safety = m.safety_since_update();
  const auto& visibility = m.visibility_since_update();
  if (safety.size() != visibility.size()) {
    return fail(why, "trust state *_since_update lengths differ");
  }
  if (safety.size() > max_since_update) {
    return fail(why, "trust state *_since_update is longer than the trust window");
  }
  const double values[] = {m.trust(), m.safety(), m.visibility(), m.performance_safety(),
                           m.performance_visibility(), m.performance(), m.capability(),
                           m.alpha_star()};
  for (double v : values) {
    if (!finite(v)) return fail(why, "trust state has a non-finite field");
  }
  for (std::size_t i = 0; i < safety.size(); ++i) {
    if (!finite(safety[i]) || !finite(visibility[i])) {
      return fail(why, "trust state has a non-finite *_since_update sample");
    }
  }
  return true;
}

bool validateLocalEsdf(const trustfly_msgs::msg::LocalEsdf& m, std::string* why) {
  constexpr std::uint64_t kCapacity = trustfly_msgs::msg::LocalEsdf_Constants::CAPACITY;
  if (m.size_x() < 2 || m.size_y() < 2 || m.size_z() < 2) {
    return fail(why, "local ESDF window size is below 2 voxels");
  }
  // Sizes are < 2^32 each, so the product of two fits in 64 bits; check before the third.
  const std::uint64_t xy = static_cast<std::uint64_t>(m.size_x()) * m.size_y();
  if (xy > kCapacity || xy * m.size_z() > kCapacity || xy * m.size_z() > m.distance_m().size()) {
    return fail(why, "local ESDF size_x * size_y * size_z exceeds CAPACITY");
  }
  if (!finite(m.origin_x_m()) || !finite(m.origin_y_m()) || !finite(m.origin_z_m())) {
    return fail(why, "local ESDF origin is not finite");
  }
  if (!finite(m.resolution_m()) || !(m.resolution_m() > 0.0)) {
    return fail(why, "local ESDF resolution_m is not finite and > 0");
  }
  if (!validStamp(m.stamp())) {
    return fail(why, "local ESDF stamp nanosec is not below 1e9");
  }
  const float* d = m.distance_m().data();
  const std::size_t n = static_cast<std::size_t>(xy * m.size_z());
  bool non_finite = false;
  for (std::size_t i = 0; i < n; ++i) {
    non_finite |= !std::isfinite(d[i]);  // no early exit: a branch-free scan of the used voxels
  }
  if (non_finite) {
    return fail(why, "local ESDF has a non-finite distance");
  }
  return true;
}

bool validatePointCloud(const trustfly_msgs::msg::PointCloud& m, std::string* why) {
  if (m.point_count() > trustfly_msgs::msg::PointCloud_Constants::CAPACITY ||
      static_cast<std::size_t>(m.point_count()) * 3 > m.points_m().size()) {
    if (why != nullptr) {
      *why = "point_count " + std::to_string(m.point_count()) + " exceeds the capacity " +
             std::to_string(trustfly_msgs::msg::PointCloud_Constants::CAPACITY);
    }
    return false;
  }
  if (!validStamp(m.stamp())) {
    return fail(why, "stamp nanosec out of range");
  }
  return true;
}

bool validatePlannerStatus(const trustfly_msgs::msg::PlannerStatus& s, std::string* why) {
  if (!validStamp(s.stamp())) {
    return fail(why, "planner status stamp nanosec is not below 1e9");
  }
  if (s.result() > trustfly_msgs::msg::PlannerStatus_Constants::RESULT_NO_STATE) {
    return fail(why, "planner status has an unknown result code");
  }
  const double values[] = {s.trust_used(), s.total_ms(), s.lambda_t(), s.lambda_o(),
                           s.command_forward_velocity_mps(), s.command_yaw_rate_radps(),
                           s.command_vertical_velocity_mps(), s.safety_distance_m()};
  for (double v : values) {
    if (!finite(v)) return fail(why, "planner status has a non-finite field");
  }
  if (std::isinf(s.trust_spread())) {  // NaN: not computed
    return fail(why, "planner status has an infinite trust_spread");
  }
  if (s.total_ms() < 0.0) {
    return fail(why, "planner status has a negative cycle time");
  }
  if (s.obstacle_active_samples() > s.optimizer_samples()) {
    return fail(why, "planner status has more obstacle_active_samples than optimizer_samples");
  }
  return true;
}

}  // namespace trustfly::dds
