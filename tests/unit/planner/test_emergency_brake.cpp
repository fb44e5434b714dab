// Planner safety fallbacks: the emergency brake is always published when nothing passes
// the hard check, a start already inside the margin can still escape, a current trajectory
// invalidated by a newly seen obstacle is replaced by a brake instead of being kept, and a
// vehicle parked where no candidate passes backs away.
#include <trustfly/planner/planner.hpp>
#include <trustfly/planner/primitive.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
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
  // GIVEN the same start with the emergency brake switched off (emergency_brake: false)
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

TEST(PlannerEmergencyBrake, StartInsideTheRadiusCanStillFlyAwayButNotCloser) {
  // GIVEN a vehicle at rest 0.15 m from a tree behind it, inside the 0.2 m radius (the perception
  // ESDF reads so beside unknown space it takes as occupied)
  const AnalyticForestField behind({Tree{10.0 - 0.15 - 0.25, 0.0, 0.25, 4.0}});
  Planner planner{PlannerConfig{}};
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.5};
  in.command = {1.0, 0.0, 0.0};
  in.field = &behind;
  // WHEN commanded away from it
  const PlanResult away = planner.plan(in);
  // THEN a real trajectory leads away and never gets closer than the start (the old rule needed
  // the radius at the start, so every candidate failed and the vehicle hovered there for good)
  ASSERT_TRUE(away.has_trajectory);
  EXPECT_NE(away.status.fallback, Fallback::kBrake);
  EXPECT_GE(minDistanceAlong(away.trajectory, behind), 0.15 - 0.01);
  EXPECT_GT(away.trajectory.evaluate(away.trajectory.endTime(), 0)->x(), 10.5);
  // AND commanded towards a tree 0.15 m ahead, no candidate is published: at rest it backs
  // away (PlannerEscape), never closer than the start
  const AnalyticForestField ahead({Tree{10.0 + 0.15 + 0.25, 0.0, 0.25, 4.0}});
  in.field = &ahead;
  const PlanResult towards = planner.plan(in);
  ASSERT_TRUE(towards.has_trajectory);
  EXPECT_EQ(towards.status.candidates, 0);
  EXPECT_GE(minDistanceAlong(towards.trajectory, ahead), 0.15 - 0.01);
  EXPECT_LT(towards.trajectory.evaluate(towards.trajectory.endTime(), 0)->x(), 10.0 + 0.02);
}

// Lowest altitude along a trajectory, sampled every 5 ms.
double minAltitudeAlong(const Trajectory& traj) {
  double lowest = 1e9;
  for (double t = traj.startTime(); t <= traj.endTime() + 1e-9; t += 0.005) {
    lowest = std::min(lowest, traj.evaluate(t, 0)->z());
  }
  return lowest;
}

TEST(PlannerEmergencyBrake, StartBelowTheAltitudeBandCanClimbBackButNotSinkFurther) {
  // GIVEN a vehicle at rest at 0.25 m, below the 0.3 m floor (where an emergency brake, which
  // is not altitude-checked, can leave it), in open space
  const AnalyticForestField open(std::vector<Tree>{});
  Planner planner{PlannerConfig{}};
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 0.25};
  in.field = &open;
  // WHEN commanded forward and up
  in.command = {1.0, 0.0, 0.5};
  const PlanResult up = planner.plan(in);
  // THEN a real trajectory climbs back and never sinks below the start (before, every candidate
  // failed at its start sample and the vehicle stayed there)
  ASSERT_TRUE(up.has_trajectory);
  EXPECT_NE(up.status.fallback, Fallback::kBrake);
  EXPECT_GE(minAltitudeAlong(up.trajectory), 0.25 - 1e-6);
  EXPECT_GT(up.trajectory.evaluate(up.trajectory.endTime(), 0)->z(), 0.3);
  // AND commanded forward and down, whatever is published does not go below the start
  in.command = {1.0, 0.0, -0.5};
  const PlanResult down = planner.plan(in);
  ASSERT_TRUE(down.has_trajectory);
  EXPECT_GE(minAltitudeAlong(down.trajectory), 0.25 - 1e-6);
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

// The largest velocity component against v0 and the largest speed along a trajectory.
struct BrakeMotion {
  double most_reversed_mps{0.0};
  double top_speed_mps{0.0};
};
BrakeMotion motionAlong(const Trajectory& traj, const Eigen::Vector3d& v0) {
  BrakeMotion m;
  for (double t = traj.startTime(); t <= traj.endTime() + 1e-9; t += 0.005) {
    const Eigen::Vector3d v = *traj.evaluate(t, 1);
    m.most_reversed_mps = std::max(m.most_reversed_mps, -v.dot(v0.normalized()));
    m.top_speed_mps = std::max(m.top_speed_mps, v.norm());
  }
  return m;
}

TEST(PlannerEmergencyBrake, BrakeFromAnInheritedJerkNeverFliesBackwards) {
  // GIVEN the start a short emergency brake hands over 30 ms in (seen in a dense-forest flight):
  // 0.26 m from a wall ahead, slowing at 2.6 m/s^2 with a jerk of -99 m/s^3. A plain 0.9 s brake
  // from it swings through zero and flies backwards at ~2 m/s (the largest-clearance brake)
  const AnalyticForestField field(wallAt(10.0 + 0.26));
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.5};
  in.start.state.velocity_W = {0.48, 0.17, 0.0};
  in.start.state.acceleration_W = {-2.54, -0.75, 0.0};
  in.start.state.jerk_W = {-91.8, -36.7, 0.0};
  in.command = {0.55, 0.0, 0.0};
  in.field = &field;
  const Eigen::Vector3d v0 = in.start.state.velocity_W;
  {
    const Trajectory plain(0.0, {PolynomialPiece{
                                    0.9, PrimitiveSolver(0.9).solve(in.start.state, Eigen::Vector3d::Zero())}});
    ASSERT_GT(motionAlong(plain, v0).most_reversed_mps, 1.0);
  }
  // WHEN planning, then re-planning every 50 ms from the published trajectory (30 ms latency),
  // as the closed loop does, for 1 s
  Planner planner{PlannerConfig{}};
  Trajectory current;
  int brakes = 0;
  for (int cycle = 0; cycle < 20; ++cycle) {
    if (cycle > 0) {
      in.start = replanStartState(current, current.startTime() + 0.02, 0.03, FlatOutput{}, 0.0);
      in.current = &current;
    }
    const PlanResult r = planner.plan(in);
    ASSERT_TRUE(r.has_trajectory) << "cycle " << cycle;
    // THEN every brake slows down without turning back or speeding up, and every published
    // trajectory (brake or, once stopped, a path found around the wall) keeps the body clear
    if (r.status.fallback == Fallback::kBrake) {
      ++brakes;
      const BrakeMotion m = motionAlong(r.trajectory, v0);
      // (each brake may deviate by the planner's 0.1 m/s slack from ITS start velocity; near rest
      // that start has turned a little, so the bound against the first one is 0.2 m/s)
      EXPECT_LT(m.most_reversed_mps, 0.2) << "cycle " << cycle;
      EXPECT_LT(m.top_speed_mps, v0.norm() + 0.1 + 1e-9) << "cycle " << cycle;
    }
    EXPECT_GT(minDistanceAlong(r.trajectory, field), 0.2) << "cycle " << cycle;
    current = r.trajectory;
  }
  EXPECT_GE(brakes, 2);
}

TEST(PlannerEmergencyBrake, VerticalBrakeRoomIsWhereTheNominalBrakeComesToRest) {
  // GIVEN the planner's checker and states with a vertical velocity, acceleration and jerk
  Planner planner{PlannerConfig{}};
  const SafetyChecker& checker = planner.safetyChecker();
  const double min_T = planner.config().brake_duration_min_s;
  const double a_max = planner.config().safety.max_acceleration_mps2;
  const Eigen::Vector3d states[][3] = {{{0.0, 0.0, -0.75}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}},
                                       {{1.2, 0.3, -0.6}, {0.5, 0.0, -1.5}, {0.0, 0.0, 8.0}},
                                       {{2.4, 0.0, 0.7}, {0.0, 1.0, 2.0}, {3.0, 0.0, -20.0}}};
  for (const auto& s : states) {
    // WHEN the brake buildBrake tries first is solved from each (snap 0)
    FlatOutput start;
    start.position_W = {10.0, 0.0, 1.0};
    start.velocity_W = s[0];
    start.acceleration_W = s[1];
    start.jerk_W = s[2];
    const double T = std::max(min_T, 2.0 * s[0].norm() / a_max);
    const PieceCoeffs brake = PrimitiveSolver(T).solve(start, Eigen::Vector3d::Zero());
    // THEN the checker's rest altitude is where that brake ends
    EXPECT_NEAR(checker.brakeRestAltitude(start.position_W, s[0], s[1], s[2]),
                evaluatePiece(brake, T, 0).z(), 1e-9);
  }
}

TEST(PlannerEmergencyBrake, FullDownStickLeavesRoomToBrakeAboveTheFloor) {
  // GIVEN open space and a vehicle at 1 m sinking at 0.3 m/s, the stick forward and fully down
  // (without the vertical brake room the plans reached states from which the brake came to rest
  // at 0.09 m, far below the 0.3 m floor; the altitude penalty only shapes the optimised path)
  const AnalyticForestField open(std::vector<Tree>{});
  Planner planner{PlannerConfig{}};
  const SafetyChecker& checker = planner.safetyChecker();
  const double floor_m = planner.config().safety.min_altitude_m;
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.0};
  in.start.state.velocity_W = {1.0, 0.0, -0.3};
  in.command = {1.0, 0.0, -0.75};
  in.field = &open;
  // WHEN re-planning every 50 ms from the published trajectory for 2 s
  Trajectory current;
  double lowest = 1e9;
  for (int cycle = 0; cycle < 40; ++cycle) {
    if (cycle > 0) {
      in.start = replanStartState(current, current.startTime() + 0.05, 0.0, FlatOutput{}, 0.0);
      in.current = &current;
    }
    const PlanResult r = planner.plan(in);
    ASSERT_TRUE(r.has_trajectory) << "cycle " << cycle;
    EXPECT_FALSE(r.status.emergency_brake) << "cycle " << cycle;
    // THEN from every state of every published trajectory the brake (what a failed next cycle
    // falls back to) comes to rest above the floor, and the trajectory stays above it
    for (double t = r.trajectory.startTime(); t <= r.trajectory.endTime(); t += 0.05) {
      const Eigen::Vector3d p = *r.trajectory.evaluate(t, 0);
      const double rest = checker.brakeRestAltitude(p, *r.trajectory.evaluate(t, 1),
                                                    *r.trajectory.evaluate(t, 2),
                                                    *r.trajectory.evaluate(t, 3));
      ASSERT_GE(rest, floor_m - 1e-6) << "cycle " << cycle << " t " << t;
      ASSERT_GE(p.z(), floor_m - 1e-9) << "cycle " << cycle << " t " << t;
      lowest = std::min(lowest, p.z());
    }
    current = r.trajectory;
  }
  // AND the stick was followed down close to the floor
  EXPECT_LT(lowest, floor_m + 0.1);
}

TEST(PlannerEmergencyBrake, RepeatedEmergencyBrakesKeepDecelerating) {
  // GIVEN a vehicle at 1.8 m/s and a wall that the shortest brake within the limits (0.6 s)
  // stops 0.25 m short of: inside the 0.3 m clearance, so no brake passes the hard check and
  // every cycle publishes an emergency brake, re-planned from the last one 50 ms later
  FlatOutput s0;
  s0.position_W = {10.0, 0.0, 1.5};
  s0.velocity_W = {1.8, 0.0, 0.0};
  const double stop_x = evaluatePiece(PrimitiveSolver(0.6).solve(s0, Eigen::Vector3d::Zero()),
                                      0.6, 0).x();
  const AnalyticForestField field(wallAt(stop_x + 0.25));
  Planner planner{PlannerConfig{}};
  PlannerInput in;
  in.start.state = s0;
  in.command = {1.8, 0.0, 0.0};
  in.field = &field;
  const double v0 = in.start.state.velocity_W.norm();
  Trajectory current;
  std::vector<double> speeds;
  // WHEN re-planning every 50 ms for 0.3 s
  for (int cycle = 0; cycle < 6; ++cycle) {
    if (cycle > 0) {
      in.start = replanStartState(current, current.startTime() + 0.05, 0.0, FlatOutput{}, 0.0);
      in.current = &current;
    }
    speeds.push_back(in.start.state.velocity_W.norm());
    const PlanResult r = planner.plan(in);
    ASSERT_TRUE(r.has_trajectory) << "cycle " << cycle;
    ASSERT_TRUE(r.status.emergency_brake) << "cycle " << cycle;
    EXPECT_LT(motionAlong(r.trajectory, in.start.state.velocity_W).most_reversed_mps, 0.1);
    EXPECT_GT(r.status.brake_min_distance_m, 0.2) << "cycle " << cycle;  // the body stays clear
    current = r.trajectory;
  }
  // THEN each brake continues the last one (one 0.6 s profile): the speed falls every cycle and
  // is down to ~60 % after 0.3 s (re-starting each brake from zero jerk, as before, kept 99 % of
  // it over 0.45 s in a medium-forest flight, which then hit the trunk)
  for (size_t k = 1; k < speeds.size(); ++k) EXPECT_LT(speeds[k], speeds[k - 1]) << k;
  const double v_end = current.evaluate(current.startTime() + 0.05, 1)->norm();
  EXPECT_LT(v_end, 0.7 * v0) << "speeds " << speeds[1] << " " << speeds[3] << " " << speeds[5];
}

// Whether `traj` covers `within_s` of safe motion: it is that long, or one of the planner's checked
// brakes (the durations buildBrake tries, checked 4x finer) from its end passes the hard check
// or leaves the local map range.
bool brakeableWithin(const Planner& planner, const DistanceField& field, const Trajectory& traj,
                     double within_s) {
  if (traj.endTime() - traj.startTime() >= within_s) return true;
  const FlatOutput end = *traj.flatOutputClamped(traj.endTime());
  if (end.velocity_W.norm() < 0.05 && end.acceleration_W.norm() < 0.05) return true;
  const PlannerConfig& c = planner.config();
  const double nominal =
      std::max(c.brake_duration_min_s, 2.0 * end.velocity_W.norm() / c.safety.max_acceleration_mps2);
  for (const double factor : {1.0, 1.5, 2.0, 3.0, 4.0}) {
    const double T = nominal * factor;
    const SafetyViolation v = planner.safetyChecker().checkPiece(
        field, PrimitiveSolver(T).solve(end, Eigen::Vector3d::Zero()), T, false,
        SafetyChecker::kPublishedSubsteps);
    if (v == SafetyViolation::kNone || v == SafetyViolation::kOutsideMap) return true;
  }
  return false;
}

TEST(PlannerEmergencyBrake, ShortPublishedPlansEndWhereACheckedBrakeIsSafe) {
  // GIVEN a wall 1.2-2.2 m ahead of a vehicle at 1.8 m/s, the stick held full forward: only short
  // candidates fit before the wall, and some accelerate towards it
  double lowest_with = 1e9, lowest_without = 1e9;
  int unbrakeable_with = 0, unbrakeable_without = 0;
  for (const double ahead_m : {1.2, 1.5, 1.8, 2.2}) {
    const AnalyticForestField field(wallAt(10.0 + ahead_m));
    for (const bool rule : {true, false}) {
      PlannerConfig config;
      config.brakeable_within_s = rule ? 1.0 : 0.0;
      Planner planner{config};
      PlannerInput in;
      in.start.state.position_W = {10.0, 0.0, 1.5};
      in.start.state.velocity_W = {1.8, 0.0, 0.0};
      in.command = {2.0, 0.0, 0.0};
      in.field = &field;
      Trajectory current;
      // WHEN re-planning every 50 ms for 2 s
      for (int cycle = 0; cycle < 40; ++cycle) {
        if (cycle > 0) {
          in.start =
              replanStartState(current, current.startTime() + 0.05, 0.0, FlatOutput{}, 0.0);
          in.current = &current;
        }
        const PlanResult r = planner.plan(in);
        ASSERT_TRUE(r.has_trajectory) << ahead_m << " m, cycle " << cycle;
        if (r.status.fallback != Fallback::kBrake &&
            !brakeableWithin(planner, field, r.trajectory, 1.0)) {
          ++(rule ? unbrakeable_with : unbrakeable_without);
        }
        double& lowest = rule ? lowest_with : lowest_without;
        lowest = std::min(lowest, minDistanceAlong(r.trajectory, field));
        current = r.trajectory;
      }
    }
  }
  // THEN with the rule no short plan ends where no checked brake is safe and every published
  // trajectory keeps the clearance (radius 0.2 + margin 0.1); without it short plans ended so,
  // and the brakes that followed them came within 0.16-0.21 m (a contact at the body radius)
  EXPECT_EQ(unbrakeable_with, 0);
  EXPECT_GE(lowest_with, 0.3 - 1e-3);
  EXPECT_GT(unbrakeable_without, 0);
  EXPECT_LT(lowest_without, 0.2);
}

// Fastest horizontal speed along a trajectory, sampled every 5 ms.
double maxSpeedAlong(const Trajectory& traj) {
  double fastest = 0.0;
  for (double t = traj.startTime(); t <= traj.endTime() + 1e-9; t += 0.005) {
    fastest = std::max(fastest, traj.evaluate(t, 1)->head<2>().norm());
  }
  return fastest;
}

TEST(PlannerEscape, ParkedInFrontOfAWallItBacksAwaySlowlyNoseHeld) {
  // GIVEN a vehicle at rest, nose along +x, 0.25 m from a closed wall of trunks ahead (inside
  // radius 0.2 + margin 0.1), commanded forward: no candidate can pass
  const AnalyticForestField field(wallAt(10.0 + 0.25));
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.5};
  in.command = {1.0, 0.0, 0.0};
  in.field = &field;
  // WHEN planning with backing away on (the default) and off
  Planner planner{PlannerConfig{}};
  const PlanResult r = planner.plan(in);
  PlannerConfig off_config;
  off_config.escape.speed_mps = 0.0;
  Planner off{off_config};
  const PlanResult braked = off.plan(in);
  // THEN without it only a brake comes out (the vehicle would stay parked)
  ASSERT_TRUE(braked.has_trajectory);
  EXPECT_EQ(braked.status.fallback, Fallback::kBrake);
  // AND with it a primitive path leads away from the wall, no faster than the escape speed (so
  // the simulator holds the nose), never closer than the start, and passing the hard check
  ASSERT_TRUE(r.has_trajectory);
  EXPECT_EQ(r.status.fallback, Fallback::kPrimitivePath);
  EXPECT_NE(r.status.message.find("backing away"), std::string::npos) << r.status.message;
  EXPECT_LT(r.trajectory.evaluate(r.trajectory.endTime(), 0)->x(), 10.0 - 0.2);
  EXPECT_LE(maxSpeedAlong(r.trajectory), PlannerConfig{}.escape.speed_mps + 1e-3);
  EXPECT_GE(minDistanceAlong(r.trajectory, field), 0.25 - 0.01);
  SafetyChecker checker(PlannerConfig{}.safety);
  checker.setLocalMapCenter(in.start.state.position_W);
  checker.setStartDistance(0.25);
  EXPECT_EQ(checker.checkTrajectory(field, r.trajectory, SafetyChecker::kPublishedSubsteps),
            SafetyViolation::kNone);
  // AND the next cycle, backing away nose first, keeps the nose's frame: the operator's
  // forward is still +x, not the direction of motion
  const StartState next =
      replanStartState(r.trajectory, r.trajectory.startTime() + 0.5, 0.0, FlatOutput{}, 0.0);
  EXPECT_LT(next.state.velocity_W.x(), -0.05);
  EXPECT_EQ(next.yaw_rad, 0.0);
}

TEST(PlannerEscape, ACentredStickHoldsStillInsteadOfBackingAway) {
  // GIVEN the parked vehicle of the test above, but the stick centred (a person let go)
  const AnalyticForestField field(wallAt(10.0 + 0.25));
  Planner planner{PlannerConfig{}};
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.5};
  in.command = {0.0, 0.0, 0.0};
  in.field = &field;
  // WHEN planning THEN it holds still where it is (a hover or a brake), it does not back away
  const PlanResult r = planner.plan(in);
  ASSERT_TRUE(r.has_trajectory);
  EXPECT_NE(r.status.fallback, Fallback::kPrimitivePath) << r.status.message;
  EXPECT_EQ(r.status.message.find("backing away"), std::string::npos) << r.status.message;
  EXPECT_NEAR(r.trajectory.evaluate(r.trajectory.endTime(), 0)->x(), 10.0, 0.05);
  EXPECT_LE(maxSpeedAlong(r.trajectory), 0.05);
  // AND a slow push forwards (at the threshold) backs away again
  in.command = {PlannerConfig{}.escape.min_forward_command_mps, 0.0, 0.0};
  const PlanResult pushed = planner.plan(in);
  ASSERT_TRUE(pushed.has_trajectory);
  EXPECT_NE(pushed.status.message.find("backing away"), std::string::npos)
      << pushed.status.message;
}

TEST(PlannerEscape, NeverBacksAwayWhileMovingForwards) {
  // GIVEN the same wall approached at 0.2 m/s (slow, but forwards)
  const AnalyticForestField field(wallAt(10.0 + 0.25));
  Planner planner{PlannerConfig{}};
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.5};
  in.start.state.velocity_W = {0.2, 0.0, 0.0};
  in.command = {1.0, 0.0, 0.0};
  in.field = &field;
  // WHEN planning THEN it brakes first
  const PlanResult r = planner.plan(in);
  ASSERT_TRUE(r.has_trajectory);
  EXPECT_EQ(r.status.fallback, Fallback::kBrake);
}

}  // namespace
}  // namespace trustfly::planner
