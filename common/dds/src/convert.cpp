#include "trustfly/dds/convert.hpp"

#include <cmath>

namespace trustfly::dds {

builtin_interfaces::msg::Time timeToMsg(double t_s) {
  builtin_interfaces::msg::Time t;
  const double sec = std::floor(t_s);
  auto ns = static_cast<long long>(std::llround((t_s - sec) * 1e9));
  long long s = static_cast<long long>(sec);
  if (ns >= 1000000000LL) {
    ns -= 1000000000LL;
    ++s;
  }
  t.sec(static_cast<int32_t>(s));
  t.nanosec(static_cast<uint32_t>(ns));
  return t;
}

double timeFromMsg(const builtin_interfaces::msg::Time& t) {
  return static_cast<double>(t.sec()) + 1e-9 * static_cast<double>(t.nanosec());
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

}  // namespace trustfly::dds
