// The controller's tilt-first attitude error: equal to Lee's SO(3) error for small errors, and
// the full tilt at any yaw error, so a vehicle told to fly backwards keeps tracking while it
// turns about.
#include "test_trajectories.hpp"
#include "trustfly/simulator/controller.hpp"
#include "trustfly/simulator/simulator.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

namespace trustfly::simulator {
namespace {

Eigen::Vector3d leeError(const Eigen::Matrix3d& R, const Eigen::Matrix3d& R_d) {
  return 0.5 * vee(R_d.transpose() * R - R.transpose() * R_d);
}

Eigen::Matrix3d rotation(const Eigen::Vector3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix();
}

TEST(AttitudeError, EqualsLeesErrorToFirstOrder) {
  // GIVEN random attitudes and desired attitudes a small rotation theta away
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Matrix3d R =
        rotation(Eigen::Vector3d(0.5 * normal(rng), 0.5 * normal(rng), 3.0 * normal(rng)));
    const double theta = 1e-3;
    const Eigen::Vector3d direction =
        Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const Eigen::Matrix3d R_d = R * rotation(theta * direction);
    // WHEN both errors are computed
    const Eigen::Vector3d e = tiltPrioritizedAttitudeError(R, R_d);
    const Eigen::Vector3d e_lee = leeError(R, R_d);
    // THEN they agree up to second order (both are -theta * direction to first order)
    EXPECT_LT((e - e_lee).norm(), 2.0 * theta * theta) << i;
    EXPECT_LT((e + theta * direction).norm(), 2.0 * theta * theta) << i;
  }
}

TEST(AttitudeError, KeepsTheWholeTiltAtAnyYawError) {
  // GIVEN a level vehicle at yaw 0 and a desired attitude tilted 0.5 rad about world x,
  // turned by psi about its thrust axis, for psi from 0 to just short of pi
  const double tilt = 0.5;
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (const double psi : {0.0, 1.0, 2.0, 3.0, 3.14}) {
    const Eigen::Matrix3d R_d =
        rotation(Eigen::Vector3d(tilt, 0.0, 0.0)) * rotation(Eigen::Vector3d(0.0, 0.0, psi));
    // WHEN the error is computed
    const Eigen::Vector3d e = tiltPrioritizedAttitudeError(R, R_d);
    // THEN its roll/pitch part is the whole tilt, about body x (the thrust axis tilts towards
    // -y), and its yaw part is the yaw error
    EXPECT_NEAR(e.x(), -tilt, 1e-12) << psi;
    EXPECT_NEAR(e.y(), 0.0, 1e-12) << psi;
    EXPECT_NEAR(e.z(), -psi, 1e-12) << psi;
  }
  // AND Lee's error, at a yaw error near pi, has lost most of that tilt and turned what is left
  // sideways: the failure the split avoids
  const Eigen::Matrix3d R_d =
      rotation(Eigen::Vector3d(tilt, 0.0, 0.0)) * rotation(Eigen::Vector3d(0.0, 0.0, 3.0));
  const Eigen::Vector3d e_lee = leeError(R, R_d);
  EXPECT_LT(std::abs(e_lee.x()), 0.1 * tilt);
}

TEST(AttitudeError, YawErrorIsWrappedToTheShortWay) {
  const Eigen::Matrix3d R = rotation(Eigen::Vector3d(0.0, 0.0, 3.0));
  const Eigen::Matrix3d R_d = rotation(Eigen::Vector3d(0.0, 0.0, -3.0));
  // From yaw 3 to yaw -3 is +0.283 rad the short way, not -6.
  const Eigen::Vector3d e = tiltPrioritizedAttitudeError(R, R_d);
  EXPECT_NEAR(e.z(), -(2.0 * M_PI - 6.0), 1e-12);
  EXPECT_NEAR(e.head<2>().norm(), 0.0, 1e-12);
}

TEST(SimTracking, TracksWhileTurningAboutToFlyBackwards) {
  // GIVEN a vehicle hovering nose along +x, and a reference that accelerates from rest at
  // 4.7 m/s^2 peak towards heading 3.1 rad (backwards, a little sideways), up to 2 m/s: the
  // nose must turn by 3.1 rad while the thrust tilts to accelerate
  constexpr double kHeading = 3.1;
  SimulatorConfig config;
  config.check_ground_contact = false;
  config.start_position_W = Eigen::Vector3d(10.0, 0.0, 1.5);
  config.start_yaw_rad = 0.0;
  Simulator sim(config, ForestWorld{});
  const Eigen::Vector3d direction(std::cos(kHeading), std::sin(kHeading), 0.0);
  const testing::CurveFn line = [&](double t, Eigen::Vector3d d[4]) {
    double s[4];
    testing::rampedPhase(t, 2.0, 0.8, s);  // peak acceleration 1.875 * 2 / 0.8 = 4.7 m/s^2
    for (int k = 0; k < 4; ++k) d[k] = s[k] * direction;
    d[0] += config.start_position_W;
  };
  const Trajectory trajectory = testing::hermiteTrajectory(sim.time(), 0.25, 16, line);
  std::string why;
  ASSERT_TRUE(sim.setTrajectory(trajectory, &why)) << why;
  // WHEN it flies the 4 s
  double max_error = 0.0, max_tilt = 0.0;
  while (sim.time() < trajectory.endTime() - 0.01) {
    ASSERT_TRUE(sim.step());
    const auto ref = trajectory.flatOutput(sim.time());
    max_error = std::max(max_error, (sim.state().position_W - ref->position_W).norm());
    const Eigen::Vector3d z_B = sim.state().attitude_WB * Eigen::Vector3d::UnitZ();
    max_tilt = std::max(max_tilt, std::acos(std::clamp(z_B.z(), -1.0, 1.0)));
  }
  // THEN it tracked to a centimetre or two, tilted little more than 4.7 m/s^2 needs
  // (atan(4.7 / 9.81) = 0.45 rad), and ends facing its direction of flight. (With Lee's error
  // the tilt lags behind the turn: 0.48 m off the reference, tilted 1.04 rad, past the 0.9 rad
  // limit of the commanded tilt.)
  EXPECT_LT(max_error, 0.02);
  EXPECT_LT(max_tilt, 0.55);
  const double yaw = yawOf(sim.state().attitude_WB.toRotationMatrix());
  EXPECT_LT(std::abs(std::remainder(yaw - kHeading, 2.0 * M_PI)), 0.05);
  std::printf("turn about: max error %.4f m, max tilt %.3f rad\n", max_error, max_tilt);
}

}  // namespace
}  // namespace trustfly::simulator
