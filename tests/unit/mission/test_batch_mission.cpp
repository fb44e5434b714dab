// Batch missions: deterministic, and a short crossing of the sparse forest is flown safely with
// both methods.
#include "trustfly/mission/mission.hpp"

#include <gtest/gtest.h>

namespace trustfly::mission {
namespace {

const MissionConfigs& configs() {
  static const MissionConfigs c = loadMissionConfigs(TRUSTFLY_SOURCE_ROOT);
  return c;
}

MissionSetup shortSparse(const std::string& method) {
  MissionSetup s;
  s.id = {"sparse", method, 2, 7};
  s.goal_x_m = 25.0;  // the first third of the forest keeps the test short
  return s;
}

TEST(BatchMission, SameSeedGivesIdenticalMetrics) {
  const MissionResult a = runBatchMission(shortSparse("trust-aware"), configs());
  const MissionResult b = runBatchMission(shortSparse("trust-aware"), configs());
  EXPECT_EQ(metricsJson(a.metrics).substr(0, metricsJson(a.metrics).find("planner_cycle_ms")),
            metricsJson(b.metrics).substr(0, metricsJson(b.metrics).find("planner_cycle_ms")))
      << "everything but wall-clock timings must repeat exactly";
  ASSERT_EQ(a.timeline.size(), b.timeline.size());
  for (size_t i = 0; i < a.timeline.size(); ++i) {
    ASSERT_EQ(a.timeline[i].position_W, b.timeline[i].position_W) << "row " << i;
    ASSERT_EQ(a.timeline[i].input_count, b.timeline[i].input_count) << "row " << i;
  }
}

TEST(BatchMission, BothMethodsCrossSafely) {
  for (const char* method : {"trust-aware", "trust-unaware"}) {
    const MissionResult r = runBatchMission(shortSparse(method), configs());
    EXPECT_TRUE(r.metrics.reached_goal) << method;
    EXPECT_EQ(r.metrics.collisions, 0u) << method;
    EXPECT_GT(r.metrics.num_inputs, 0u) << method;
    EXPECT_GE(r.metrics.distance_m, 25.0 - 1.5) << method;  // start at x = 1.5
    EXPECT_GT(r.metrics.min_clearance_m, 0.0) << method;
    EXPECT_GT(r.metrics.avg_trust, 0.0) << method;
  }
}

}  // namespace
}  // namespace trustfly::mission
