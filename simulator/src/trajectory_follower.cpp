#include "trustfly/simulator/trajectory_follower.hpp"

#include <algorithm>
#include <cmath>

namespace trustfly::simulator {

namespace {

bool finite(const FlatOutput& f) {
  return f.position_W.allFinite() && f.velocity_W.allFinite() && f.acceleration_W.allFinite() &&
         f.jerk_W.allFinite() && f.snap_W.allFinite();
}

Eigen::Vector3d saturate(const Eigen::Vector3d& v, double max_norm) {
  const double n = v.norm();
  return n > max_norm ? Eigen::Vector3d(v * (max_norm / n)) : v;
}

}  // namespace

const char* followerModeName(FollowerMode mode) {
  switch (mode) {
    case FollowerMode::kTracking:
      return "tracking";
    case FollowerMode::kBraking:
      return "braking";
    case FollowerMode::kHover:
      return "hover";
  }
  return "?";
}

TrajectoryFollower::TrajectoryFollower(const FollowerConfig& config) : config_(config) {}

bool TrajectoryFollower::setTrajectory(const Trajectory& trajectory, double now_s,
                                       std::string* why) {
  const char* reason = nullptr;
  if (!trajectory.isValid(&reason)) {
    ++rejected_;
    if (why != nullptr) *why = std::string("invalid trajectory: ") + (reason ? reason : "?");
    return false;
  }
  if (trajectory.endTime() < now_s) {
    ++rejected_;
    if (why != nullptr) *why = "trajectory ended before the present";
    return false;
  }
  if (trajectory.startTime() <= now_s) {
    // Takes over at once; the part before now_s is simply not flown.
    current_ = trajectory;
    has_current_ = true;
    has_pending_ = false;
    return true;
  }
  // Starts later: the current plan (or the fail-safe, if none) flies until then.
  pending_ = trajectory;
  has_pending_ = true;
  return true;
}

void TrajectoryFollower::resetHover(const Eigen::Vector3d& position_W) {
  has_current_ = false;
  has_pending_ = false;
  current_ = Trajectory();
  pending_ = Trajectory();
  last_ = FlatOutput{};
  last_.position_W = position_W;
  has_reference_ = true;
  mode_ = FollowerMode::kHover;
}

void TrajectoryFollower::startBraking() {
  // Brake from the last reference (not from the vehicle) so the reference stays continuous.
  last_.snap_W.setZero();
  mode_ = FollowerMode::kBraking;
}

void TrajectoryFollower::integrateBrake(double dt_s) {
  const Eigen::Vector3d& v = last_.velocity_W;
  const Eigen::Vector3d& a = last_.acceleration_W;
  const double speed = v.norm();
  const double k_v = speed > 0.0 ? std::min(config_.brake_velocity_gain_per_s,
                                            config_.brake_max_deceleration_mps2 / speed)
                                 : config_.brake_velocity_gain_per_s;
  const Eigen::Vector3d a_des = -k_v * v;
  const Eigen::Vector3d j =
      saturate(config_.brake_acceleration_gain_per_s * (a_des - a), config_.brake_max_jerk_mps3);
  // Exact integration with the jerk constant over the step.
  const double h = dt_s;
  last_.position_W += h * v + 0.5 * h * h * a + h * h * h / 6.0 * j;
  last_.velocity_W = v + h * a + 0.5 * h * h * j;
  last_.acceleration_W = a + h * j;
  last_.jerk_W = j;
  last_.snap_W.setZero();
  if (last_.velocity_W.norm() < config_.settle_speed_mps &&
      last_.acceleration_W.norm() < config_.settle_acceleration_mps2) {
    last_.velocity_W.setZero();
    last_.acceleration_W.setZero();
    last_.jerk_W.setZero();
    mode_ = FollowerMode::kHover;
  }
}

FlatOutput TrajectoryFollower::reference(double t_s, double dt_s,
                                         const Eigen::Vector3d& vehicle_position_W,
                                         const Eigen::Vector3d& vehicle_velocity_W) {
  if (has_pending_ && t_s >= pending_.startTime()) {
    current_ = pending_;
    has_current_ = true;
    has_pending_ = false;
  }
  if (has_current_) {
    if (auto flat = current_.flatOutput(t_s); flat && finite(*flat)) {
      last_ = *flat;
      has_reference_ = true;
      mode_ = FollowerMode::kTracking;
      return last_;
    } else if (flat) {
      // Non-finite evaluation: the plan is unusable from here on.
      ++non_finite_;
      has_current_ = false;
    } else if (t_s > current_.endTime()) {
      // Expired: drop it so it can never be extrapolated.
      has_current_ = false;
    }
  }
  if (!has_reference_) {
    // Never had a reference: brake from what the vehicle is doing.
    last_ = FlatOutput{};
    last_.position_W = vehicle_position_W;
    last_.velocity_W = vehicle_velocity_W;
    has_reference_ = true;
    mode_ = FollowerMode::kBraking;
  }
  if (mode_ == FollowerMode::kTracking) {
    startBraking();
  }
  if (mode_ == FollowerMode::kBraking) {
    integrateBrake(std::max(0.0, dt_s));
  }
  return last_;
}

}  // namespace trustfly::simulator
