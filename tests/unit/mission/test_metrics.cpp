// Metric functions (SPEC 5) against hand-computed values on synthetic flights.
#include "trustfly/mission/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace trustfly::mission {
namespace {

TEST(Metrics, StraightLineDistanceAndDurationStopAtTheGoal) {
  // GIVEN a vehicle at 1 m/s along x from x = 0, sampled every 0.3 s, goal at x = 10
  MetricsRecorder r(10.0);
  bool done = false;
  for (int i = 0; i < 100 && !done; ++i) {
    done = r.onState(0.3 * i, Eigen::Vector3d(0.3 * i, 0.0, 1.0));
  }
  // THEN the crossing is interpolated inside the last step: exactly 10 m in 10 s
  ASSERT_TRUE(done);
  const FlightMetrics m = r.finish({});
  EXPECT_TRUE(m.reached_goal);
  EXPECT_NEAR(m.distance_m, 10.0, 1e-9);
  EXPECT_NEAR(m.duration_s, 10.0, 1e-9);
  EXPECT_NEAR(m.avg_velocity_mps, 1.0, 1e-9);
}

TEST(Metrics, ZigZagDistanceIsThePathLength) {
  // GIVEN (0,0) -> (3,4) -> (6,0): two 5 m legs, goal never reached
  MetricsRecorder r(70.0);
  r.onState(0.0, {0, 0, 1});
  r.onState(1.0, {3, 4, 1});
  r.onState(2.0, {6, 0, 1});
  const FlightMetrics m = r.finish({});
  EXPECT_FALSE(m.reached_goal);
  EXPECT_DOUBLE_EQ(m.distance_m, 10.0);
  EXPECT_DOUBLE_EQ(m.duration_s, 2.0);
}

TEST(Metrics, JerkIntegralOfConstantJerk) {
  // GIVEN j = (1, 2, 2) m/s^3 (|j|^2 = 9) for 2 s at 1 kHz THEN the integral is 18 m^2/s^5
  MetricsRecorder r(70.0);
  for (int i = 0; i < 2000; ++i) {
    r.onPhysicsStep(0.001, Eigen::Vector3d(1, 2, 2));
  }
  r.onPhysicsStep(0.001, Eigen::Vector3d(NAN, 0, 0));  // non-finite: ignored
  EXPECT_NEAR(r.finish({}).jerk_integral, 18.0, 1e-9);
}

TEST(Metrics, TrustInputsCyclesAndClearance) {
  MetricsRecorder r(70.0);
  for (double t : {0.5, 0.7, 0.9, 0.3}) r.onTrust(t);  // mean 0.6
  r.onInputs(3);
  r.onInputs(7);  // the counter is cumulative: the last value counts
  r.onPlannerCycle(2.0, 0);
  r.onPlannerCycle(4.0, 1);
  r.onPlannerCycle(100.0, 3);  // stale ESDF: no plan, no cycle time
  r.onPlannerCycle(3.0, 2);
  r.onClearance(0.8);
  r.onClearance(0.25);
  r.onClearance(NAN);
  r.onCollisions(2);
  const FlightMetrics m = r.finish({"sparse", "trust-aware", 3, 9});
  EXPECT_NEAR(m.avg_trust, 0.6, 1e-12);
  EXPECT_EQ(m.num_inputs, 7u);
  EXPECT_EQ(m.planner_cycles, 3u);
  EXPECT_EQ(m.stale_esdf_cycles, 1u);
  EXPECT_EQ(m.fallback_primitive, 1u);
  EXPECT_EQ(m.fallback_brake, 1u);
  EXPECT_DOUBLE_EQ(m.planner_cycle_ms_p50, 3.0);
  EXPECT_DOUBLE_EQ(m.planner_cycle_ms_p99, 4.0);
  EXPECT_DOUBLE_EQ(m.min_clearance_m, 0.25);
  EXPECT_EQ(m.collisions, 2u);
  const std::string row = flightsCsvRow(m);
  EXPECT_EQ(row.rfind("sparse,trust-aware,3,9,0,2,", 0), 0u) << row;
  const std::string json = metricsJson(m);
  for (const char* key : {"forest", "method", "pilot", "seed", "reached_goal", "collisions",
                          "distance_m", "duration_s", "avg_velocity_mps", "jerk_integral",
                          "num_inputs", "avg_trust", "min_clearance_m", "planner_cycle_ms_p50",
                          "planner_cycle_ms_p99"}) {
    EXPECT_NE(json.find(std::string("\"") + key + "\""), std::string::npos) << key;
    EXPECT_NE(flightsCsvHeader().find(key), std::string::npos) << key;
  }
}

TEST(Metrics, PercentileIsNearestRank) {
  EXPECT_DOUBLE_EQ(percentile({5, 1, 4, 2, 3}, 50), 3);
  EXPECT_DOUBLE_EQ(percentile({5, 1, 4, 2, 3}, 100), 5);
  EXPECT_DOUBLE_EQ(percentile({5, 1, 4, 2, 3}, 0), 1);
  EXPECT_TRUE(std::isnan(percentile({}, 50)));
}

}  // namespace
}  // namespace trustfly::mission
