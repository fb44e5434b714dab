// Cross-vendor interop, standalone (no mission needed): this process is trustfly on Fast DDS
// (trustfly::dds, topic registry, trustfly_localhost profile) and publishes /trustfly/odom,
// /clock and /tf the way trustfly-sim does; the child trustfly_cyclone_peer is a ROS 2 stand-in
// on Cyclone DDS (what rmw_cyclonedds_cpp uses), built from the same IDL by idlc, which checks
// what it receives and publishes /cmd_vel back. Both directions are asserted, on values, not just
// counts: the odometry follows a known circle, so a field misplaced on the wire shows.
#include "trustfly/dds/convert.hpp"
#include "trustfly/dds/endpoint.hpp"
#include "trustfly/dds/participant.hpp"
#include "trustfly/dds/topics.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace {

using namespace trustfly::dds;  // NOLINT: test of the DDS layer

// PLATFORM.md: Cyclone DDS on loopback only, interoperating with the trustfly_localhost profile.
constexpr const char* kCycloneLoopbackUri =
    "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface "
    "address=\"127.0.0.1\"/></Interfaces><AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer address=\"127.0.0.1\"/>"
    "</Peers></Discovery></Domain></CycloneDDS>";

// The peer's command (cyclone_peer.cpp): exact binary fractions.
constexpr double kCmdLinearX = 0.5, kCmdLinearY = -0.25, kCmdLinearZ = 0.125, kCmdAngularZ = 0.375;

// The synthetic flight: a 1 m circle around (10, 0) at 1.5 m, 1 m/s forward, yaw along the path.
constexpr double kCx = 10.0, kAltitude = 1.5;
constexpr double kPi = 3.14159265358979323846;
constexpr int kSamples = 20, kCommands = 20;

geometry_msgs::msg::Quaternion yawQuaternion(double yaw) {
  geometry_msgs::msg::Quaternion q;
  q.x(0.0);
  q.y(0.0);
  q.z(std::sin(0.5 * yaw));
  q.w(std::cos(0.5 * yaw));
  return q;
}

void fillFlight(double t, nav_msgs::msg::Odometry* odom, tf2_msgs::msg::TFMessage* tf,
                rosgraph_msgs::msg::Clock* clock) {
  const auto stamp = timeToMsg(t);
  const auto q = yawQuaternion(t + kPi / 2.0);
  odom->header().stamp(stamp);
  odom->header().frame_id("map");
  odom->child_frame_id("base_link");
  odom->pose().pose().position().x(kCx + std::cos(t));
  odom->pose().pose().position().y(std::sin(t));
  odom->pose().pose().position().z(kAltitude);
  odom->pose().pose().orientation(q);
  odom->twist().twist().linear().x(1.0);  // body frame (child_frame_id)
  odom->twist().twist().angular().z(1.0);

  geometry_msgs::msg::TransformStamped ts;
  ts.header().stamp(stamp);
  ts.header().frame_id("map");
  ts.child_frame_id("base_link");
  ts.transform().translation().x(kCx + std::cos(t));
  ts.transform().translation().y(std::sin(t));
  ts.transform().translation().z(kAltitude);
  ts.transform().rotation(q);
  tf->transforms().assign(1, ts);
  clock->clock(stamp);
}

// The peer as a child process: stdout on a pipe, the Cyclone configuration and domain in its
// environment (any inherited CYCLONEDDS_URI / ROS_DOMAIN_ID replaced).
class Peer {
 public:
  Peer(int domain, const std::vector<std::string>& args) {
    std::vector<std::string> env;
    for (char** e = environ; *e != nullptr; ++e) {
      if (std::strncmp(*e, "CYCLONEDDS_URI=", 15) != 0 &&
          std::strncmp(*e, "ROS_DOMAIN_ID=", 14) != 0) {
        env.emplace_back(*e);
      }
    }
    env.push_back(std::string("CYCLONEDDS_URI=") + kCycloneLoopbackUri);
    env.push_back("ROS_DOMAIN_ID=" + std::to_string(domain));
    std::vector<char*> envp;
    for (auto& s : env) {
      envp.push_back(s.data());
    }
    envp.push_back(nullptr);
    std::vector<std::string> argv_s{TRUSTFLY_CYCLONE_PEER};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& s : argv_s) {
      argv.push_back(s.data());
    }
    argv.push_back(nullptr);

    int fds[2];
    EXPECT_EQ(pipe(fds), 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    posix_spawn_file_actions_addclose(&actions, fds[1]);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    spawned_ = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), envp.data()) == 0;
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    out_fd_ = fds[0];
  }
  ~Peer() {
    if (spawned_ && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    close(out_fd_);
  }
  bool spawned() const { return spawned_; }
  // True once the child has exited (non-blocking).
  bool poll() {
    if (!exited_ && waitpid(pid_, &status_, WNOHANG) == pid_) {
      exited_ = true;
    }
    return exited_;
  }
  int exitCode() const { return exited_ && WIFEXITED(status_) ? WEXITSTATUS(status_) : -1; }
  // Everything the child wrote (call after it exited: its output is small, never fills the pipe).
  std::string output() {
    std::string out;
    char buf[4096];
    ssize_t n;
    while ((n = read(out_fd_, buf, sizeof buf)) > 0) {
      out.append(buf, static_cast<size_t>(n));
    }
    return out;
  }

 private:
  pid_t pid_{-1};
  int out_fd_{-1};
  int status_{0};
  bool spawned_{false};
  bool exited_{false};
};

// The numbers after `key` on its line of the peer's output (empty if absent).
std::vector<double> numbersAfter(const std::string& out, const std::string& key) {
  std::istringstream lines(out);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind(key + " ", 0) == 0) {
      std::istringstream in(line.substr(key.size()));
      std::vector<double> v;
      double x;
      while (in >> x) {
        v.push_back(x);
      }
      return v;
    }
  }
  return {};
}

TEST(CycloneInterop, CyclonePeerReceivesOdomClockTfAndFastDdsReceivesItsCmdVel) {
  // GIVEN trustfly's Fast DDS endpoints on a domain of this test's own (concurrent DDS tests of
  // other folders use the default domain), publishing a known flight at 100 Hz
  const int domain = 150 + static_cast<int>(getpid() % 80);
  ParticipantOptions options = ParticipantOptions::named("test_cyclone_interop");
  options.domain_id = domain;
  Participant participant(options);
  Writer<nav_msgs::msg::OdometryPubSubType> odom_writer(participant, topics::kOdom);
  Writer<rosgraph_msgs::msg::ClockPubSubType> clock_writer(participant, topics::kClock);
  Writer<tf2_msgs::msg::TFMessagePubSubType> tf_writer(participant, topics::kTf);
  std::mutex mutex;
  std::vector<geometry_msgs::msg::Twist> commands;
  Reader<geometry_msgs::msg::TwistPubSubType> cmd_reader(participant, topics::kCmdVel,
                                                         [&](const geometry_msgs::msg::Twist& m) {
                                                           std::lock_guard<std::mutex> lock(mutex);
                                                           commands.push_back(m);
                                                         });

  // WHEN the Cyclone DDS peer runs beside it until it has what it needs
  Peer peer(domain, {"--timeout", "20", "--samples", std::to_string(kSamples), "--commands",
                     std::to_string(kCommands)});
  ASSERT_TRUE(peer.spawned()) << "cannot spawn " << TRUSTFLY_CYCLONE_PEER;
  nav_msgs::msg::Odometry odom;
  tf2_msgs::msg::TFMessage tf;
  rosgraph_msgs::msg::Clock clock;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  for (int k = 0; !peer.poll() && std::chrono::steady_clock::now() < give_up; ++k) {
    fillFlight(0.01 * k, &odom, &tf, &clock);
    clock_writer.write(clock);
    odom_writer.write(odom);
    tf_writer.write(tf);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(peer.poll()) << "the Cyclone peer did not finish within 30 s";
  const std::string out = peer.output();
  // Commands sent just before the peer's exit were acknowledged, so they are here already.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));

  // THEN the Cyclone side received enough plausible odometry, clock and tf (its exit code)...
  EXPECT_EQ(peer.exitCode(), 0) << out;
  EXPECT_EQ(out.find("implausible"), std::string::npos) << out;
  // ...with the values we sent: the pose lies on the circle at the stamp's time, field for field
  const auto o = numbersAfter(out, "last_odom");  // t x y z qx qy qz qw vx vy vz wz
  ASSERT_EQ(o.size(), 12u) << out;
  const double t = o[0];
  EXPECT_NEAR(o[1], kCx + std::cos(t), 1e-9);
  EXPECT_NEAR(o[2], std::sin(t), 1e-9);
  EXPECT_EQ(o[3], kAltitude);
  EXPECT_EQ(o[4], 0.0);
  EXPECT_EQ(o[5], 0.0);
  EXPECT_NEAR(o[6], std::sin(0.5 * (t + kPi / 2.0)), 1e-9);
  EXPECT_NEAR(o[7], std::cos(0.5 * (t + kPi / 2.0)), 1e-9);
  EXPECT_EQ(o[8], 1.0);
  EXPECT_EQ(o[9], 0.0);
  EXPECT_EQ(o[10], 0.0);
  EXPECT_EQ(o[11], 1.0);
  const auto x = numbersAfter(out, "last_tf");  // t x y z qx qy qz qw
  ASSERT_EQ(x.size(), 8u) << out;
  EXPECT_NEAR(x[1], kCx + std::cos(x[0]), 1e-9);
  EXPECT_NEAR(x[2], std::sin(x[0]), 1e-9);
  EXPECT_EQ(x[3], kAltitude);
  EXPECT_NEAR(x[6] * x[6] + x[7] * x[7], 1.0, 1e-12);

  // ...and trustfly (Fast DDS) received the peer's /cmd_vel commands, intact. All were
  // acknowledged by a matched reader; a command sent in the instant before Fast DDS's side of
  // the match completes may be missed (volatile QoS), hence not an exact count.
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_GE(static_cast<int>(commands.size()), kCommands / 2);
  EXPECT_LE(static_cast<int>(commands.size()), kCommands);
  for (const auto& c : commands) {
    EXPECT_EQ(c.linear().x(), kCmdLinearX);
    EXPECT_EQ(c.linear().y(), kCmdLinearY);
    EXPECT_EQ(c.linear().z(), kCmdLinearZ);
    EXPECT_EQ(c.angular().x(), 0.0);
    EXPECT_EQ(c.angular().y(), 0.0);
    EXPECT_EQ(c.angular().z(), kCmdAngularZ);
  }
}

}  // namespace
