// Planner safety fallbacks (issue 8): the emergency brake is always published when nothing passes
// the hard check, a start already inside the margin can still escape, and a current trajectory
// invalidated by a newly seen obstacle is replaced by a brake instead of being kept.
#include <trustfly/planner/planner.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "analytic_forest.hpp"

namespace trustfly::planner {
namespace {

using testing::AnalyticForestField;

// Smallest exact distance along a trajectory, sampled every 5 ms.
// A closed wall of trunks (radius 0.25 m, 0.45 m apart) whose surface is at x = surface_x_m.
std::vector<Tree> wallAt(double surface_x_m) {
  std::vector<Tree> wall;
  for (double y = -8.0; y <= 8.0; y += 0.45) wall.push_back(Tree{surface_x_m + 0.25, y, 0.25, 4.0});
  return wall;
}

double minDistanceAlong(const Trajectory& traj, const DistanceField& field) {
  double lowest = 1e9;
  for (double t = traj.startTime(); t <= traj.endTime() + 1e-9; t += 0.005) {
    const auto p = traj.evaluate(t, 0);
    double d = 0.0;
    if (p && field.distance(*p, &d)) lowest = std::min(lowest, d);
  }
  return lowest;
}

TEST(PlannerEmergencyBrake, StartInsideTheMarginApproachingATreeIsBrakedShortOfIt) {
  // GIVEN a wall whose surface is 0.28 m ahead (inside radius 0.2 + margin 0.1), approached at
  // 0.5 m/s: no candidate and no brake of >= 0.6 s passes the hard check
  const AnalyticForestField field(wallAt(10.0 + 0.28));
  Planner planner{PlannerConfig{}};
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.5};
  in.start.state.velocity_W = {0.5, 0.0, 0.0};
  in.command = {2.0, 0.0, 0.0};
  in.field = &field;
  // WHEN planning
  const PlanResult r = planner.plan(in);
  // THEN an emergency brake is published (not "nothing"), it ends at rest and keeps the body
  // clear of the trunk
  ASSERT_TRUE(r.has_trajectory);
  EXPECT_EQ(r.status.fallback, Fallback::kBrake);
  EXPECT_TRUE(r.status.emergency_brake);
  EXPECT_EQ(r.status.error, PlanError::kOk);
  const auto v_end = r.trajectory.evaluate(r.trajectory.endTime(), 1);
  ASSERT_TRUE(v_end.has_value());
  EXPECT_LT(v_end->norm(), 1e-6);
  EXPECT_GT(minDistanceAlong(r.trajectory, field), 0.2);
  EXPECT_NEAR(r.status.brake_min_distance_m, minDistanceAlong(r.trajectory, field), 0.02);
}

TEST(PlannerEmergencyBrake, DisabledEmergencyBrakePublishesNothing) {
  // GIVEN the same start with the emergency brake switched off (the old behaviour)
  const AnalyticForestField field(wallAt(10.0 + 0.28));
  PlannerConfig config;
  config.emergency_brake = false;
  Planner planner(config);
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.5};
  in.start.state.velocity_W = {0.5, 0.0, 0.0};
  in.command = {2.0, 0.0, 0.0};
  in.field = &field;
  const PlanResult r = planner.plan(in);
  EXPECT_FALSE(r.has_trajectory);
  EXPECT_EQ(r.status.error, PlanError::kNoSafeTrajectory);
}

TEST(PlannerEmergencyBrake, StartInsideTheMarginCanStillFlyAway) {
  // GIVEN a vehicle at rest 0.22 m from a tree behind it (inside the margin), commanded forward
  const AnalyticForestField field({Tree{10.0 - 0.22 - 0.25, 0.0, 0.25, 4.0}});
  Planner planner{PlannerConfig{}};
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.5};
  in.command = {1.0, 0.0, 0.0};
  in.field = &field;
  // WHEN planning
  const PlanResult r = planner.plan(in);
  // THEN a real (non-brake) trajectory leads away and never gets closer than the start
  ASSERT_TRUE(r.has_trajectory);
  EXPECT_NE(r.status.fallback, Fallback::kBrake);
  EXPECT_GT(r.status.candidates, 0);
  EXPECT_GE(minDistanceAlong(r.trajectory, field), 0.22 - 0.01);
  EXPECT_GT(r.trajectory.evaluate(r.trajectory.endTime(), 0)->x(), 10.5);
}

TEST(PlannerEmergencyBrake, TrajectoryInvalidatedByANewlySeenTreeIsReplacedByABrake) {
  // GIVEN a trajectory planned at 1.5 m/s through empty space
  const AnalyticForestField empty(std::vector<Tree>{});
  Planner planner{PlannerConfig{}};
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.5};
  in.start.state.velocity_W = {1.5, 0.0, 0.0};
  in.command = {1.5, 0.0, 0.0};
  in.field = &empty;
  const PlanResult first = planner.plan(in);
  ASSERT_TRUE(first.has_trajectory);
  // WHEN a wall of trees appears 0.5 m ahead of the next start (seen late, e.g. behind a tree)
  const StartState next = replanStartState(first.trajectory, 0.05, 0.0, FlatOutput{}, 0.0);
  const AnalyticForestField seen(wallAt(next.state.position_W.x() + 0.5));
  ASSERT_LT(minDistanceAlong(first.trajectory, seen), 0.0);  // the old plan hits the wall
  in.start = next;
  in.current = &first.trajectory;
  in.field = &seen;
  const PlanResult r = planner.plan(in);
  // THEN something is published (the old plan is not kept), it brakes, and it stays clear
  ASSERT_TRUE(r.has_trajectory);
  EXPECT_EQ(r.status.fallback, Fallback::kBrake);
  EXPECT_GT(minDistanceAlong(r.trajectory, seen), 0.0);
  EXPECT_LT(r.trajectory.evaluate(r.trajectory.endTime(), 1)->norm(), 1e-6);
}

}  // namespace
}  // namespace trustfly::planner
