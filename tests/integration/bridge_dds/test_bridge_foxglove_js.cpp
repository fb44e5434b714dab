// trustfly-bridge against Foxglove's own client code: the bridge as a child process on its own
// DDS domain, the test writing /trustfly/odom and /clock and reading /cmd_vel, and
// foxglove_js_client.cjs (Node.js with @foxglove/ws-protocol, @foxglove/rosmsg and
// @foxglove/rosmsg2-serialization from the build tree) as the client. Every advertised schema
// must parse with Foxglove's ros2msg parser, the odometry payloads must decode with its CDR
// reader to the values written, and its CDR Twist on /cmd_vel must reach DDS. Skipped when
// Node.js or the npm packages are missing (npm_install.sh found no registry).
#include "child_process.hpp"
#include "trustfly/dds/endpoint.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

namespace trustfly::bridge {
namespace {

using bridge_test::Child;
using nlohmann::json;

constexpr int kDomain = 93;  // as test_bridge_node.cpp (the two never run at once: lock "dds")

TEST(BridgeFoxgloveJsClient, SchemasParseOdometryDecodesAndTwistArrives) {
  const std::string modules = std::string(TRUSTFLY_BRIDGE_NPM_DIR) + "/node_modules";
  if (!std::filesystem::exists(modules + "/@foxglove/ws-protocol") ||
      !std::filesystem::exists(modules + "/ws")) {
    GTEST_SKIP() << "npm packages not installed in " << modules
                 << " (test bridge_dds.npm_install; needs the npm registry)";
  }
  setenv("ROS_LOCALHOST_ONLY", "1", 1);
  unsetenv("TRUSTFLY_DDS_NETWORK");
  unsetenv("TRUSTFLY_DDS_PARTICIPANT_PROFILE");
  setenv("NODE_PATH", modules.c_str(), 1);

  Child bridge({TRUSTFLY_BRIDGE_EXE, "--domain", std::to_string(kDomain), "--port", "28795"});
  ASSERT_TRUE(bridge.waitFor("trustfly-bridge: ready", 30.0)) << bridge.out();
  std::smatch m;
  const std::string out = bridge.out();
  ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(listening on (ws://[0-9.]+:\d+))")));
  const std::string url = m[1];

  dds::ParticipantOptions po = dds::ParticipantOptions::named("bridge_js_test");
  po.domain_id = kDomain;
  dds::Participant participant(po);
  dds::Writer<nav_msgs::msg::OdometryPubSubType> odom(participant, dds::topics::kOdom);
  dds::Writer<rosgraph_msgs::msg::ClockPubSubType> clock(participant, dds::topics::kClock);
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<geometry_msgs::msg::Twist> twists;
  dds::Reader<geometry_msgs::msg::TwistPubSubType> cmd_vel(
      participant, dds::topics::kCmdVel, [&](const geometry_msgs::msg::Twist& t) {
        std::lock_guard<std::mutex> lock(mutex);
        twists.push_back(t);
        cv.notify_all();
      });
  ASSERT_TRUE(odom.waitForMatched(1, 20.0));
  ASSERT_TRUE(clock.waitForMatched(1, 20.0));
  ASSERT_TRUE(cmd_vel.waitForMatched(1, 20.0));

  // GIVEN the JavaScript client waiting for 5 odometry messages
  Child client({TRUSTFLY_NODE_EXE, TRUSTFLY_BRIDGE_JS_CLIENT, url, "5", "60"});
  // WHEN odometry x = i, y = -0.5 i and /clock i s are written at 10 Hz until it has seen 5
  int i = 0;
  while (client.running() && i < 600) {
    ++i;
    rosgraph_msgs::msg::Clock c;
    c.clock().sec(i);
    clock.write(c);
    nav_msgs::msg::Odometry o;
    o.header().frame_id("map");
    o.child_frame_id("base_link");
    o.pose().pose().position().x(1.0 * i);
    o.pose().pose().position().y(-0.5 * i);
    o.pose().pose().orientation().w(1.0);
    o.twist().twist().linear().x(0.25 * i);
    odom.write(o);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(client.wait(10.0), 0) << client.out();
  const std::string line = client.out().substr(0, client.out().find('\n'));
  const json report = json::parse(line, nullptr, false);
  ASSERT_TRUE(report.is_object()) << client.out();

  // THEN Foxglove's parser took every schema, and the samples decode to what was written
  EXPECT_EQ(report.at("capabilities"), json::array({"clientPublish", "time"}));
  EXPECT_TRUE(report.at("schema_errors").empty()) << report.at("schema_errors").dump();
  EXPECT_GE(report.at("channels").size(), 10u);
  EXPECT_EQ(report.at("channels").at("/trustfly/odom").at("schemaName"), "nav_msgs/msg/Odometry");
  ASSERT_EQ(report.at("odom").size(), 5u);
  for (const json& o : report.at("odom")) {
    const double x = o.at("x");
    EXPECT_EQ(x, std::round(x)) << o.dump();
    EXPECT_GE(x, 1.0);
    EXPECT_EQ(o.at("y").get<double>(), -0.5 * x);
    EXPECT_EQ(o.at("vx").get<double>(), 0.25 * x);
    EXPECT_EQ(o.at("w").get<double>(), 1.0);
    EXPECT_EQ(o.at("frame_id"), "map");
    EXPECT_EQ(o.at("child_frame_id"), "base_link");
    EXPECT_EQ(o.at("covariance_length"), 36);
  }
  EXPECT_GT(report.at("time_frames").get<int>(), 0);
  EXPECT_TRUE(report.at("statuses").empty()) << report.at("statuses").dump();
  // and its CDR Twist reached DDS as geometry_msgs/Twist
  {
    std::unique_lock<std::mutex> lock(mutex);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(10), [&] { return !twists.empty(); }));
    EXPECT_EQ(twists[0].linear().x(), 0.6);
    EXPECT_EQ(twists[0].angular().z(), -0.3);
  }
  EXPECT_EQ(bridge.terminate(), 0) << bridge.out();
}

}  // namespace
}  // namespace trustfly::bridge
