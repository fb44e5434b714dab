#include "trustfly/simulator/quadrotor.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace trustfly::simulator {
namespace {

TEST(SimQuadrotor, HoverAtTrimThrustStaysPutAndLevelFor10s) {
  // GIVEN the default vehicle at rest, level, rotors at the trim speed sqrt(m g / (4 k_f))
  const QuadrotorParams params;
  Quadrotor quad(params);
  QuadrotorState s;
  s.position_W = {1.5, 0.0, 1.0};
  s.rotor_speeds_radps.setConstant(params.hoverRotorSpeed());
  quad.setState(s);
  // WHEN it is integrated open loop for 10 s at 1 kHz with the trim command
  for (int i = 0; i < 10000; ++i) quad.step(1e-3, s.rotor_speeds_radps);
  // THEN it drifts less than 1 mm and stays level
  EXPECT_LT((quad.state().position_W - s.position_W).norm(), 1e-3);
  const Eigen::Vector3d z_B = quad.state().attitude_WB * Eigen::Vector3d::UnitZ();
  EXPECT_LT(std::acos(std::min(1.0, z_B.z())), 1e-6);
  EXPECT_LT(quad.state().body_rates_B.norm(), 1e-9);
  // AND the trim speed sits inside the rotor band with headroom (T/W ~ 2.65)
  EXPECT_GT(params.max_rotor_speed_radps / params.hoverRotorSpeed(), 1.5);
  const double thrust_to_weight =
      4.0 * params.maxRotorThrust() / (params.mass_kg * params.gravity_mps2);
  EXPECT_GT(thrust_to_weight, 2.5);
  EXPECT_LT(thrust_to_weight, 3.0);
}

// Analytic motion that exercises every state block: equal rotor speeds relaxing from w0 to wc
// (first-order lag), vertical thrust 4 k_f w(t)^2 against gravity and linear drag, a horizontal
// velocity decaying through drag, and a constant yaw rate (torque-free spin about a principal
// axis: equal rotor speeds give zero yaw torque).
struct AnalyticCase {
  QuadrotorParams params;
  double w0{300.0}, wc{700.0}, v0x{1.5}, v0z{-0.5}, yaw_rate{2.0};

  AnalyticCase() {
    params.linear_drag_nspm = 1.0;
    params.motor_time_constant_s = 0.05;
    params.min_rotor_speed_radps = 0.0;
  }
  // sum_k G_k exp(-mu_k t) forcing of v_z' + lambda v_z = g(t)
  void at(double t, Eigen::Vector3d* p, Eigen::Vector3d* v, double* w, double* yaw) const {
    const double m = params.mass_kg, lam = params.linear_drag_nspm / m;
    const double tau = params.motor_time_constant_s, delta = w0 - wc, kf = params.thrust_coeff;
    const double G[4] = {4 * kf * wc * wc / m - params.gravity_mps2, 8 * kf * wc * delta / m,
                         4 * kf * delta * delta / m, 0.0};
    const double mu[3] = {0.0, 1.0 / tau, 2.0 / tau};
    double vz = v0z * std::exp(-lam * t), z = v0z * (1.0 - std::exp(-lam * t)) / lam;
    for (int k = 0; k < 3; ++k) {
      // v part: G (e^{-mu t} - e^{-lam t}) / (lam - mu)
      vz += G[k] * (std::exp(-mu[k] * t) - std::exp(-lam * t)) / (lam - mu[k]);
      const double int_mu = mu[k] > 0 ? (1.0 - std::exp(-mu[k] * t)) / mu[k] : t;
      const double int_lam = (1.0 - std::exp(-lam * t)) / lam;
      z += G[k] * (int_mu - int_lam) / (lam - mu[k]);
    }
    *v = {v0x * std::exp(-lam * t), 0.0, vz};
    *p = {v0x * (1.0 - std::exp(-lam * t)) / lam, 0.0, z};
    *w = wc + delta * std::exp(-t / tau);
    *yaw = yaw_rate * t;
  }
};

double integrationError(const AnalyticCase& c, double h, double t_end) {
  Quadrotor quad(c.params);
  QuadrotorState s;
  s.velocity_W = {c.v0x, 0.0, c.v0z};
  s.body_rates_B = {0.0, 0.0, c.yaw_rate};
  s.rotor_speeds_radps.setConstant(c.w0);
  quad.setState(s);
  const RotorSpeeds command = RotorSpeeds::Constant(c.wc);
  const int n = static_cast<int>(std::lround(t_end / h));
  for (int i = 0; i < n; ++i) quad.step(h, command);
  Eigen::Vector3d p, v;
  double w = 0.0, yaw = 0.0;
  c.at(t_end, &p, &v, &w, &yaw);
  const Eigen::Quaterniond q_exact(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  const QuadrotorState& e = quad.state();
  return (e.position_W - p).norm() + (e.velocity_W - v).norm() +
         e.attitude_WB.angularDistance(q_exact) +
         (e.rotor_speeds_radps.array() - w).abs().maxCoeff() / c.wc;
}

TEST(SimQuadrotor, Rk4ErrorShrinksSixteenfoldWhenTheStepHalves) {
  // GIVEN the analytic case and three step sizes
  const AnalyticCase c;
  const double e1 = integrationError(c, 0.008, 0.4);
  const double e2 = integrationError(c, 0.004, 0.4);
  const double e3 = integrationError(c, 0.002, 0.4);
  // THEN each halving cuts the error by about 2^4 = 16 (fourth order), and the error is far
  // above round-off so the ratio is meaningful
  EXPECT_GT(e3, 1e-11);
  EXPECT_NEAR(e1 / e2, 16.0, 3.0) << e1 << " " << e2;
  EXPECT_NEAR(e2 / e3, 16.0, 3.0) << e2 << " " << e3;
}

TEST(SimQuadrotor, MixerRoundTripsAndSaturatesYawFirst) {
  const QuadrotorParams params;
  const Mixer mixer(params);
  // GIVEN a feasible wrench, THEN the rotor speeds reproduce it
  bool saturated = true;
  const Eigen::Vector3d torque(0.05, -0.03, 0.01);
  const RotorSpeeds w = mixer.rotorSpeeds(12.0, torque, &saturated);
  EXPECT_FALSE(saturated);
  const Eigen::Vector4d wrench = mixer.wrench(w);
  EXPECT_NEAR(wrench(0), 12.0, 1e-9);
  EXPECT_NEAR((wrench.tail<3>() - torque).norm(), 0.0, 1e-9);
  // GIVEN an infeasible yaw torque, THEN thrust and roll/pitch are kept, yaw is reduced
  const Eigen::Vector3d big_yaw(0.05, -0.03, 5.0);
  const Eigen::Vector4d clipped = mixer.wrench(mixer.rotorSpeeds(12.0, big_yaw, &saturated));
  EXPECT_TRUE(saturated);
  EXPECT_NEAR(clipped(0), 12.0, 1e-9);
  EXPECT_NEAR(clipped(1), 0.05, 1e-9);
  EXPECT_NEAR(clipped(2), -0.03, 1e-9);
  EXPECT_GT(clipped(3), 0.0);
  EXPECT_LT(clipped(3), 5.0);
  // AND every rotor stays within its speed band
  EXPECT_LE(mixer.rotorSpeeds(100.0, Eigen::Vector3d::Zero()).maxCoeff(),
            params.max_rotor_speed_radps + 1e-9);
  EXPECT_GE(mixer.rotorSpeeds(0.0, Eigen::Vector3d::Zero()).minCoeff(),
            params.min_rotor_speed_radps - 1e-9);
}

TEST(SimQuadrotor, RollTorqueSignsFollowTheRotorLayout) {
  // GIVEN the left rotors (0, 1) faster than the right ones, THEN the body rolls right-side-up
  // about +x_B (tau_x > 0), with no pitch or yaw torque
  const Mixer mixer{QuadrotorParams{}};
  const Eigen::Vector4d wrench = mixer.wrench(RotorSpeeds(620.0, 620.0, 600.0, 600.0));
  EXPECT_GT(wrench(1), 0.0);
  EXPECT_NEAR(wrench(2), 0.0, 1e-12);
  EXPECT_NEAR(wrench(3), 0.0, 1e-12);
}

}  // namespace
}  // namespace trustfly::simulator
