// Batch missions: deterministic, and a short crossing of the sparse forest is flown safely with
// both methods.
#include "trustfly/mission/mission.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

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

std::string writeScript(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(CommandScript, ReadsFourAndFiveColumnsAndNamesTheBadLine) {
  const std::vector<ScriptedCommand> ok = loadCommandScript(writeScript(
      "ok.csv", "t_s,forward_mps,yaw_rate_radps,vertical_mps,heading_rad\n# comment\n"
                "0,1.5,0.5,0\n2.5,1.0,0.5,0.1,0.3\n"));
  ASSERT_EQ(ok.size(), 2u);
  EXPECT_TRUE(std::isnan(ok[0].heading_rad));
  EXPECT_DOUBLE_EQ(ok[1].t_s, 2.5);
  EXPECT_DOUBLE_EQ(ok[1].vertical_mps, 0.1);
  EXPECT_DOUBLE_EQ(ok[1].heading_rad, 0.3);
  auto errorOf = [](const std::string& path) -> std::string {
    try {
      loadCommandScript(path);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(errorOf(writeScript("bad.csv", "0,1,0,0\n1,x,0,0\n")).find("bad.csv:2"),
            std::string::npos);
  EXPECT_NE(errorOf(writeScript("nan.csv", "0,nan,0,0\n")).find("nan.csv:1"), std::string::npos);
  EXPECT_NE(errorOf(writeScript("order.csv", "1,1,0,0\n1,1,0,0\n")).find("increase"),
            std::string::npos);
  EXPECT_NE(errorOf(writeScript("empty.csv", "# nothing\n")).find("no command"),
            std::string::npos);
  EXPECT_NE(errorOf("/nonexistent/script.csv").find("cannot read"), std::string::npos);
}

TEST(CommandScript, HeadingHoldTurnsTheShortWayWithinTheYawRateLimit) {
  ScriptedCommand step{0.0, 1.5, 0.5, 0.0, 0.0};
  EXPECT_NEAR(scriptedStick(step, 0.2).yaw_rate_radps, -0.2, 1e-12);  // gain 1/s
  EXPECT_DOUBLE_EQ(scriptedStick(step, -1.0).yaw_rate_radps, 0.5);    // clamped
  EXPECT_DOUBLE_EQ(scriptedStick(step, 3.0).yaw_rate_radps, -0.5);    // 3 rad left of it: right
  EXPECT_DOUBLE_EQ(scriptedStick(step, 3.5).yaw_rate_radps, 0.5);     // 3.5 rad: left is shorter
  step.heading_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_DOUBLE_EQ(scriptedStick(step, 1.0).yaw_rate_radps, 0.5);     // open loop: as given
}

}  // namespace
}  // namespace trustfly::mission
