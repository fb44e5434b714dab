#include "test_trajectories.hpp"
#include "trustfly/simulator/simulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace trustfly::simulator {
namespace {

// Straight flight along +x at 1 m altitude: smooth ramp to 2 m/s over 1.5 s, then cruise.
Trajectory straightLine(double start_time_s, double x0, int pieces) {
  return testing::hermiteTrajectory(
      start_time_s, 0.25, pieces, [x0](double t, Eigen::Vector3d d[4]) {
        double th[4];
        testing::rampedPhase(t, 2.0, 1.5, th);
        for (int k = 0; k < 4; ++k) d[k] = Eigen::Vector3d(k == 0 ? x0 + th[0] : th[k], 0.0, 0.0);
        d[0].z() = 1.0;
      });
}

// Braking bound: the unsaturated brake loop travels exactly v0 / k_v = 1.0 m from 2 m/s; the
// jerk-limited onset adds at most v0 * a_max / j_max = 0.58 m, and the vehicle's tracking lag a
// few centimetres. An extrapolating follower would cover 2 m per second instead.
constexpr double kBrakeBound_m = 1.7;

TEST(SimFailSafe, PlanStopsArrivingAt2mpsVehicleStopsWithinBoundAndMissesTreeBeyond) {
  // GIVEN a vehicle cruising at 2 m/s on a plan that ends at t = 4 s, and a tree whose
  // surface lies 0.3 m beyond the braking bound (measured from where the plan ends)
  SimulatorConfig config;
  const double x0 = config.start_position_W.x();
  const Trajectory plan = straightLine(0.0, x0, 16);  // 4 s
  const double x_end = plan.flatOutput(plan.endTime())->position_W.x();
  ForestWorld world;
  const double radius = 0.3;
  world.trees.push_back(Tree{x_end + kBrakeBound_m + 0.3 + config.quadrotor.body_radius_m + radius,
                             0.0, radius, 4.0});
  Simulator sim(config, world);
  std::string why;
  ASSERT_TRUE(sim.setTrajectory(plan, &why)) << why;
  // WHEN no trajectory arrives after the plan ends and 6 s more pass
  ASSERT_TRUE(sim.advance(plan.endTime() - 0.001));
  EXPECT_EQ(sim.followerMode(), FollowerMode::kTracking);
  EXPECT_NEAR(sim.state().velocity_W.x(), 2.0, 0.05);
  double max_x = -std::numeric_limits<double>::infinity();
  double max_decel = 0.0;
  while (sim.time() < plan.endTime() + 6.0) {
    ASSERT_TRUE(sim.step());
    max_x = std::max(max_x, sim.state().position_W.x());
    max_decel = std::max(max_decel, -sim.lastReference().acceleration_W.x());
  }
  // THEN it braked to a hover (reference and vehicle at rest) within the bound
  EXPECT_EQ(sim.followerMode(), FollowerMode::kHover);
  EXPECT_LT(sim.state().velocity_W.norm(), 0.01);
  EXPECT_LT(max_x - x_end, kBrakeBound_m);
  std::printf("braking distance from 2 m/s: %.3f m\n", max_x - x_end);
  EXPECT_GT(max_x - x_end, 0.5) << "it did brake, not stop dead";
  // AND the braking reference respected its deceleration limit, stayed level and on course
  EXPECT_LE(max_decel, config.failsafe.brake_max_deceleration_mps2 + 1e-6);
  EXPECT_NEAR(sim.state().position_W.z(), 1.0, 0.02);
  EXPECT_NEAR(sim.state().position_W.y(), 0.0, 0.01);
  // AND never touched the tree
  EXPECT_EQ(sim.collisionCount(), 0u);
  EXPECT_TRUE(sim.takeCollisionEvents().empty());
}

TEST(SimFailSafe, SamePlanFlownToTheTreeRaisesACollisionEvent) {
  // GIVEN the same scene but a plan long enough to reach the tree (control experiment: the
  // tree is really in the way, so the previous test's "no collision" means something)
  SimulatorConfig config;
  const Trajectory plan = straightLine(0.0, config.start_position_W.x(), 16);
  const double x_end = plan.flatOutput(plan.endTime())->position_W.x();
  const Trajectory longer = straightLine(0.0, config.start_position_W.x(), 32);
  ForestWorld world;
  const double tree_x = x_end + kBrakeBound_m + 0.3 + config.quadrotor.body_radius_m + 0.3;
  world.trees.push_back(Tree{tree_x, 0.0, 0.3, 4.0});
  Simulator sim(config, world);
  ASSERT_TRUE(sim.setTrajectory(longer));
  ASSERT_TRUE(sim.advance(longer.endTime() - 0.01));
  const auto events = sim.takeCollisionEvents();
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events[0].tree_index, 0);
  // The event is raised at the first contact: the body surface touches the trunk surface.
  EXPECT_NEAR(events[0].position_W.x(), tree_x - 0.3 - config.quadrotor.body_radius_m, 0.01);
  EXPECT_GT(events[0].time_s, 0.0);
  EXPECT_TRUE(sim.takeCollisionEvents().empty()) << "events are handed out once";
}

TEST(SimFailSafe, RejectsInvalidAndExpiredTrajectoriesWithAReason) {
  Simulator sim(SimulatorConfig{}, ForestWorld{});
  ASSERT_TRUE(sim.advance(1.0));
  std::string why;
  // Empty
  EXPECT_FALSE(sim.setTrajectory(Trajectory(), &why));
  EXPECT_NE(why.find("invalid"), std::string::npos);
  // Non-finite coefficient
  PolynomialPiece piece;
  piece.duration_s = 1.0;
  piece.coeffs_W(0, 0) = std::numeric_limits<double>::quiet_NaN();
  why.clear();
  EXPECT_FALSE(sim.setTrajectory(Trajectory(sim.time(), {piece}), &why));
  EXPECT_FALSE(why.empty());
  // Already over (ended 0.5 s ago)
  piece.coeffs_W.setZero();
  piece.duration_s = 0.5;
  why.clear();
  EXPECT_FALSE(sim.setTrajectory(Trajectory(0.0, {piece}), &why));
  EXPECT_NE(why.find("ended"), std::string::npos);
  // THEN the vehicle still hovers where it was
  ASSERT_TRUE(sim.advance(1.0));
  EXPECT_EQ(sim.followerMode(), FollowerMode::kHover);
  EXPECT_LT((sim.state().position_W - SimulatorConfig{}.start_position_W).norm(), 1e-3);
}

TEST(SimFailSafe, FutureTrajectoryTakesOverAtItsStartTimeOnly) {
  // GIVEN a hovering vehicle and a plan (hold at a point 0.5 m higher) starting 1 s from now
  Simulator sim(SimulatorConfig{}, ForestWorld{});
  const Eigen::Vector3d start = sim.state().position_W;
  PolynomialPiece hold;
  hold.duration_s = 3.0;
  hold.coeffs_W.col(0) = start + Eigen::Vector3d(0.0, 0.0, 0.5);
  ASSERT_TRUE(sim.setTrajectory(Trajectory(sim.time() + 1.0, {hold})));
  // WHEN 0.9 s pass THEN nothing has changed yet
  ASSERT_TRUE(sim.advance(0.9));
  EXPECT_LT((sim.state().position_W - start).norm(), 1e-3);
  // WHEN the start time passes THEN the vehicle tracks the new plan
  ASSERT_TRUE(sim.advance(2.5));
  EXPECT_EQ(sim.followerMode(), FollowerMode::kTracking);
  EXPECT_NEAR(sim.state().position_W.z(), start.z() + 0.5, 0.02);
}

double yawOfState(const Simulator& sim) {
  const Eigen::Matrix3d R = sim.state().attitude_WB.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

TEST(SimHoverYaw, HoveringVehicleTurnsOnTheSpotAtTheOperatorsYawRate) {
  // GIVEN a vehicle hovering (no plan) and an operator turning at 0.5 rad/s
  Simulator sim(SimulatorConfig{}, ForestWorld{});
  const Eigen::Vector3d start = sim.state().position_W;
  ASSERT_NEAR(yawOfState(sim), 0.0, 1e-9);
  sim.setOperatorYawRate(0.5);
  // WHEN 2 s pass
  ASSERT_TRUE(sim.advance(2.0));
  // THEN the commanded yaw turned by exactly rate * time, the vehicle follows it within its yaw
  // lag, and it has not moved
  EXPECT_NEAR(sim.lastControl().yaw_desired_rad, 1.0, 1e-9);
  EXPECT_NEAR(yawOfState(sim), 1.0, 0.1);
  EXPECT_LT((sim.state().position_W - start).norm(), 1e-3);
  // WHEN the operator lets go (0, or a non-finite command) THEN the yaw is held where it is
  sim.setOperatorYawRate(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(sim.operatorYawRate(), 0.0);
  ASSERT_TRUE(sim.advance(2.0));
  EXPECT_NEAR(sim.lastControl().yaw_desired_rad, 1.0, 1e-9);
  EXPECT_NEAR(yawOfState(sim), 1.0, 0.02);
}

TEST(SimHoverYaw, MovingVehicleYawsAlongItsVelocityWhateverTheOperatorTurns) {
  // GIVEN a vehicle cruising along +x and an operator turning at 0.5 rad/s
  SimulatorConfig config;
  Simulator sim(config, ForestWorld{});
  ASSERT_TRUE(sim.setTrajectory(straightLine(0.0, config.start_position_W.x(), 16)));
  sim.setOperatorYawRate(0.5);
  // WHEN it flies at speed THEN the yaw follows the velocity (0), not the operator's rate
  ASSERT_TRUE(sim.advance(3.0));
  EXPECT_NEAR(sim.lastControl().yaw_desired_rad, 0.0, 1e-9);
  EXPECT_NEAR(yawOfState(sim), 0.0, 0.02);
}

TEST(SimHoverYaw, SwitchedOffTheHoveringYawIsHeld) {
  SimulatorConfig config;
  config.controller.hover_yaw_follows_operator = false;
  Simulator sim(config, ForestWorld{});
  sim.setOperatorYawRate(0.5);
  ASSERT_TRUE(sim.advance(2.0));
  EXPECT_EQ(sim.lastControl().yaw_desired_rad, 0.0);
}

TEST(SimFailSafe, NonFiniteStateIsAReportedErrorNotACrash) {
  // GIVEN a vehicle whose world-frame position becomes NaN through a NaN start pose
  SimulatorConfig config;
  Simulator sim(config, ForestWorld{});
  sim.resetHover(Eigen::Vector3d(std::nan(""), 0.0, 1.0), 0.0);
  // WHEN stepping THEN the step fails with an error message and later steps are refused
  EXPECT_FALSE(sim.step());
  EXPECT_FALSE(sim.ok());
  EXPECT_NE(sim.error().find("non-finite"), std::string::npos);
  EXPECT_FALSE(sim.advance(0.1));
  // AND a reset recovers it
  sim.resetHover(config.start_position_W, 0.0);
  EXPECT_TRUE(sim.step());
}

}  // namespace
}  // namespace trustfly::simulator
