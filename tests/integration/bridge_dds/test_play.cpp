// trustfly-play as a child process on its own DDS domain, loopback only. The test writes a
// recording with the MCAP Writer (CDR payloads from the generated types: /clock, odometry and a
// Twist topic outside the registry), subscribes with the generated types and checks that every
// message arrives in order with the values and stamps written, paced by --rate; that a
// recording whose writer was killed plays its whole chunks; that --loop starts over until
// stopped; and that bad files and flags exit with 2.
#include "child_process.hpp"
#include "trustfly/bridge/ros2_schemas.hpp"
#include "trustfly/dds/endpoint.hpp"
#include "trustfly/mcap/writer.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <regex>
#include <string>
#include <vector>

namespace trustfly::bridge {
namespace {

using bridge_test::Child;
using SteadyClock = std::chrono::steady_clock;

// Not used by any other test (grep the suite for domain ids; supervisor/domains.py leaves
// 60-64, 92-93, 110-125 and 150-229 to fixed tests and allocates 30-59 and 126-149).
constexpr int kDomain = 94;
constexpr std::uint64_t kStartNs = 1'700'000'000'000'000'000ull;  // the first log time
constexpr std::uint64_t kTickNs = 20'000'000ull;                  // 50 Hz

const dds::TopicSpec<geometry_msgs::msg::TwistPubSubType> kReplayTwist{
    "/replay/twist", "ros2_default", false, "every 4th tick", "the test's recording"};

template <typename PubSubT>
std::vector<std::uint8_t> cdrOf(const typename PubSubT::type& message) {
  PubSubT type;
  auto* data = const_cast<typename PubSubT::type*>(&message);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(data)());
  EXPECT_TRUE(type.serialize(data, &payload));
  return {payload.data, payload.data + payload.length};
}

std::int32_t secOf(std::uint64_t ns) { return static_cast<std::int32_t>(ns / 1'000'000'000ull); }
std::uint32_t nanosecOf(std::uint64_t ns) {
  return static_cast<std::uint32_t>(ns % 1'000'000'000ull);
}

// A recording of `ticks` ticks at 50 Hz: /clock and /trustfly/odom every tick (odometry
// stamped with the tick's time, x = tick), /replay/twist every 4th (linear.x = tick). The odometry
// of a tick is written before its clock and every fifth tick's pair is written after the next
// one, so the file is out of log-time order. Small chunks, zstd.
void writeRecording(const std::string& path, int ticks) {
  mcap::Writer w;
  mcap::WriterOptions o;
  o.chunk_size_bytes = 1024;
  ASSERT_EQ(w.open(path, o), std::nullopt);
  const std::map<std::string, std::string> qos = {{mcap::kOfferedQosProfilesKey, "- history: 1\n"}};
  auto channel = [&](const std::string& topic, const std::string& type) {
    const std::uint16_t schema =
        w.addSchema(type, mcap::kSchemaEncodingRos2Msg, ros2MsgSchema(type).value_or(""));
    return w.addChannel(schema, topic, mcap::kMessageEncodingCdr, qos);
  };
  const std::uint16_t clock = channel("/clock", "rosgraph_msgs/msg/Clock");
  const std::uint16_t odom = channel("/trustfly/odom", "nav_msgs/msg/Odometry");
  const std::uint16_t twist = channel("/replay/twist", "geometry_msgs/msg/Twist");
  ASSERT_NE(clock * odom * twist, 0) << w.error();
  auto writeTick = [&](int i) {
    const std::uint64_t t = kStartNs + kTickNs * static_cast<std::uint64_t>(i);
    nav_msgs::msg::Odometry od;
    od.header().frame_id("map");
    od.header().stamp().sec(secOf(t));
    od.header().stamp().nanosec(nanosecOf(t));
    od.child_frame_id("base_link");
    od.pose().pose().position().x(i);
    const auto od_cdr = cdrOf<nav_msgs::msg::OdometryPubSubType>(od);
    ASSERT_TRUE(w.writeNext(odom, t, t, od_cdr.data(), od_cdr.size()));
    rosgraph_msgs::msg::Clock c;
    c.clock().sec(secOf(t));
    c.clock().nanosec(nanosecOf(t));
    const auto c_cdr = cdrOf<rosgraph_msgs::msg::ClockPubSubType>(c);
    ASSERT_TRUE(w.writeNext(clock, t, t, c_cdr.data(), c_cdr.size()));
    if (i % 4 == 0) {
      geometry_msgs::msg::Twist tw;
      tw.linear().x(i);
      const auto tw_cdr = cdrOf<geometry_msgs::msg::TwistPubSubType>(tw);
      ASSERT_TRUE(w.writeNext(twist, t, t, tw_cdr.data(), tw_cdr.size()));
    }
  };
  for (int i = 0; i < ticks; ++i) {
    if (i % 5 == 0 && i + 1 < ticks) {
      writeTick(i + 1);
      writeTick(i);
      ++i;
    } else {
      writeTick(i);
    }
  }
  ASSERT_EQ(w.close(), std::nullopt);
}

std::uint64_t nsOf(const builtin_interfaces::msg::Time& t) {
  return static_cast<std::uint64_t>(t.sec()) * 1'000'000'000ull + t.nanosec();
}

class PlayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("ROS_LOCALHOST_ONLY", "1", 1);
    unsetenv("TRUSTFLY_DDS_NETWORK");
    unsetenv("TRUSTFLY_DDS_PARTICIPANT_PROFILE");
    dir_ =
        std::filesystem::path(::testing::TempDir()) / ("trustfly_play_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
    dds::ParticipantOptions po = dds::ParticipantOptions::named("play_test");
    po.domain_id = kDomain;
    participant_ = std::make_unique<dds::Participant>(po);
    auto keep = [this](auto& into, const auto& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      into.push_back(m);
      last_ = SteadyClock::now();
      cv_.notify_all();
    };
    odom_reader_ = std::make_unique<dds::Reader<nav_msgs::msg::OdometryPubSubType>>(
        *participant_, dds::topics::kOdom, [this, keep](const nav_msgs::msg::Odometry& m) {
          keep(odom_, m);
          std::lock_guard<std::mutex> lock(mutex_);
          if (odom_.size() == 1) first_odom_ = last_;
        });
    clock_reader_ = std::make_unique<dds::Reader<rosgraph_msgs::msg::ClockPubSubType>>(
        *participant_, dds::topics::kClock,
        [this, keep](const rosgraph_msgs::msg::Clock& m) { keep(clock_, m); });
    twist_reader_ = std::make_unique<dds::Reader<geometry_msgs::msg::TwistPubSubType>>(
        *participant_, kReplayTwist,
        [this, keep](const geometry_msgs::msg::Twist& m) { keep(twist_, m); });
  }
  void TearDown() override {
    odom_reader_.reset();
    clock_reader_.reset();
    twist_reader_.reset();
    participant_.reset();
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::unique_ptr<Child> play(const std::string& file, std::vector<std::string> extra) {
    std::vector<std::string> args = {TRUSTFLY_PLAY_EXE,       file,        "--domain",
                                     std::to_string(kDomain), "--delay-s", "20"};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<Child>(args);
  }

  // The N of "trustfly-play: done N messages", or -1.
  static long doneCount(const std::string& out) {
    std::smatch m;
    if (!std::regex_search(out, m, std::regex(R"(trustfly-play: done (\d+) messages)"))) return -1;
    return std::stol(m[1]);
  }

  bool waitForClocks(std::size_t n, double timeout_s) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                        [&] { return clock_.size() >= n; });
  }

  std::filesystem::path dir_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<nav_msgs::msg::OdometryPubSubType>> odom_reader_;
  std::unique_ptr<dds::Reader<rosgraph_msgs::msg::ClockPubSubType>> clock_reader_;
  std::unique_ptr<dds::Reader<geometry_msgs::msg::TwistPubSubType>> twist_reader_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<nav_msgs::msg::Odometry> odom_;
  std::vector<rosgraph_msgs::msg::Clock> clock_;
  std::vector<geometry_msgs::msg::Twist> twist_;
  SteadyClock::time_point first_odom_, last_;
};

TEST_F(PlayTest, EveryMessageArrivesInOrderWithItsStampsPacedByRate) {
  // GIVEN a recording of 60 ticks (1.18 s of log time), written partly out of order
  const std::string file = path("mission.mcap");
  writeRecording(file, 60);
  // WHEN it is played at twice its speed
  const auto child = play(file, {"--rate", "2"});
  ASSERT_TRUE(child->waitFor("trustfly-play: ready", 30.0)) << child->out();
  EXPECT_NE(child->out().find("(135 messages, 3 topics, domain 94, rate 2)"), std::string::npos)
      << child->out();
  // THEN it ends by itself with exit code 0 after all 60 + 60 + 15 messages
  ASSERT_EQ(child->wait(40.0), 0) << child->out();
  EXPECT_EQ(doneCount(child->out()), 135) << child->out();
  ASSERT_TRUE(waitForClocks(60, 10.0));
  std::lock_guard<std::mutex> lock(mutex_);
  // AND odometry, clock and twist arrive in log-time order with the stamps and values written
  ASSERT_EQ(odom_.size(), 60u);
  ASSERT_EQ(clock_.size(), 60u);
  ASSERT_EQ(twist_.size(), 15u);
  for (int i = 0; i < 60; ++i) {
    const std::uint64_t t = kStartNs + kTickNs * static_cast<std::uint64_t>(i);
    const auto& od = odom_[static_cast<std::size_t>(i)];
    EXPECT_EQ(nsOf(od.header().stamp()), t) << "odometry " << i;
    EXPECT_EQ(od.pose().pose().position().x(), i);
    EXPECT_EQ(od.header().frame_id(), "map");
    EXPECT_EQ(od.child_frame_id(), "base_link");
    EXPECT_EQ(nsOf(clock_[static_cast<std::size_t>(i)].clock()), t) << "clock " << i;
  }
  for (int k = 0; k < 15; ++k) EXPECT_EQ(twist_[static_cast<std::size_t>(k)].linear().x(), 4 * k);
  // AND the 1.18 s of log time took about 0.59 s (only a lower bound: on a loaded machine
  // delivery may lag, never lead)
  const double span_s = std::chrono::duration<double>(last_ - first_odom_).count();
  EXPECT_GE(span_s, 0.7 * 59 * 0.020 / 2) << "played too fast";
}

TEST_F(PlayTest, RecordingOfAKilledWriterPlaysItsWholeChunks) {
  // GIVEN a recording cut in its middle, as a killed writer leaves it (no summary, no footer)
  const std::string whole = path("whole.mcap");
  writeRecording(whole, 60);
  std::ifstream in(whole, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string cut = path("cut.mcap");
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  // WHEN it is played
  const auto child = play(cut, {"--rate", "4"});
  // THEN it plays the messages of its whole chunks, a prefix of the recording, and exits 0
  ASSERT_EQ(child->wait(40.0), 0) << child->out();
  const long n = doneCount(child->out());
  EXPECT_GT(n, 20) << child->out();
  EXPECT_LT(n, 135) << child->out();
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait_for(lock, std::chrono::seconds(10), [&] {
    return static_cast<long>(odom_.size() + clock_.size() + twist_.size()) >= n;
  });
  EXPECT_EQ(static_cast<long>(odom_.size() + clock_.size() + twist_.size()), n);
  // (a pair of ticks written out of order may be split by the cut: stamps increase, on ticks)
  for (std::size_t i = 0; i < odom_.size(); ++i) {
    const std::uint64_t t = nsOf(odom_[i].header().stamp());
    EXPECT_EQ((t - kStartNs) % kTickNs, 0u) << "odometry " << i;
    if (i > 0) {
      EXPECT_GT(t, nsOf(odom_[i - 1].header().stamp())) << "odometry " << i;
    }
  }
}

TEST_F(PlayTest, LoopStartsOverUntilStopped) {
  // GIVEN a recording of 5 ticks played with --loop
  const std::string file = path("short.mcap");
  writeRecording(file, 5);
  const auto child = play(file, {"--rate", "0.5", "--loop"});
  // THEN /clock starts over: more clock samples than recorded, the first time again
  ASSERT_TRUE(waitForClocks(12, 30.0)) << child->out();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    EXPECT_EQ(nsOf(clock_[5].clock()), kStartNs);
    EXPECT_EQ(nsOf(clock_[10].clock()), kStartNs);
  }
  // AND SIGTERM stops it with exit code 0
  EXPECT_EQ(child->terminate(), 0) << child->out();
  EXPECT_NE(child->out().find("trustfly-play: stopped after"), std::string::npos) << child->out();
}

TEST_F(PlayTest, BadFilesAndFlagsExitWith2) {
  const std::string text = path("text.mcap");
  std::ofstream(text) << "not a recording\n";
  const std::string good = path("good.mcap");
  writeRecording(good, 2);
  const std::vector<std::vector<std::string>> cases = {
      {TRUSTFLY_PLAY_EXE, path("missing.mcap")},
      {TRUSTFLY_PLAY_EXE, text},
      {TRUSTFLY_PLAY_EXE},
      {TRUSTFLY_PLAY_EXE, good, good},
      {TRUSTFLY_PLAY_EXE, good, "--rate", "-1"},
      {TRUSTFLY_PLAY_EXE, good, "--domain", "300"},
      {TRUSTFLY_PLAY_EXE, good, "--speed", "2"},
  };
  for (const auto& args : cases) {
    Child child(args);
    EXPECT_EQ(child.wait(20.0), 2) << args.back() << ": " << child.out();
    EXPECT_EQ(child.out().find("ready"), std::string::npos) << child.out();
  }
}

}  // namespace
}  // namespace trustfly::bridge
