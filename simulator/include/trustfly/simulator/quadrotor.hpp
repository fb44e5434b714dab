// Quadrotor rigid-body dynamics (SPEC 3.2): position, velocity, attitude quaternion, body rates
// and four rotor speeds, integrated with classical RK4.
//
// Frames: world W is ENU-like with z up (gravity -z); body B is FLU (x forward, y left, z up,
// thrust along +z_B). Rotors sit in an X configuration at azimuths 45, 135, 225, 315 deg
// (front-left, rear-left, rear-right, front-right) at arm_length_m from the centre. Rotor i
// produces thrust k_f w_i^2 along +z_B and a reaction torque s_i k_m w_i^2 about +z_B with
// s = (+1, -1, +1, -1) (diagonal rotors spin the same way). Each rotor follows its commanded
// speed with a first-order lag, w_dot = (w_cmd - w) / motor_time_constant_s, the command being
// clamped to [min_rotor_speed_radps, max_rotor_speed_radps]. Aerodynamic drag is linear in the
// world velocity: F_drag = -linear_drag_nspm * v.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>

namespace trustfly::simulator {

struct QuadrotorParams {
  double mass_kg{1.0};
  Eigen::Vector3d inertia_kgm2{0.0075, 0.0075, 0.0130};  // diagonal of J, body frame
  double arm_length_m{0.17};                             // centre to rotor axis
  double thrust_coeff{6.5e-6};  // k_f [N / (rad/s)^2]; 4 k_f w_max^2 = 26 N, T/W = 2.65
  double torque_coeff{1.0e-7};  // k_m [N m / (rad/s)^2]
  double motor_time_constant_s{0.02};
  double min_rotor_speed_radps{50.0};
  double max_rotor_speed_radps{1000.0};
  double linear_drag_nspm{0.10};  // [N s / m], world-frame linear drag
  double body_radius_m{0.18};     // collision sphere (shared with the planner's clearance)
  double gravity_mps2{9.81};

  // Rotor speed at which the four rotors together carry the weight.
  double hoverRotorSpeed() const;
  double maxRotorThrust() const {
    return thrust_coeff * max_rotor_speed_radps * max_rotor_speed_radps;
  }
  double minRotorThrust() const {
    return thrust_coeff * min_rotor_speed_radps * min_rotor_speed_radps;
  }
};

using RotorSpeeds = Eigen::Vector4d;  // [rad/s], rotor order as in the file comment

struct QuadrotorState {
  Eigen::Vector3d position_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3d velocity_W{Eigen::Vector3d::Zero()};
  Eigen::Quaterniond attitude_WB{Eigen::Quaterniond::Identity()};  // body -> world
  Eigen::Vector3d body_rates_B{Eigen::Vector3d::Zero()};           // [rad/s]
  RotorSpeeds rotor_speeds_radps{RotorSpeeds::Zero()};

  bool isFinite() const;
};

// Time derivative of the state (the quaternion derivative is q_dot = 0.5 q (x) [0, w]).
struct QuadrotorDerivative {
  Eigen::Vector3d velocity_W;
  Eigen::Vector3d acceleration_W;
  Eigen::Vector4d attitude_dot;  // (w, x, y, z)
  Eigen::Vector3d angular_acceleration_B;
  RotorSpeeds rotor_acceleration;
};

// Maps collective thrust and body torques to rotor thrusts and back. Rows of the allocation
// matrix: [T; tau_x; tau_y; tau_z] = A f, f_i = k_f w_i^2.
class Mixer {
 public:
  explicit Mixer(const QuadrotorParams& params);

  // Rotor speed commands for the wrench (thrust [N] along +z_B, torque [N m] in B). Saturation
  // handling keeps, in priority order, collective thrust and roll/pitch torque, and gives up yaw
  // torque first: yaw is scaled down until the rotors fit, then the collective is shifted, then
  // roll/pitch are scaled. *saturated (optional) is true when the wrench was not met exactly.
  RotorSpeeds rotorSpeeds(double thrust_n, const Eigen::Vector3d& torque_B,
                          bool* saturated = nullptr) const;

  // Wrench produced by rotor speeds: (thrust [N], tau_x, tau_y, tau_z [N m]).
  Eigen::Vector4d wrench(const RotorSpeeds& rotor_speeds_radps) const;

 private:
  QuadrotorParams params_;
  Eigen::Matrix4d allocation_;
  Eigen::Matrix4d allocation_inverse_;
};

class Quadrotor {
 public:
  explicit Quadrotor(const QuadrotorParams& params);

  const QuadrotorParams& params() const { return params_; }
  const QuadrotorState& state() const { return state_; }
  void setState(const QuadrotorState& state) { state_ = state; }

  // One RK4 step of dt_s with the rotor speed command held constant over the step. The
  // quaternion is renormalised after the step. Never throws; a non-finite result is left in the
  // state for the caller to detect (QuadrotorState::isFinite()).
  void step(double dt_s, const RotorSpeeds& command_radps);

  // Dynamics f(x, u) at an arbitrary state.
  QuadrotorDerivative derivative(const QuadrotorState& state,
                                 const RotorSpeeds& command_radps) const;

 private:
  QuadrotorParams params_;
  Mixer mixer_;
  QuadrotorState state_;
};

}  // namespace trustfly::simulator
