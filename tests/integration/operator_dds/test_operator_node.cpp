// trustfly-operator as a child process over DDS. The test plays the simulator (ForestWorld,
// VehicleState), a ROS 2 teleop (/cmd_vel) and the planner (reads OperatorInput).
#include "operator_node.hpp"

#include "trustfly/dds/convert.hpp"
#include "trustfly/dds/endpoint.hpp"
#include "trustfly/mission/mission.hpp"
#include "trustfly/operator/synthetic_pilot.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace trustfly::op {
namespace {

using Clock = std::chrono::steady_clock;
using trustfly_msgs::msg::OperatorInput;

// The node executable with its stdout on a pipe.
class Child {
 public:
  // stdin_path: a file opened as the child's stdin (e.g. /dev/null, a pseudo-terminal).
  explicit Child(std::vector<std::string> args, const std::string& stdin_path = "") {
    args.insert(args.begin(), TRUSTFLY_OPERATOR_EXE);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    int fds[2];
    EXPECT_EQ(pipe(fds), 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    posix_spawn_file_actions_addclose(&actions, fds[1]);
    if (!stdin_path.empty()) {
      posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, stdin_path.c_str(), O_RDWR, 0);
    }
    EXPECT_EQ(posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    fd_ = fds[0];
  }
  ~Child() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (fd_ >= 0) close(fd_);
  }

  // Reads stdout until `text` appears, EOF or the timeout.
  bool waitFor(const std::string& text, double timeout_s) {
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (out_.find(text) == std::string::npos) {
      const int ms = static_cast<int>(
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count());
      if (ms <= 0 || !readSome(ms)) return false;
    }
    return true;
  }
  // SIGTERM (optional), then the exit code (-1 if killed by a signal or timed out).
  int finish(bool terminate, double timeout_s = 10.0) {
    if (terminate) kill(pid_, SIGTERM);
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (Clock::now() < deadline) {
      readSome(50);
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        while (readSome(50)) {
        }
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
    }
    return -1;
  }
  const std::string& out() const { return out_; }

 private:
  bool readSome(int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return false;
    char buf[4096];
    const ssize_t n = read(fd_, buf, sizeof(buf));
    if (n <= 0) return false;
    out_.append(buf, static_cast<size_t>(n));
    return true;
  }
  pid_t pid_{-1};
  int fd_{-1};
  bool exited_{false};
  std::string out_;
};

// The planner's side: every OperatorInput, by sequence number.
class InputSink {
 public:
  explicit InputSink(dds::Participant& p)
      : reader_(p, dds::topics::kOperatorInput, [this](const OperatorInput& m) {
          {
            std::lock_guard<std::mutex> lock(mutex_);
            by_seq_[m.sequence_number()] = m;
            all_.push_back(m);
          }
          cv_.notify_all();
        }) {}
  std::optional<OperatorInput> waitFor(std::uint64_t seq, double timeout_s) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                      [&] { return by_seq_.count(seq) > 0; })) {
      return std::nullopt;
    }
    return by_seq_.at(seq);
  }
  // Blocks until at least `count` samples arrived in total.
  bool waitForCount(std::size_t count, double timeout_s) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                        [&] { return all_.size() >= count; });
  }
  bool has(std::uint64_t seq) {
    std::lock_guard<std::mutex> lock(mutex_);
    return by_seq_.count(seq) > 0;
  }
  std::vector<OperatorInput> all() {
    std::lock_guard<std::mutex> lock(mutex_);
    return all_;
  }
  dds::Reader<trustfly_msgs::msg::OperatorInputPubSubType>& reader() { return reader_; }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::uint64_t, OperatorInput> by_seq_;
  std::vector<OperatorInput> all_;
  dds::Reader<trustfly_msgs::msg::OperatorInputPubSubType> reader_;
};

// Matching is asymmetric: our reader sees the node's writer before that writer knows our
// reader, and a volatile sample written in between is never sent to us. Let discovery finish.
void settleDiscovery() { std::this_thread::sleep_for(std::chrono::milliseconds(300)); }

// Hover at the start position (simulator.yaml: start_position_m [1.5, 0, 1], yaw 0).
VehicleStateSample hoverState(std::uint64_t n, double period_s) {
  VehicleStateSample s;
  s.sequence = n;
  s.time_s = static_cast<double>(n) * period_s;
  s.position_W = Eigen::Vector3d(1.5, 0.0, 1.0);
  return s;
}

ForestWorld fewTrees() {
  ForestWorld w;
  w.seed = 42;
  w.trees = {{5.0, 0.4, 0.3, 5.0}, {6.5, -1.2, 0.25, 4.0}, {8.0, 1.5, 0.3, 5.5},
             {9.5, -0.2, 0.2, 4.5}, {11.0, 2.5, 0.35, 6.0}};
  return w;
}

TEST(OperatorDds, SyntheticPilotLockstepMatchesInProcessPilot) {
  // GIVEN a latched forest and the node started with synthetic pilot 1 in lockstep
  const mission::MissionConfigs configs = mission::loadMissionConfigs(TRUSTFLY_SOURCE_ROOT);
  const std::uint64_t every = static_cast<std::uint64_t>(configs.loop.cycle_every_states);
  const ForestWorld world = fewTrees();
  dds::Participant participant(dds::ParticipantOptions::named("operator_test_sim"));
  dds::Writer<trustfly_msgs::msg::ForestWorldPubSubType> world_writer(participant,
                                                                      dds::topics::kWorld);
  trustfly_msgs::msg::ForestWorld world_msg;
  worldToMsg(world, "sparse", &world_msg);
  ASSERT_TRUE(world_writer.write(world_msg));
  dds::Writer<trustfly_msgs::msg::VehicleStatePubSubType> state_writer(participant,
                                                                       dds::topics::kVehicleState);
  InputSink sink(participant);

  Child node({"--pilot", "synthetic:1", "--lockstep", "--seed", "7", "--root",
              TRUSTFLY_SOURCE_ROOT});
  ASSERT_TRUE(node.waitFor("trustfly-operator: ready", 15.0)) << node.out();
  ASSERT_TRUE(state_writer.waitForMatched(1, 10.0));
  ASSERT_TRUE(sink.reader().waitForMatched(1, 10.0));
  settleDiscovery();

  // The same pilot in this process, fed what the node sees after the wire.
  SyntheticPilot reference(configs.pilots[0], world, 7, configs.pilot);
  const CommandLimits& limits = configs.pilot.limits;

  // WHEN the simulator publishes ticks 0..50, waiting for OperatorInput(n) at each cycle tick
  int cycles = 0;
  bool any_deflection = false;
  for (std::uint64_t n = 0; n <= 50; ++n) {
    trustfly_msgs::msg::VehicleState msg;
    dds::toMsg(hoverState(n, configs.loop.state_period_s), &msg);
    ASSERT_TRUE(state_writer.write(msg));
    if (n % every != 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    // THEN OperatorInput(n) arrives, finite and within limits, equal to the reference pilot's
    const std::optional<OperatorInput> in = sink.waitFor(n, 10.0);
    ASSERT_TRUE(in.has_value()) << "no OperatorInput(" << n << ")\n" << node.out();
    ++cycles;
    VehicleStateSample seen;
    ASSERT_TRUE(dds::fromMsg(msg, &seen, nullptr));
    VehicleObservation obs;
    obs.stamp_s = seen.time_s;
    obs.position_W = seen.position_W;
    obs.velocity_W = seen.velocity_W;
    obs.yaw_rad = seen.yaw_rad;
    const StickCommand expected = reference.update(seen.time_s, obs);

    EXPECT_EQ(in->sequence_number(), n);
    EXPECT_EQ(in->source(), trustfly_msgs::msg::OperatorInput_Constants::SOURCE_SYNTHETIC);
    EXPECT_EQ(in->stamp().sec(), msg.stamp().sec());
    EXPECT_EQ(in->stamp().nanosec(), msg.stamp().nanosec());
    EXPECT_FALSE(in->stick_centred());
    ASSERT_TRUE(std::isfinite(in->forward_velocity_mps()) && std::isfinite(in->yaw_rate_radps()) &&
                std::isfinite(in->vertical_velocity_mps()));
    EXPECT_GE(in->forward_velocity_mps(), limits.min_forward_mps);
    EXPECT_LE(in->forward_velocity_mps(), limits.max_forward_mps);
    EXPECT_LE(std::abs(in->yaw_rate_radps()), limits.max_yaw_rate_radps);
    EXPECT_LE(std::abs(in->vertical_velocity_mps()), limits.max_vertical_mps);
    // Determinism across the wire: bit-identical commands and input counts.
    EXPECT_EQ(in->forward_velocity_mps(), expected.forward_mps) << "tick " << n;
    EXPECT_EQ(in->yaw_rate_radps(), expected.yaw_rate_radps) << "tick " << n;
    EXPECT_EQ(in->vertical_velocity_mps(), expected.vertical_mps) << "tick " << n;
    EXPECT_EQ(in->input_count(), reference.inputCount()) << "tick " << n;
    any_deflection = any_deflection || expected != centredStick();
  }
  EXPECT_EQ(cycles, 11);
  EXPECT_TRUE(any_deflection) << "the pilot never moved the stick: the comparison is vacuous";
  // Only cycle ticks are published.
  for (const OperatorInput& m : sink.all()) {
    EXPECT_EQ(m.sequence_number() % every, 0u);
  }
  EXPECT_EQ(node.finish(true), 0) << node.out();
  EXPECT_NE(node.out().find("published=11"), std::string::npos) << node.out();
  EXPECT_NE(node.out().find("missed_ticks=0"), std::string::npos) << node.out();
}

TEST(OperatorDds, SyntheticPilotDropsMalformedWorldThenFailsOnTimeout) {
  // GIVEN only a malformed forest (non-finite length) on the latched topic
  dds::Participant participant(dds::ParticipantOptions::named("operator_test_bad_world"));
  dds::Writer<trustfly_msgs::msg::ForestWorldPubSubType> world_writer(participant,
                                                                      dds::topics::kWorld);
  trustfly_msgs::msg::ForestWorld bad;
  worldToMsg(fewTrees(), "sparse", &bad);
  bad.length_m(std::numeric_limits<double>::quiet_NaN());
  ASSERT_TRUE(world_writer.write(bad));
  // WHEN the synthetic pilot waits for the forest
  Child node({"--pilot", "synthetic:1", "--world-timeout", "2"});
  EXPECT_TRUE(node.waitFor("trustfly-operator: ready", 15.0)) << node.out();
  // THEN the world is dropped and counted, and the node fails with exit 1 after the timeout
  EXPECT_EQ(node.finish(false, 15.0), 1) << node.out();
  EXPECT_NE(node.out().find("worlds_malformed=1"), std::string::npos) << node.out();
}

TEST(OperatorDds, BadFlagsAndKeyboardWithoutTerminalExitTwo) {
  Child no_tty({"--pilot", "keyboard"}, "/dev/null");
  EXPECT_EQ(no_tty.finish(false), 2);
  Child bad_pilot({"--pilot", "synthetic:99"});
  EXPECT_EQ(bad_pilot.finish(false), 2);
  Child bad_source({"--pilot", "gamepad"});
  EXPECT_EQ(bad_source.finish(false), 2);
}

TEST(OperatorDds, CmdVelIsMappedClampedAndNanIgnored) {
  // GIVEN the node reading /cmd_vel
  const mission::MissionConfigs configs = mission::loadMissionConfigs(TRUSTFLY_SOURCE_ROOT);
  const double period_s = configs.loop.state_period_s;
  dds::Participant participant(dds::ParticipantOptions::named("operator_test_teleop"));
  dds::Writer<trustfly_msgs::msg::VehicleStatePubSubType> state_writer(participant,
                                                                       dds::topics::kVehicleState);
  dds::Writer<geometry_msgs::msg::TwistPubSubType> twist_writer(participant, dds::topics::kCmdVel);
  InputSink sink(participant);
  // A silence timeout long enough that a loaded machine cannot make the test flaky.
  const std::string config = testing::TempDir() + "operator_dds_test.yaml";
  {
    std::FILE* f = std::fopen(config.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fprintf(f, "operator:\n  cmd_vel: {silence_timeout_s: 1.5}\n");
    std::fclose(f);
  }
  Child node({"--pilot", "ros2", "--config", config});
  ASSERT_TRUE(node.waitFor("trustfly-operator: ready", 15.0)) << node.out();
  ASSERT_TRUE(state_writer.waitForMatched(1, 10.0));
  ASSERT_TRUE(twist_writer.waitForMatched(1, 10.0));
  ASSERT_TRUE(sink.reader().waitForMatched(1, 10.0));
  settleDiscovery();

  auto sendState = [&](std::uint64_t n) {
    trustfly_msgs::msg::VehicleState msg;
    dds::toMsg(hoverState(n, period_s), &msg);
    ASSERT_TRUE(state_writer.write(msg));
  };
  auto sendTwist = [&](double vx, double vz, double wz) {
    geometry_msgs::msg::Twist t;
    t.linear().x(vx);
    t.linear().z(vz);
    t.angular().z(wz);
    ASSERT_TRUE(twist_writer.write(t));
  };
  const auto settle = [] { std::this_thread::sleep_for(std::chrono::milliseconds(100)); };

  // WHEN nothing was sent yet THEN the stick is centred and flagged so
  sendState(0);
  std::optional<OperatorInput> in = sink.waitFor(0, 10.0);
  ASSERT_TRUE(in.has_value()) << node.out();
  EXPECT_EQ(in->source(), trustfly_msgs::msg::OperatorInput_Constants::SOURCE_ROS2);
  EXPECT_TRUE(in->stick_centred());
  EXPECT_EQ(in->forward_velocity_mps(), 0.0);
  EXPECT_EQ(in->input_count(), 0u);

  // WHEN an out-of-range Twist arrives THEN it is mapped (x->v_x, z->v_z, angular.z->omega)
  // and clamped to the operator limits (v_x <= 2, |omega| <= 1)
  sendTwist(3.0, 0.3, -2.0);
  settle();
  sendState(5);
  in = sink.waitFor(5, 10.0);
  ASSERT_TRUE(in.has_value()) << node.out();
  EXPECT_EQ(in->sequence_number(), 5u);
  EXPECT_FALSE(in->stick_centred());
  EXPECT_DOUBLE_EQ(in->forward_velocity_mps(), 2.0);
  EXPECT_DOUBLE_EQ(in->yaw_rate_radps(), -1.0);
  EXPECT_DOUBLE_EQ(in->vertical_velocity_mps(), 0.3);
  EXPECT_EQ(in->input_count(), 1u);

  // WHEN a NaN Twist and a malformed VehicleState(10) arrive THEN both are dropped: no
  // OperatorInput(10), and OperatorInput(15) still carries the last good command
  sendTwist(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0);
  {
    trustfly_msgs::msg::VehicleState bad;
    dds::toMsg(hoverState(10, period_s), &bad);
    bad.position().x(std::numeric_limits<double>::quiet_NaN());
    ASSERT_TRUE(state_writer.write(bad));
  }
  settle();
  sendState(15);
  in = sink.waitFor(15, 10.0);
  ASSERT_TRUE(in.has_value()) << node.out();
  EXPECT_FALSE(sink.has(10));
  EXPECT_DOUBLE_EQ(in->forward_velocity_mps(), 2.0);
  EXPECT_DOUBLE_EQ(in->yaw_rate_radps(), -1.0);
  EXPECT_FALSE(in->stick_centred());
  EXPECT_EQ(in->input_count(), 1u);

  // WHEN the teleop falls silent beyond the timeout THEN the stick is centred (not an input)
  std::this_thread::sleep_for(std::chrono::milliseconds(1800));
  sendState(20);
  in = sink.waitFor(20, 10.0);
  ASSERT_TRUE(in.has_value()) << node.out();
  EXPECT_TRUE(in->stick_centred());
  EXPECT_EQ(in->forward_velocity_mps(), 0.0);
  EXPECT_EQ(in->yaw_rate_radps(), 0.0);
  EXPECT_EQ(in->input_count(), 1u);

  // WHEN VehicleState(20) is repeated unchanged (a restarted sim resending its uncommitted tick,
  // docs/loop.md) THEN OperatorInput(20) is re-sent exactly as it was, without a new command
  // being read; and an older tick (15) afterwards is stale: no second OperatorInput(15)
  sendState(20);
  settle();
  sendState(15);
  sendState(25);
  ASSERT_TRUE(sink.waitFor(25, 10.0).has_value()) << node.out();
  std::vector<OperatorInput> twenties;
  int fifteens = 0;
  for (const OperatorInput& m : sink.all()) {
    if (m.sequence_number() == 20) twenties.push_back(m);
    fifteens += m.sequence_number() == 15 ? 1 : 0;
  }
  ASSERT_EQ(twenties.size(), 2u);
  EXPECT_TRUE(twenties[0] == twenties[1]);
  EXPECT_EQ(fifteens, 1);

  EXPECT_EQ(node.finish(true), 0) << node.out();
  const std::string& out = node.out();
  for (const char* counter : {"twists=2 ", "rejected=1 ", "clamped=1 ", "silence_timeouts=1",
                              "malformed=1 ", "stale=1 ", "repeated=1 ", "republished=1 ",
                              "published=5 "}) {
    EXPECT_NE(out.find(counter), std::string::npos) << counter << " in " << out;
  }
}

TEST(OperatorDds, KeyboardOnPseudoTerminalPublishesHeldCommand) {
  // GIVEN the node with a pseudo-terminal as its controlling input
  const mission::MissionConfigs configs = mission::loadMissionConfigs(TRUSTFLY_SOURCE_ROOT);
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(grantpt(master), 0);
  ASSERT_EQ(unlockpt(master), 0);
  const std::string slave = ptsname(master);
  dds::Participant participant(dds::ParticipantOptions::named("operator_test_keyboard"));
  dds::Writer<trustfly_msgs::msg::VehicleStatePubSubType> state_writer(participant,
                                                                       dds::topics::kVehicleState);
  InputSink sink(participant);
  Child node({"--pilot", "keyboard"}, slave);
  ASSERT_TRUE(node.waitFor("trustfly-operator: ready", 15.0)) << node.out();
  ASSERT_TRUE(state_writer.waitForMatched(1, 10.0));
  ASSERT_TRUE(sink.reader().waitForMatched(1, 10.0));
  settleDiscovery();
  auto sendState = [&](std::uint64_t n) {
    trustfly_msgs::msg::VehicleState msg;
    dds::toMsg(hoverState(n, configs.loop.state_period_s), &msg);
    ASSERT_TRUE(state_writer.write(msg));
  };

  // WHEN a cycle tick arrives before any key THEN the centred stick is published
  sendState(0);
  std::optional<OperatorInput> in = sink.waitFor(0, 10.0);
  ASSERT_TRUE(in.has_value()) << node.out();
  EXPECT_EQ(in->source(), trustfly_msgs::msg::OperatorInput_Constants::SOURCE_KEYBOARD);
  EXPECT_EQ(in->forward_velocity_mps(), 0.0);

  // WHEN 'w' is pressed THEN the new command goes out at once and is held at the next tick
  ASSERT_EQ(write(master, "w", 1), 1);
  ASSERT_TRUE(sink.waitForCount(2, 10.0)) << node.out();
  EXPECT_DOUBLE_EQ(sink.all()[1].forward_velocity_mps(), 0.25);
  sendState(5);
  in = sink.waitFor(5, 10.0);
  ASSERT_TRUE(in.has_value()) << node.out();
  EXPECT_DOUBLE_EQ(in->forward_velocity_mps(), 0.25);
  EXPECT_EQ(in->yaw_rate_radps(), 0.0);
  EXPECT_EQ(in->input_count(), 1u);

  // WHEN 'q' is pressed THEN the stick is centred on the wire and the node exits cleanly
  ASSERT_EQ(write(master, "q", 1), 1);
  EXPECT_EQ(node.finish(false), 0) << node.out();
  ASSERT_TRUE(sink.waitForCount(4, 5.0));
  EXPECT_EQ(sink.all().back().forward_velocity_mps(), 0.0);
  EXPECT_NE(node.out().find("keys=2"), std::string::npos) << node.out();
  close(master);
}

}  // namespace
}  // namespace trustfly::op
