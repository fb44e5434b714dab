#include "trustfly/simulator/controller.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace trustfly::simulator {

double yawOf(const Eigen::Matrix3d& R_WB) { return std::atan2(R_WB(1, 0), R_WB(0, 0)); }

Eigen::Vector3d tiltPrioritizedAttitudeError(const Eigen::Matrix3d& R_WB,
                                             const Eigen::Matrix3d& R_WB_desired) {
  const Eigen::Vector3d b3 = R_WB.col(2);
  const Eigen::Vector3d b3_desired = R_WB_desired.col(2);
  const Eigen::Vector3d axis_W = b3.cross(b3_desired);
  const double sin_tilt = axis_W.norm();
  const double tilt_rad = std::atan2(sin_tilt, b3.dot(b3_desired));
  Eigen::Vector3d tilt_W = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_tilt = Eigen::Matrix3d::Identity();
  if (sin_tilt > 1e-12) {
    const Eigen::Vector3d unit_axis_W = axis_W / sin_tilt;
    tilt_W = tilt_rad * unit_axis_W;
    R_tilt = Eigen::AngleAxisd(tilt_rad, unit_axis_W).toRotationMatrix();
  } else if (tilt_rad > 1.0) {
    // Thrust axis exactly reversed: tilt about body x (any axis normal to b3 will do).
    tilt_W = tilt_rad * R_WB.col(0);
    R_tilt = Eigen::AngleAxisd(tilt_rad, R_WB.col(0)).toRotationMatrix();
  }
  // Present attitude tilted onto the desired thrust axis; what is left is a turn about it.
  const Eigen::Matrix3d yaw_only = (R_tilt * R_WB).transpose() * R_WB_desired;
  const double yaw_error_rad = std::atan2(yaw_only(1, 0), yaw_only(0, 0));
  Eigen::Vector3d e_R = -(R_WB.transpose() * tilt_W);
  e_R.z() -= yaw_error_rad;
  return e_R;
}

SE3Controller::SE3Controller(const ControllerConfig& config, const QuadrotorParams& params)
    : config_(config), params_(params), mixer_(params) {}

ControlOutput SE3Controller::compute(const QuadrotorState& state,
                                     const ControlReference& reference) {
  ControlOutput out;
  const FlatOutput& ref = reference.flat;
  const double m = params_.mass_kg;
  const Eigen::Vector3d e3(0.0, 0.0, 1.0);
  const Eigen::Matrix3d R = state.attitude_WB.toRotationMatrix();

  // Yaw along the reference velocity; held when the reference is slow so hovering does not spin,
  // except that it turns at the operator's yaw-rate command then (turning on the spot).
  const double speed_xy = ref.velocity_W.head<2>().norm();
  double yaw_rate_ref = 0.0;
  if (speed_xy >= config_.yaw_follow_min_speed_mps) {
    held_yaw_rad_ = std::atan2(ref.velocity_W.y(), ref.velocity_W.x());
    // d/dt atan2(vy, vx) = (vx ay - vy ax) / |v_xy|^2
    yaw_rate_ref = (ref.velocity_W.x() * ref.acceleration_W.y() -
                    ref.velocity_W.y() * ref.acceleration_W.x()) /
                   (speed_xy * speed_xy);
  } else if (config_.hover_yaw_follows_operator && reference.hover_yaw_rate_radps != 0.0 &&
             std::isfinite(reference.hover_yaw_rate_radps) && reference.dt_s > 0.0) {
    yaw_rate_ref = reference.hover_yaw_rate_radps;
    const double yaw = held_yaw_rad_ + yaw_rate_ref * reference.dt_s;
    held_yaw_rad_ = std::atan2(std::sin(yaw), std::cos(yaw));
  }
  const double yaw = held_yaw_rad_;
  out.yaw_desired_rad = yaw;

  // Desired force (Lee eq. 12 with the flatness feed-forward m a_ref and drag compensation).
  const Eigen::Vector3d e_x = state.position_W - ref.position_W;
  const Eigen::Vector3d e_v = state.velocity_W - ref.velocity_W;
  Eigen::Vector3d force_W = -m * config_.position_gain_per_s2 * e_x -
                            m * config_.velocity_gain_per_s * e_v + m * params_.gravity_mps2 * e3 +
                            m * ref.acceleration_W;
  if (config_.drag_feedforward) {
    force_W += params_.linear_drag_nspm * ref.velocity_W;
  }
  // Keep the thrust direction within max_tilt and pointing up: a large position error must not
  // flip the vehicle.
  if (force_W.z() < 0.1 * m * params_.gravity_mps2) {
    force_W.z() = 0.1 * m * params_.gravity_mps2;
  }
  const double max_horizontal = force_W.z() * std::tan(config_.max_tilt_rad);
  const double horizontal = force_W.head<2>().norm();
  if (horizontal > max_horizontal) {
    force_W.head<2>() *= max_horizontal / horizontal;
  }

  const double force_norm = force_W.norm();
  const Eigen::Vector3d b3 = force_W / force_norm;
  const Eigen::Vector3d b1c(std::cos(yaw), std::sin(yaw), 0.0);
  Eigen::Vector3d b2 = b3.cross(b1c);
  const double b2_norm = b2.norm();
  b2 = b2_norm > 1e-6 ? Eigen::Vector3d(b2 / b2_norm) : Eigen::Vector3d(R.col(1));
  const Eigen::Vector3d b1 = b2.cross(b3);
  Eigen::Matrix3d R_d;
  R_d.col(0) = b1;
  R_d.col(1) = b2;
  R_d.col(2) = b3;
  out.R_WB_desired = R_d;

  // Desired body rates from the jerk (Mellinger & Kumar eq. 7): h = m/f (j - (b3 . j) b3),
  // Omega_d = (-h . b2, h . b1, yaw_rate * e3 . b3).
  const Eigen::Vector3d h = (m / force_norm) * (ref.jerk_W - b3.dot(ref.jerk_W) * b3);
  const Eigen::Vector3d omega_d(-h.dot(b2), h.dot(b1), yaw_rate_ref * b3.z());

  // Attitude error, tilt first (the reduced-attitude split of Brescianini & D'Andrea 2018, as in
  // PX4's attitude controller): the rotation that brings the thrust axis onto b3 and the yaw
  // about it are taken apart, the tilt in the body x-y plane and the yaw about body z. To first
  // order it equals Lee's e_R = vee(R_d^T R - R^T R_d) / 2 (eq. 10); unlike it, a large yaw
  // error (up to pi, where Lee's error vanishes and turns the tilt error sideways) leaves the
  // tilt the position loop asks for intact.
  const Eigen::Vector3d e_R = tiltPrioritizedAttitudeError(R, R_d);
  const Eigen::Matrix3d R_rel = R.transpose() * R_d;
  const Eigen::Vector3d omega_d_B = R_rel * omega_d;
  const Eigen::Vector3d e_omega = state.body_rates_B - omega_d_B;

  const Eigen::Vector3d& J = params_.inertia_kgm2;
  const Eigen::Vector3d k_R(config_.attitude_gain_per_s2, config_.attitude_gain_per_s2,
                            config_.yaw_gain_per_s2);
  const Eigen::Vector3d k_w(config_.rate_gain_per_s, config_.rate_gain_per_s,
                            config_.yaw_rate_gain_per_s);
  const Eigen::Vector3d& w = state.body_rates_B;
  // Lee eq. 13 with Omega_d_dot = 0 (it needs the snap; the rate loop absorbs it).
  const Eigen::Vector3d torque = -J.cwiseProduct(k_R.cwiseProduct(e_R)) -
                                 J.cwiseProduct(k_w.cwiseProduct(e_omega)) +
                                 w.cross(J.cwiseProduct(w)) - J.cwiseProduct(w.cross(omega_d_B));

  out.thrust_n = std::max(0.0, force_W.dot(R.col(2)));
  out.torque_B = torque;
  out.rotor_speeds_radps = mixer_.rotorSpeeds(out.thrust_n, torque, &out.saturated);
  return out;
}

}  // namespace trustfly::simulator
