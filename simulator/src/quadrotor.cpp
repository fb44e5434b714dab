#include "trustfly/simulator/quadrotor.hpp"

#include <algorithm>
#include <cmath>

namespace trustfly::simulator {

namespace {

constexpr std::array<double, 4> kRotorSpin{+1.0, -1.0, +1.0, -1.0};

QuadrotorState addScaled(const QuadrotorState& s, const QuadrotorDerivative& d, double h) {
  QuadrotorState out;
  out.position_W = s.position_W + h * d.velocity_W;
  out.velocity_W = s.velocity_W + h * d.acceleration_W;
  const Eigen::Vector4d q = s.attitude_WB.coeffs();  // Eigen stores (x, y, z, w)
  out.attitude_WB.coeffs() = q + h * Eigen::Vector4d(d.attitude_dot(1), d.attitude_dot(2),
                                                     d.attitude_dot(3), d.attitude_dot(0));
  out.body_rates_B = s.body_rates_B + h * d.angular_acceleration_B;
  out.rotor_speeds_radps = s.rotor_speeds_radps + h * d.rotor_acceleration;
  return out;
}

}  // namespace

double QuadrotorParams::hoverRotorSpeed() const {
  return std::sqrt(mass_kg * gravity_mps2 / (4.0 * thrust_coeff));
}

bool QuadrotorState::isFinite() const {
  return position_W.allFinite() && velocity_W.allFinite() && attitude_WB.coeffs().allFinite() &&
         body_rates_B.allFinite() && rotor_speeds_radps.allFinite();
}

Mixer::Mixer(const QuadrotorParams& params) : params_(params) {
  const double a = params.arm_length_m / std::sqrt(2.0);
  // Rotor positions (x, y) in B: front-left, rear-left, rear-right, front-right.
  const std::array<double, 4> x{+a, -a, -a, +a};
  const std::array<double, 4> y{+a, +a, -a, -a};
  const double km_over_kf = params.torque_coeff / params.thrust_coeff;
  for (int i = 0; i < 4; ++i) {
    allocation_(0, i) = 1.0;
    allocation_(1, i) = y[static_cast<size_t>(i)];  // tau = r x (0, 0, f)
    allocation_(2, i) = -x[static_cast<size_t>(i)];
    allocation_(3, i) = kRotorSpin[static_cast<size_t>(i)] * km_over_kf;
  }
  allocation_inverse_ = allocation_.inverse();
}

RotorSpeeds Mixer::rotorSpeeds(double thrust_n, const Eigen::Vector3d& torque_B,
                               bool* saturated) const {
  const double f_min = params_.minRotorThrust();
  const double f_max = params_.maxRotorThrust();
  const Eigen::Vector4d f_collective = allocation_inverse_.col(0) * thrust_n;
  const Eigen::Vector4d f_roll_pitch =
      allocation_inverse_.col(1) * torque_B.x() + allocation_inverse_.col(2) * torque_B.y();
  const Eigen::Vector4d f_yaw = allocation_inverse_.col(3) * torque_B.z();
  bool clipped = false;

  // 1) Collective + roll/pitch; shift the collective, then scale roll/pitch, to fit.
  Eigen::Vector4d f = f_collective + f_roll_pitch;
  const double span = f.maxCoeff() - f.minCoeff();
  if (span > f_max - f_min) {
    const double scale = (f_max - f_min) / span;
    f = f_collective + scale * f_roll_pitch;
    clipped = true;
  }
  if (f.maxCoeff() > f_max) {
    f.array() -= f.maxCoeff() - f_max;
    clipped = true;
  } else if (f.minCoeff() < f_min) {
    f.array() += f_min - f.minCoeff();
    clipped = true;
  }
  // 2) Largest yaw fraction in [0, 1] that keeps every rotor inside [f_min, f_max].
  double yaw_scale = 1.0;
  for (int i = 0; i < 4; ++i) {
    const double dy = f_yaw(i);
    if (dy > 0.0) {
      yaw_scale = std::min(yaw_scale, std::max(0.0, (f_max - f(i)) / dy));
    } else if (dy < 0.0) {
      yaw_scale = std::min(yaw_scale, std::max(0.0, (f_min - f(i)) / dy));
    }
  }
  if (yaw_scale < 1.0) {
    clipped = true;
  }
  f += yaw_scale * f_yaw;

  RotorSpeeds w;
  for (int i = 0; i < 4; ++i) {
    const double fi = std::clamp(f(i), f_min, f_max);
    w(i) = std::sqrt(fi / params_.thrust_coeff);
  }
  if (saturated != nullptr) {
    *saturated = clipped;
  }
  return w;
}

Eigen::Vector4d Mixer::wrench(const RotorSpeeds& rotor_speeds_radps) const {
  const Eigen::Vector4d f = params_.thrust_coeff * rotor_speeds_radps.array().square().matrix();
  return allocation_ * f;
}

Quadrotor::Quadrotor(const QuadrotorParams& params) : params_(params), mixer_(params) {}

QuadrotorDerivative Quadrotor::derivative(const QuadrotorState& s,
                                          const RotorSpeeds& command_radps) const {
  QuadrotorDerivative d;
  const Eigen::Vector4d wrench = mixer_.wrench(s.rotor_speeds_radps);
  // The quaternion is not unit inside an RK4 stage; normalise for the rotation only.
  const Eigen::Matrix3d R_WB = s.attitude_WB.normalized().toRotationMatrix();
  d.velocity_W = s.velocity_W;
  d.acceleration_W =
      (R_WB.col(2) * wrench(0) - params_.linear_drag_nspm * s.velocity_W) / params_.mass_kg -
      Eigen::Vector3d(0.0, 0.0, params_.gravity_mps2);
  // q_dot = 0.5 q (x) (0, w)
  const Eigen::Quaterniond& q = s.attitude_WB;
  const Eigen::Vector3d& w = s.body_rates_B;
  d.attitude_dot << 0.5 * (-q.x() * w.x() - q.y() * w.y() - q.z() * w.z()),
      0.5 * (q.w() * w.x() + q.y() * w.z() - q.z() * w.y()),
      0.5 * (q.w() * w.y() + q.z() * w.x() - q.x() * w.z()),
      0.5 * (q.w() * w.z() + q.x() * w.y() - q.y() * w.x());
  // Euler's equations: J w_dot = tau - w x J w.
  const Eigen::Vector3d Jw = params_.inertia_kgm2.cwiseProduct(w);
  d.angular_acceleration_B = (wrench.tail<3>() - w.cross(Jw)).cwiseQuotient(params_.inertia_kgm2);
  const RotorSpeeds command =
      command_radps.cwiseMax(params_.min_rotor_speed_radps).cwiseMin(params_.max_rotor_speed_radps);
  d.rotor_acceleration = (command - s.rotor_speeds_radps) / params_.motor_time_constant_s;
  return d;
}

void Quadrotor::step(double dt_s, const RotorSpeeds& command_radps) {
  const QuadrotorDerivative k1 = derivative(state_, command_radps);
  const QuadrotorDerivative k2 = derivative(addScaled(state_, k1, 0.5 * dt_s), command_radps);
  const QuadrotorDerivative k3 = derivative(addScaled(state_, k2, 0.5 * dt_s), command_radps);
  const QuadrotorDerivative k4 = derivative(addScaled(state_, k3, dt_s), command_radps);
  QuadrotorDerivative sum;
  sum.velocity_W = k1.velocity_W + 2.0 * k2.velocity_W + 2.0 * k3.velocity_W + k4.velocity_W;
  sum.acceleration_W =
      k1.acceleration_W + 2.0 * k2.acceleration_W + 2.0 * k3.acceleration_W + k4.acceleration_W;
  sum.attitude_dot =
      k1.attitude_dot + 2.0 * k2.attitude_dot + 2.0 * k3.attitude_dot + k4.attitude_dot;
  sum.angular_acceleration_B = k1.angular_acceleration_B + 2.0 * k2.angular_acceleration_B +
                               2.0 * k3.angular_acceleration_B + k4.angular_acceleration_B;
  sum.rotor_acceleration = k1.rotor_acceleration + 2.0 * k2.rotor_acceleration +
                           2.0 * k3.rotor_acceleration + k4.rotor_acceleration;
  state_ = addScaled(state_, sum, dt_s / 6.0);
  state_.attitude_WB.normalize();
  // The first-order lag cannot leave the admissible band; clamp away RK4 round-off only.
  state_.rotor_speeds_radps = state_.rotor_speeds_radps.cwiseMax(0.0);
}

}  // namespace trustfly::simulator
