// Trajectory hand-over and the fail-safe (SPEC 3.2): a new trajectory replaces the current one
// from its start time; when no valid trajectory covers the present (none yet, expired, or its
// evaluation is non-finite) the follower generates a braking reference that decelerates to a
// hover where it stops. A stale plan is never extrapolated.
//
// Braking law (per axis, vector form): the reference velocity v is driven to zero by
//   a_des = -v * min(k_v, a_max / |v|)   (|a_des| <= a_max: bounded deceleration)
//   j     = sat_{j_max}(k_a (a_des - a)) (bounded jerk: smooth onset from the current accel)
// integrated exactly over each physics step (constant jerk). With k_a = 4 k_v the unsaturated
// loop s^2 + k_a s + k_a k_v is critically damped, so the speed decays without reversing.
// From speed v0 the braking distance is below v0 / k_v + a0-dependent terms; the tests bound it.
// When |v| and |a| fall below the settle thresholds the reference snaps to a hover there.
#pragma once

#include "trustfly/common/trajectory.hpp"

#include <cstdint>
#include <string>

namespace trustfly::simulator {

struct FollowerConfig {
  double brake_max_deceleration_mps2{3.5};
  double brake_max_jerk_mps3{12.0};
  double brake_velocity_gain_per_s{2.0};      // k_v
  double brake_acceleration_gain_per_s{8.0};  // k_a
  double settle_speed_mps{0.01};
  double settle_acceleration_mps2{0.05};
};

enum class FollowerMode { kTracking, kBraking, kHover };
const char* followerModeName(FollowerMode mode);

class TrajectoryFollower {
 public:
  explicit TrajectoryFollower(const FollowerConfig& config = FollowerConfig{});

  // Accepts a valid trajectory (Trajectory::isValid) that has not already ended at now_s; it
  // becomes current from its start time (until then the previous one, if any, keeps flying).
  // Returns false and fills *why (if non-null) otherwise; the current plan is unchanged.
  bool setTrajectory(const Trajectory& trajectory, double now_s, std::string* why = nullptr);

  // Reference at time t_s. Call with non-decreasing t_s (once per physics step); dt_s is the
  // step since the previous call and integrates the braking reference. The current vehicle
  // position/velocity seed the brake when there was never a reference.
  FlatOutput reference(double t_s, double dt_s, const Eigen::Vector3d& vehicle_position_W,
                       const Eigen::Vector3d& vehicle_velocity_W);

  // Forget every plan and hover at position_W.
  void resetHover(const Eigen::Vector3d& position_W);

  FollowerMode mode() const { return mode_; }
  std::uint64_t rejectedCount() const { return rejected_; }
  std::uint64_t nonFiniteEvaluations() const { return non_finite_; }
  bool hasTrajectory() const { return has_current_; }

 private:
  void startBraking();
  void integrateBrake(double dt_s);

  FollowerConfig config_;
  Trajectory current_;
  Trajectory pending_;
  bool has_current_{false};
  bool has_pending_{false};
  bool has_reference_{false};
  FollowerMode mode_{FollowerMode::kHover};
  FlatOutput last_;  // last reference issued (tracking or braking)
  std::uint64_t rejected_{0};
  std::uint64_t non_finite_{0};
};

}  // namespace trustfly::simulator
