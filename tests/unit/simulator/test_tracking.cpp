#include "test_trajectories.hpp"
#include "trustfly/simulator/simulator.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace trustfly::simulator {
namespace {

using testing::compose;
using testing::hermiteTrajectory;
using testing::rampedPhase;

struct TrackingResult {
  double rms_error_m{0.0};
  double max_error_m{0.0};
  double max_speed_mps{0.0};
  double max_yaw_error_rad{0.0};  // vehicle heading vs reference velocity heading
  std::uint64_t saturated_steps{0};
  bool ok{false};
};

// Flies `curve` (starting at rest at curve(0)) for `duration_s` and measures the position error
// against the reference after `settle_s`.
TrackingResult fly(const testing::CurveFn& curve, double piece_s, int pieces, double settle_s) {
  SimulatorConfig config;
  config.check_ground_contact = false;
  Eigen::Vector3d d0[4];
  curve(0.0, d0);
  config.start_position_W = d0[0];
  Eigen::Vector3d d_early[4];
  curve(0.5, d_early);
  config.start_yaw_rad = std::atan2(d_early[1].y(), d_early[1].x());
  Simulator sim(config, ForestWorld{});
  const Trajectory trajectory = hermiteTrajectory(sim.time(), piece_s, pieces, curve);
  EXPECT_TRUE(trajectory.isValid());
  std::string why;
  EXPECT_TRUE(sim.setTrajectory(trajectory, &why)) << why;
  TrackingResult r;
  double sum_sq = 0.0;
  int samples = 0;
  const double end = trajectory.endTime() - 0.01;
  while (sim.time() < end) {
    if (!sim.step()) return r;
    if (sim.time() < settle_s) continue;
    const auto ref = trajectory.flatOutput(sim.time());
    const double e = (sim.state().position_W - ref->position_W).norm();
    sum_sq += e * e;
    ++samples;
    r.max_error_m = std::max(r.max_error_m, e);
    r.max_speed_mps = std::max(r.max_speed_mps, ref->velocity_W.norm());
    const double heading = std::atan2(ref->velocity_W.y(), ref->velocity_W.x());
    const double yaw = yawOf(sim.state().attitude_WB.toRotationMatrix());
    r.max_yaw_error_rad =
        std::max(r.max_yaw_error_rad, std::abs(std::remainder(yaw - heading, 2.0 * M_PI)));
  }
  r.rms_error_m = std::sqrt(sum_sq / samples);
  r.saturated_steps = sim.saturatedSteps();
  r.ok = sim.ok() && sim.followerMode() == FollowerMode::kTracking;
  return r;
}

// Error bound. The reference's jerk on the 2 m circle at 2 m/s is v^3 / r^2 = 2 m/s^3. Without
// the body-rate (jerk) feed-forward the attitude loop lags the reference by about
// k_Omega / k_R = 32 / 400 = 80 ms, an acceleration error of 0.08 * 2 = 0.16 m/s^2 and, through
// k_x = 16 / s^2, a position error of ~1 cm (measured: 9.6 mm). With it, what remains is the
// 20 ms motor lag and the omitted Omega_d_dot term (measured: 0.9 mm circle, 0.5 mm eight).
// Without the acceleration feed-forward the error would be a / k_x ~ 12 cm. The 5 mm RMS bound
// sits between "feed-forward working" and "jerk feed-forward broken", so the test catches both.
constexpr double kRmsBound_m = 0.005;

TEST(SimTracking, CircleAt2mpsTracksToMillimetresWithoutSaturation) {
  // GIVEN a 2 m radius circle flown at 2 m/s (after a 2 s smooth ramp) at 1.5 m altitude
  const double radius = 2.0, speed = 2.0;
  const testing::CurveFn circle = [&](double t, Eigen::Vector3d d[4]) {
    double th[4];
    rampedPhase(t, speed / radius, 2.0, th);
    const double c = std::cos(th[0]), s = std::sin(th[0]);
    const Eigen::Vector3d P[4] = {{10.0 + radius * c, radius * s, 1.5},
                                  {-radius * s, radius * c, 0.0},
                                  {-radius * c, -radius * s, 0.0},
                                  {radius * s, -radius * c, 0.0}};
    compose(P, th, d);
  };
  // WHEN the simulator tracks it for 9.6 s (32 pieces of 0.3 s, more than one full lap)
  const TrackingResult r = fly(circle, 0.3, 32, 3.0);
  // THEN the vehicle stayed in tracking mode, the error is centimetre level, no rotor saturated
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.max_speed_mps, 2.0, 1e-3);
  EXPECT_LT(r.rms_error_m, kRmsBound_m);
  EXPECT_LT(r.max_error_m, 2.0 * kRmsBound_m);
  EXPECT_EQ(r.saturated_steps, 0u);
  // AND the nose follows the velocity direction
  EXPECT_LT(r.max_yaw_error_rad, 0.05);
  std::printf("circle: rms %.4f m, max %.4f m, yaw %.4f rad\n", r.rms_error_m, r.max_error_m,
              r.max_yaw_error_rad);
}

TEST(SimTracking, FigureEightAt2mpsTracksToMillimetresWithoutSaturation) {
  // GIVEN a figure-eight (Gerono lemniscate, 6 m x 2 m) whose peak speed is 2 m/s, with a
  // gentle altitude wave so z is exercised too
  const double A = 3.0, B = 2.0;                       // x = A sin(th), y = B/2 sin(2 th)
  const double rate = 2.0 / std::sqrt(A * A + B * B);  // |dp/dth| peaks at th = 0
  const testing::CurveFn eight = [&](double t, Eigen::Vector3d d[4]) {
    double th[4];
    rampedPhase(t, rate, 2.0, th);
    const double s = std::sin(th[0]), c = std::cos(th[0]);
    const double s2 = std::sin(2 * th[0]), c2 = std::cos(2 * th[0]);
    const Eigen::Vector3d P[4] = {{20.0 + A * s, 0.5 * B * s2, 1.5 + 0.2 * s},
                                  {A * c, B * c2, 0.2 * c},
                                  {-A * s, -2 * B * s2, -0.2 * s},
                                  {-A * c, -4 * B * c2, -0.2 * c}};
    compose(P, th, d);
  };
  // WHEN the simulator tracks it for 16 s (32 pieces of 0.5 s, more than one full loop)
  const TrackingResult r = fly(eight, 0.5, 32, 3.0);
  // THEN as for the circle
  ASSERT_TRUE(r.ok);
  EXPECT_GT(r.max_speed_mps, 1.9);
  EXPECT_LT(r.max_speed_mps, 2.05);
  EXPECT_LT(r.rms_error_m, kRmsBound_m);
  EXPECT_LT(r.max_error_m, 2.0 * kRmsBound_m);
  EXPECT_EQ(r.saturated_steps, 0u);
  EXPECT_LT(r.max_yaw_error_rad, 0.05);
  std::printf("figure-eight: rms %.4f m, max %.4f m, yaw %.4f rad\n", r.rms_error_m, r.max_error_m,
              r.max_yaw_error_rad);
}

TEST(SimTracking, ClosedLoopHoverWithoutAnyTrajectoryStaysWithinAMillimetre) {
  // GIVEN the simulator at its start pose and no trajectory at all
  Simulator sim(SimulatorConfig{}, ForestWorld{});
  const Eigen::Vector3d start = sim.state().position_W;
  // WHEN 10 s pass
  ASSERT_TRUE(sim.advance(10.0));
  // THEN it hovers in place, level, in hover mode
  EXPECT_NEAR(sim.time(), 10.0, 1e-9);
  EXPECT_LT((sim.state().position_W - start).norm(), 1e-3);
  const Eigen::Vector3d z_B = sim.state().attitude_WB * Eigen::Vector3d::UnitZ();
  EXPECT_GT(z_B.z(), std::cos(1e-4));
  EXPECT_EQ(sim.followerMode(), FollowerMode::kHover);
  EXPECT_EQ(sim.collisionCount(), 0u);
}

}  // namespace
}  // namespace trustfly::simulator
