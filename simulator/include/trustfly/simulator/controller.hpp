// SE(3) geometric tracking controller: T. Lee, M. Leok, N. H. McClamroch, "Geometric tracking
// control of a quadrotor UAV on SE(3)", CDC 2010, with the differential-flatness feed-forward of
// D. Mellinger, V. Kumar, "Minimum snap trajectory generation and control for quadrotors",
// ICRA 2011: the reference acceleration enters the force, the reference jerk gives the desired
// body rates. Yaw follows the direction of the reference velocity and is held when slow.
//
// Gains are normalised (per unit mass / per unit inertia), so they read as squared natural
// frequencies and damping rates and stay valid when the vehicle's mass or inertia changes.
#pragma once

#include "trustfly/common/trajectory.hpp"
#include "trustfly/simulator/quadrotor.hpp"

namespace trustfly::simulator {

struct ControllerConfig {
  double position_gain_per_s2{16.0};     // k_x / m
  double velocity_gain_per_s{8.0};       // k_v / m
  double attitude_gain_per_s2{400.0};    // k_R / J (roll, pitch)
  double rate_gain_per_s{32.0};          // k_Omega / J (roll, pitch)
  double yaw_gain_per_s2{36.0};          // k_R / J (yaw): small, the yaw torque authority is small
  double yaw_rate_gain_per_s{12.0};      // k_Omega / J (yaw)
  double yaw_follow_min_speed_mps{0.3};  // below this horizontal speed the yaw is held...
  // ...and turns at the operator's yaw-rate command (ControlReference::hover_yaw_rate_radps):
  // a hovering vehicle facing a trunk can turn on the spot to look for a way round it.
  bool hover_yaw_follows_operator{true};
  double max_tilt_rad{0.9};              // the commanded thrust direction is limited to this tilt
  bool drag_feedforward{true};           // add linear_drag_nspm * v_ref to the force
};

// The reference the controller tracks at one instant.
struct ControlReference {
  FlatOutput flat;  // position..snap, world frame
  // The operator's yaw-rate command [rad/s], followed while the reference is slow (see
  // ControllerConfig::hover_yaw_follows_operator), integrated over dt_s per compute().
  double hover_yaw_rate_radps{0.0};
  double dt_s{0.0};
};

struct ControlOutput {
  RotorSpeeds rotor_speeds_radps{RotorSpeeds::Zero()};
  double thrust_n{0.0};
  Eigen::Vector3d torque_B{Eigen::Vector3d::Zero()};
  Eigen::Matrix3d R_WB_desired{Eigen::Matrix3d::Identity()};
  double yaw_desired_rad{0.0};
  bool saturated{false};  // the mixer could not meet the wrench exactly
};

class SE3Controller {
 public:
  SE3Controller(const ControllerConfig& config, const QuadrotorParams& params);

  // Rotor speed commands for the state and reference. Never throws; non-finite inputs give a
  // non-finite output the caller must reject (the simulator reports it as an error).
  ControlOutput compute(const QuadrotorState& state, const ControlReference& reference);

  // Yaw to hold while the reference is slow (set at reset / hover).
  void setHeldYaw(double yaw_rad) { held_yaw_rad_ = yaw_rad; }
  double heldYaw() const { return held_yaw_rad_; }

 private:
  ControllerConfig config_;
  QuadrotorParams params_;
  Mixer mixer_;
  double held_yaw_rad_{0.0};
};

// vee map of a skew-symmetric matrix.
inline Eigen::Vector3d vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

// Yaw of a rotation (ZYX convention), [rad].
double yawOf(const Eigen::Matrix3d& R_WB);

// Attitude error of the controller, body frame, in the sign of Lee's e_R (torque = -k_R e_R):
// x, y = the rotation that tilts the present thrust axis onto the desired one (its axis normal
// to body z), z = minus the remaining yaw about it, in (-pi, pi]. Equals Lee's
// vee(R_d^T R - R^T R_d) / 2 to first order; keeps the full tilt at any yaw error.
Eigen::Vector3d tiltPrioritizedAttitudeError(const Eigen::Matrix3d& R_WB,
                                             const Eigen::Matrix3d& R_WB_desired);

}  // namespace trustfly::simulator
