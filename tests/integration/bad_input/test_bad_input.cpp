// Bad input against the real service executables (docs/reliability.md, "Bad input"). Each test
// starts one service binary (--status-file), publishes garbage at it from small test
// publishers on trustfly::dds, and checks that the service keeps running, still answers valid
// input afterwards, and counted every rejection in its status file. The config test starts every
// binary with a broken config and an unknown QoS profile: exit 2 with the key / profile named.
// Own DDS domain (92), loopback only.
#include "trustfly/dds/convert.hpp"
#include "trustfly/dds/endpoint.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace trustfly::dds {
namespace {

namespace msg = trustfly_msgs::msg;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
const std::string kRoot = TRUSTFLY_SOURCE_ROOT;

// Before any participant: this test's own domain, loopback only (children inherit it).
void useTestDomain() {
  setenv("ROS_DOMAIN_ID", "92", 1);
  setenv("ROS_LOCALHOST_ONLY", "1", 1);
  if (std::getenv("TRUSTFLY_QOS_PROFILES") == nullptr) {
    setenv("TRUSTFLY_QOS_PROFILES", (kRoot + "/orchestration/qos/profiles.xml").c_str(), 1);
  }
  unsetenv("TRUSTFLY_DDS_PARTICIPANT_PROFILE");
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void writeFile(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

struct TempDir {
  std::string path;
  TempDir() {
    char tmpl[] = "/tmp/trustfly_bad_input_XXXXXX";
    const char* dir = mkdtemp(tmpl);
    path = dir != nullptr ? dir : "";
  }
  ~TempDir() {
    std::error_code ignored;
    if (!path.empty()) std::filesystem::remove_all(path, ignored);
  }
};

// A service binary as a child process; stdout/stderr into files, extra environment variables.
class Child {
 public:
  Child(const std::string& binary, std::vector<std::string> args, const std::string& dir,
        const std::vector<std::string>& extra_env = {}) {
    out_path_ = dir + "/stdout.txt";
    err_path_ = dir + "/stderr.txt";
    args.insert(args.begin(), binary);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::vector<std::string> env(extra_env);
    for (char** e = environ; *e != nullptr; ++e) env.emplace_back(*e);  // first wins
    std::vector<char*> envp;
    for (auto& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    spawned_ = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), envp.data()) == 0;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Child() {
    if (running()) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  bool spawned() const { return spawned_; }
  bool running() {
    poll();
    return spawned_ && !exited_;
  }
  std::string out() const { return readFile(out_path_); }
  std::string err() const { return readFile(err_path_); }
  bool waitForOutput(const std::string& text, double timeout_s) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (Clock::now() < end) {
      if (out().find(text) != std::string::npos) return true;
      if (!running()) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  // Exit code, or -1 on a timeout / death by signal.
  int wait(double timeout_s) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (running() && Clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return exited_ ? code_ : -1;
  }
  int terminate(double timeout_s) {
    if (running()) kill(pid_, SIGTERM);
    return wait(timeout_s);
  }

 private:
  void poll() {
    if (!spawned_ || exited_) return;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      exited_ = true;
      code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
  }
  pid_t pid_{0};
  bool spawned_{false};
  bool exited_{false};
  int code_{-1};
  std::string out_path_, err_path_;
};

// counters.<key> of a status file (service.hpp), -1 when absent.
long long statusCounter(const std::string& status_path, const std::string& key) {
  const std::string text = readFile(status_path);
  const auto counters = text.find("\"counters\"");
  if (counters == std::string::npos) return -1;
  const auto at = text.find("\"" + key + "\": ", counters);
  if (at == std::string::npos) return -1;
  return std::atoll(text.c_str() + at + key.size() + 4);
}

// Waits until the status file shows counters.<key> >= at_least (it is rewritten every 0.1 s).
long long waitForCounter(const std::string& status_path, const std::string& key,
                         long long at_least, double timeout_s = 5.0) {
  const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
  long long v = statusCounter(status_path, key);
  while (v < at_least && Clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    v = statusCounter(status_path, key);
  }
  return v;
}

// Samples of one topic kept by a sequence-like key.
template <typename Message>
class Inbox {
 public:
  void add(std::uint64_t key, const Message& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    by_key_[key] = m;
    cv_.notify_all();
  }
  bool waitFor(std::uint64_t key, double timeout_s, Message* out) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                      [&] { return by_key_.count(key) > 0; })) {
      return false;
    }
    *out = by_key_[key];
    return true;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::uint64_t, Message> by_key_;
};

VehicleStateSample hoverAt(std::uint64_t n, const Eigen::Vector3d& p) {
  VehicleStateSample s;
  s.sequence = n;
  s.time_s = 0.01 * static_cast<double>(n);
  s.position_W = p;
  return s;
}

// A free-space ESDF window (5 m everywhere) around p: 64 x 64 x 16 voxels of 0.1 m.
void fillFreeEsdf(msg::LocalEsdf* m, std::uint64_t n, double t_s, const Eigen::Vector3d& p) {
  m->origin_x_m(p.x() - 3.2);
  m->origin_y_m(p.y() - 3.2);
  m->origin_z_m(0.2);
  m->resolution_m(0.1);
  m->stamp(timeToMsg(t_s));
  m->sequence_number(n);
  m->size_x(64);
  m->size_y(64);
  m->size_z(16);
  m->flags(0);
  std::fill(m->distance_m().begin(), m->distance_m().begin() + 64 * 64 * 16, 5.0f);
}

msg::TrustState validTrust(std::uint64_t n, double t_s) {
  msg::TrustState m;
  m.stamp(timeToMsg(t_s));
  m.sequence_number(n);
  m.trust(0.8);
  m.safety(1.0);
  m.visibility(1.0);
  m.performance_safety(1.0);
  m.performance_visibility(1.0);
  m.performance(1.0);
  m.capability(0.9);
  m.alpha_star(0.5);
  return m;
}

TEST(BadInput, PlannerRejectsBadOperatorInputTrustStateAndEsdfAndKeepsPlanning) {
  // GIVEN trustfly-planner in lockstep (short waits) and this process as sim, operator, trust
  // and perception
  useTestDomain();
  const TempDir tmp;
  ASSERT_FALSE(tmp.path.empty());
  const std::string status = tmp.path + "/planner.json";
  Participant participant(ParticipantOptions::named("bad_input_test"));
  Writer<msg::VehicleStatePubSubType> state_writer(participant, topics::kVehicleState);
  Writer<msg::OperatorInputPubSubType> input_writer(participant, topics::kOperatorInput);
  Writer<msg::TrustStatePubSubType> trust_writer(participant, topics::kTrustState);
  Writer<msg::LocalEsdfPubSubType> esdf_writer(participant, topics::kLocalEsdf);
  Inbox<msg::PlannerStatus> statuses;
  Reader<msg::PlannerStatusPubSubType> status_reader(
      participant, topics::kPlannerStatus,
      [&](const msg::PlannerStatus& s) { statuses.add(s.planned_from_sequence(), s); });
  Child planner(TRUSTFLY_PLANNER_BIN,
                {"--lockstep", "--wait-timeout-s", "0.4", "--status-file", status,
                 "--status-period-s", "0.1"},
                tmp.path);
  ASSERT_TRUE(planner.spawned());
  ASSERT_TRUE(planner.waitForOutput("trustfly-planner: ready", 20.0)) << planner.err();
  ASSERT_TRUE(state_writer.waitForMatched(1, 10.0) && input_writer.waitForMatched(1, 10.0) &&
              trust_writer.waitForMatched(1, 10.0) && esdf_writer.waitForMatched(1, 10.0) &&
              status_reader.waitForMatched(1, 10.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));

  const Eigen::Vector3d p(2.0, 0.0, 1.0);
  enum class Bad { kNone, kInput, kTrust, kEsdf };
  struct Tick {
    double vx, w, vz;
    Bad bad;
    int esdf_case;  // for kEsdf: which inconsistency
  };
  // WHEN every cycle tick brings one kind of garbage, between valid ones
  const std::vector<Tick> ticks = {
      {1.0, 0.0, 0.0, Bad::kNone, 0},  {kNaN, 0.0, 0.0, Bad::kInput, 0},
      {0.5, kInf, 0.0, Bad::kInput, 0}, {50.0, 0.0, 0.0, Bad::kInput, 0},
      {0.5, 0.0, -5.0, Bad::kInput, 0}, {1.2, 0.0, 0.0, Bad::kEsdf, 0},
      {1.2, 0.0, 0.0, Bad::kEsdf, 1},   {1.2, 0.0, 0.0, Bad::kEsdf, 2},
      {1.2, 0.0, 0.0, Bad::kTrust, 0},  {1.5, 0.1, 0.0, Bad::kNone, 0},
  };
  std::vector<msg::PlannerStatus> seen;
  for (std::size_t i = 0; i < ticks.size(); ++i) {
    const Tick& k = ticks[i];
    const std::uint64_t n = 5 * (i + 1);
    const VehicleStateSample s = hoverAt(n, p);
    msg::OperatorInput in;
    in.stamp(timeToMsg(s.time_s));
    in.sequence_number(n);
    in.forward_velocity_mps(k.vx);
    in.yaw_rate_radps(k.w);
    in.vertical_velocity_mps(k.vz);
    in.input_count(static_cast<std::uint32_t>(i));
    ASSERT_TRUE(input_writer.write(in));
    msg::TrustState trust = validTrust(n, s.time_s);
    if (k.bad == Bad::kTrust) trust.trust(kNaN);
    ASSERT_TRUE(trust_writer.write(trust));
    msg::LocalEsdf* esdf = esdf_writer.loan();
    ASSERT_NE(esdf, nullptr);
    fillFreeEsdf(esdf, n, s.time_s, p);
    if (k.bad == Bad::kEsdf) {
      if (k.esdf_case == 0) esdf->size_z(1);             // a window below 2 voxels
      if (k.esdf_case == 1) esdf->size_z(1000);          // more voxels than the capacity
      if (k.esdf_case == 2) esdf->resolution_m(-0.1);    // negative voxel edge
    }
    ASSERT_TRUE(esdf_writer.publish(esdf));
    msg::VehicleState state;
    toMsg(s, &state);
    ASSERT_TRUE(state_writer.write(state));
    msg::PlannerStatus st;
    ASSERT_TRUE(statuses.waitFor(n, 10.0, &st)) << "no PlannerStatus for tick " << n << "\n"
                                                << planner.err();
    seen.push_back(st);
  }

  // THEN the planner answered every tick, planned with the last valid command whenever the
  // input was rejected, refused the ticks of the malformed ESDFs, and counted it all
  ASSERT_TRUE(planner.running()) << planner.err();
  EXPECT_DOUBLE_EQ(seen[0].command_forward_velocity_mps(), 1.0);
  for (std::size_t i = 1; i <= 4; ++i) {
    EXPECT_DOUBLE_EQ(seen[i].command_forward_velocity_mps(), 1.0) << "tick " << i;
    EXPECT_DOUBLE_EQ(seen[i].command_yaw_rate_radps(), 0.0) << "tick " << i;
    EXPECT_DOUBLE_EQ(seen[i].command_vertical_velocity_mps(), 0.0) << "tick " << i;
  }
  for (std::size_t i = 5; i <= 7; ++i) {
    EXPECT_EQ(seen[i].result(), msg::PlannerStatus_Constants::RESULT_STALE_ESDF) << "tick " << i;
  }
  EXPECT_NE(seen[0].result(), msg::PlannerStatus_Constants::RESULT_STALE_ESDF);
  EXPECT_NE(seen[9].result(), msg::PlannerStatus_Constants::RESULT_STALE_ESDF);
  EXPECT_DOUBLE_EQ(seen[9].command_forward_velocity_mps(), 1.5);  // valid input afterwards
  EXPECT_DOUBLE_EQ(seen[9].command_yaw_rate_radps(), 0.1);
  EXPECT_EQ(waitForCounter(status, "operator_rejected", 4), 4);
  EXPECT_EQ(waitForCounter(status, "esdf_malformed", 3), 3);
  EXPECT_EQ(waitForCounter(status, "trust_malformed", 1), 1);
  EXPECT_EQ(statusCounter(status, "cycles"), static_cast<long long>(ticks.size()));
  EXPECT_EQ(planner.terminate(10.0), 0) << planner.err();
}

TEST(BadInput, TrustDropsInconsistentEsdfsAndStillPublishesEveryTick) {
  // GIVEN trustfly-trust in lockstep and this process as simulator and perception
  useTestDomain();
  const TempDir tmp;
  ASSERT_FALSE(tmp.path.empty());
  const std::string status = tmp.path + "/trust.json";
  Participant participant(ParticipantOptions::named("bad_input_test"));
  Writer<msg::VehicleStatePubSubType> state_writer(participant, topics::kVehicleState);
  Writer<msg::LocalEsdfPubSubType> esdf_writer(participant, topics::kLocalEsdf);
  Inbox<msg::TrustState> trusts;
  Reader<msg::TrustStatePubSubType> trust_reader(
      participant, topics::kTrustState,
      [&](const msg::TrustState& m) { trusts.add(m.sequence_number(), m); });
  Child trust(TRUSTFLY_TRUST_BIN,
              {"--lockstep", "--wait-timeout", "1.0", "--status-file", status,
               "--status-period-s", "0.1"},
              tmp.path);
  ASSERT_TRUE(trust.spawned());
  ASSERT_TRUE(trust.waitForOutput("trustfly-trust: ready", 20.0)) << trust.err();
  ASSERT_TRUE(state_writer.waitForMatched(1, 10.0) && esdf_writer.waitForMatched(1, 10.0) &&
              trust_reader.waitForMatched(1, 10.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));

  // WHEN ticks 5 and 30 bring a valid ESDF and ticks 10..25 inconsistent ones
  const Eigen::Vector3d p(2.0, 0.0, 1.0);
  std::map<std::uint64_t, msg::TrustState> out;
  for (std::uint64_t n = 5; n <= 30; n += 5) {
    const VehicleStateSample s = hoverAt(n, p);
    msg::LocalEsdf* esdf = esdf_writer.loan();
    ASSERT_NE(esdf, nullptr);
    fillFreeEsdf(esdf, n, s.time_s, p);
    if (n == 10) esdf->size_x(1);
    if (n == 15) esdf->size_y(0xffffffffu);  // the product overflows 32 bits
    if (n == 20) esdf->origin_y_m(kNaN);
    if (n == 25) esdf->distance_m()[100] = std::numeric_limits<float>::infinity();
    ASSERT_TRUE(esdf_writer.publish(esdf));
    msg::VehicleState state;
    toMsg(s, &state);
    ASSERT_TRUE(state_writer.write(state));
    ASSERT_TRUE(trusts.waitFor(n, 10.0, &out[n])) << "no TrustState(" << n << ")\n" << trust.err();
  }

  // THEN every tick has its TrustState, the malformed ones as skipped samples, the valid one
  // afterwards is used again, and the status counts four malformed ESDFs
  ASSERT_TRUE(trust.running()) << trust.err();
  const std::uint32_t skipped_before = out[5].skipped_samples();
  EXPECT_EQ(out[25].skipped_samples(), skipped_before + 4);
  EXPECT_EQ(out[30].skipped_samples(), out[25].skipped_samples());
  EXPECT_EQ(waitForCounter(status, "malformed_esdf", 4), 4);
  EXPECT_NE(trust.err().find("non-finite distance"), std::string::npos) << trust.err();
  EXPECT_EQ(trust.terminate(10.0), 0) << trust.err();
}

TEST(BadInput, PerceptionDropsOversizeAndNonFiniteCloudsAndStillMapsValidOnes) {
  // GIVEN trustfly-perception and this process as the simulator's depth sensor
  useTestDomain();
  const TempDir tmp;
  ASSERT_FALSE(tmp.path.empty());
  const std::string status = tmp.path + "/perception.json";
  Participant participant(ParticipantOptions::named("bad_input_test"));
  Writer<msg::PointCloudPubSubType> cloud_writer(participant, topics::kDepthCloud);
  Reader<msg::LocalEsdfPubSubType> esdf_reader(participant, topics::kLocalEsdf);
  Child perception(TRUSTFLY_PERCEPTION_BIN,
                   {"--octomap", tmp.path + "/map.bt", "--status-file", status,
                    "--status-period-s", "0.1"},
                   tmp.path);
  ASSERT_TRUE(perception.spawned());
  ASSERT_TRUE(perception.waitForOutput("trustfly-perception: ready", 20.0)) << perception.err();
  ASSERT_TRUE(cloud_writer.waitForMatched(1, 10.0) && esdf_reader.waitForMatched(1, 10.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));

  std::set<std::uint64_t> esdfs;
  auto waitForEsdf = [&](std::uint64_t n) {
    const auto end = Clock::now() + std::chrono::seconds(10);
    while (esdfs.count(n) == 0 && Clock::now() < end) {
      const std::uint64_t seen = esdf_reader.received();
      esdf_reader.takeLoaned([&](const msg::LocalEsdf& m) { esdfs.insert(m.sequence_number()); });
      if (esdfs.count(n) == 0) esdf_reader.waitForData(seen, 0.05);
    }
    return esdfs.count(n) > 0;
  };
  // WHEN a valid cloud, five broken ones and a valid one arrive
  const Eigen::Vector3d sensor(2.0, 0.0, 1.0);
  for (std::uint64_t n = 5; n <= 35; n += 5) {
    msg::PointCloud* c = cloud_writer.loan();
    ASSERT_NE(c, nullptr);
    c->sensor_position_m({sensor.x(), sensor.y(), sensor.z()});
    c->sensor_orientation_xyzw({0.0, 0.0, 0.0, 1.0});
    c->stamp(timeToMsg(0.01 * static_cast<double>(n)));
    c->sequence_number(n);
    c->reserved(0);
    c->point_count(200);
    for (std::uint32_t i = 0; i < 200; ++i) {  // a wall 3 m ahead
      c->points_m()[3 * i] = static_cast<float>(sensor.x() + 3.0);
      c->points_m()[3 * i + 1] = static_cast<float>(-1.0 + 0.01 * i);
      c->points_m()[3 * i + 2] = 1.0f;
    }
    if (n == 10) c->point_count(msg::PointCloud_Constants::CAPACITY + 1);
    if (n == 15) c->point_count(0xffffffffu);
    if (n == 20) c->stamp().nanosec(2000000000u);
    if (n == 25) c->points_m()[31] = std::numeric_limits<float>::quiet_NaN();
    if (n == 30) c->sensor_position_m()[0] = kInf;
    ASSERT_TRUE(cloud_writer.publish(c));
    // One cloud at a time: the reader keeps only the newest sample (bulk QoS), so a burst would
    // be partly overwritten before perception takes it, and the counts below would not be exact.
    EXPECT_EQ(waitForCounter(status, "clouds_received", static_cast<long long>(n / 5), 10.0),
              static_cast<long long>(n / 5))
        << "cloud " << n << " not taken\n" << perception.err();
    if (n == 5 || n == 35) {
      EXPECT_TRUE(waitForEsdf(n)) << "no LocalEsdf(" << n << ")\n" << perception.err();
    }
  }

  // THEN only the valid clouds became ESDFs, and each rejection is counted by kind
  ASSERT_TRUE(perception.running()) << perception.err();
  for (std::uint64_t n = 10; n <= 30; n += 5) EXPECT_EQ(esdfs.count(n), 0u) << n;
  EXPECT_EQ(waitForCounter(status, "clouds_received", 7), 7);
  EXPECT_EQ(statusCounter(status, "oversize"), 2);
  EXPECT_EQ(statusCounter(status, "bad_stamp"), 1);
  EXPECT_EQ(statusCounter(status, "rejected_by_mapper"), 2);
  EXPECT_EQ(statusCounter(status, "esdf_published"), 2);
  EXPECT_EQ(perception.terminate(10.0), 0) << perception.err();
}

TEST(BadInput, SimRejectsBadTrajectoriesAndFliesOnTheValidOnes) {
  // GIVEN trustfly-sim in lockstep for 1 s of sim time and this process as perception and planner
  useTestDomain();
  const TempDir tmp;
  ASSERT_FALSE(tmp.path.empty());
  const std::string status = tmp.path + "/sim.json";
  Participant participant(ParticipantOptions::named("bad_input_test"));
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<msg::VehicleState> states;
  Reader<msg::VehicleStatePubSubType> state_reader(
      participant, topics::kVehicleState,
      [&](const msg::VehicleState& s) {
        {
          std::lock_guard<std::mutex> lock(mutex);
          states.push_back(s);
        }
        cv.notify_all();
      },
      "status_reader");
  Reader<msg::PointCloudPubSubType> cloud_reader(participant, topics::kDepthCloud);
  Writer<msg::TrajectoryPubSubType> trajectory_writer(participant, topics::kTrajectory);
  Writer<msg::PlannerStatusPubSubType> status_writer(participant, topics::kPlannerStatus);
  Child sim(TRUSTFLY_SIM_BIN,
            {"--forest", "sparse", "--speed", "lockstep", "--wait-subscribers", "1",
             "--timeout-s", "1.0", "--wait-timeout-s", "2", "--status-file", status,
             "--status-period-s", "0.1"},
            tmp.path);
  ASSERT_TRUE(sim.spawned());

  // WHEN every cycle tick is answered with a trajectory, five of them malformed
  enum class Bad { kNone, kNanCoefficient, kNegativeDuration, kEnded, kNegativeStart, kInfDuration };
  auto badAt = [](std::uint64_t n) {
    switch (n) {
      case 10: return Bad::kNanCoefficient;
      case 15: return Bad::kNegativeDuration;
      case 20: return Bad::kEnded;
      case 25: return Bad::kNegativeStart;
      case 30: return Bad::kInfDuration;
      default: return Bad::kNone;
    }
  };
  std::uint64_t plan = 0, last_state = 0;
  bool all_finite = true;
  const auto give_up = Clock::now() + std::chrono::seconds(90);
  while (Clock::now() < give_up) {
    msg::VehicleState s;
    {
      std::unique_lock<std::mutex> lock(mutex);
      if (!cv.wait_for(lock, std::chrono::milliseconds(200), [&] { return !states.empty(); })) {
        lock.unlock();
        if (!sim.running()) break;
        continue;
      }
      s = states.front();
      states.pop_front();
    }
    const std::uint64_t n = s.sequence_number();
    last_state = n;
    all_finite = all_finite && std::isfinite(s.position().x()) && std::isfinite(s.position().z());
    if (n == 0) {
      ASSERT_TRUE(trajectory_writer.waitForMatched(1, 10.0));
      ASSERT_TRUE(status_writer.waitForMatched(1, 10.0));
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
    }
    cloud_reader.takeLoaned([](const msg::PointCloud&) {});
    if (n % 5 != 0) continue;
    const double t = timeFromMsg(s.stamp());
    PolynomialPiece piece;
    piece.duration_s = 1.0;
    piece.coeffs_W.col(0) = Eigen::Vector3d(s.position().x(), s.position().y(), 1.0);
    piece.coeffs_W(0, 1) = 0.3;
    msg::Trajectory traj;
    toMsg(Trajectory(t, {piece}), msg::Trajectory_Constants::KIND_OPTIMISED, plan, n, t, &traj);
    switch (badAt(n)) {
      case Bad::kNanCoefficient: traj.coefficients()[4] = kNaN; break;
      case Bad::kNegativeDuration: traj.durations_s()[0] = -1.0; break;
      case Bad::kEnded:  // started and ended before the present
        traj.start_time_s(t - 0.1);
        traj.durations_s()[0] = 0.05;
        break;
      case Bad::kNegativeStart: traj.start_time_s(-2.0); break;
      case Bad::kInfDuration: traj.durations_s()[0] = kInf; break;
      case Bad::kNone: break;
    }
    ASSERT_TRUE(trajectory_writer.write(traj));
    msg::PlannerStatus st;
    st.stamp(s.stamp());
    st.sequence_number(plan++);
    st.planned_from_sequence(n);
    st.result(msg::PlannerStatus_Constants::RESULT_OK);
    st.total_ms(1.0);
    st.trust_used(0.8);
    ASSERT_TRUE(status_writer.write(st));
  }

  // THEN the flight runs to its end (exit 0) with finite states, the five malformed
  // trajectories are rejected and counted, the valid ones before and after are applied
  EXPECT_EQ(sim.wait(20.0), 0) << sim.err();
  EXPECT_TRUE(all_finite);
  EXPECT_GE(last_state, 95u);
  EXPECT_EQ(statusCounter(status, "trajectories_rejected"), 5) << readFile(status);
  EXPECT_GE(statusCounter(status, "trajectories_applied"), 10) << readFile(status);
  EXPECT_EQ(statusCounter(status, "trajectory_wait_timeouts"), 0) << readFile(status);
  const std::string err = sim.err();
  EXPECT_NE(err.find("coefficient is not finite"), std::string::npos) << err;
  EXPECT_NE(err.find("duration"), std::string::npos) << err;
  EXPECT_NE(err.find("ended before the present"), std::string::npos) << err;
  EXPECT_NE(err.find("start time is negative"), std::string::npos) << err;
}

// ---- Config ------------------------------------------------------------------------------

struct Service {
  std::string name, binary;
  std::vector<std::string> args;  // always passed (e.g. the operator's --pilot)
  std::string config;             // repository-relative default config file (--config)
  std::string section;            // its top-level section
  std::string range_key;          // a key (path below the section) to put out of range
  std::string range_value;
};

const std::vector<Service>& services() {
  static const std::vector<Service> s = {
      {"sim", TRUSTFLY_SIM_BIN, {"--wait-subscribers", "0"}, "simulator/config/simulator.yaml",
       "simulator", "physics_rate_hz", "10.0"},
      {"perception", TRUSTFLY_PERCEPTION_BIN, {},
       "services/perception/config/perception.yaml", "perception", "esdf_period_s", "100.0"},
      {"trust", TRUSTFLY_TRUST_BIN, {}, "services/trust/config/trust.yaml", "trust",
       "window_samples", "0"},
      {"planner", TRUSTFLY_PLANNER_BIN, {}, "services/planner/config/planner.yaml", "planner",
       "max_operator_velocity_mps", "50.0"},
      {"operator", TRUSTFLY_OPERATOR_BIN, {"--pilot", "ros2"},
       "services/operator/config/operator.yaml", "operator", "max_forward_mps", "5.0"},
  };
  return s;
}

// The default config with `key:`'s value replaced (first occurrence, any depth).
std::string withValue(const std::string& text, const std::string& key, const std::string& value) {
  // [ \t]* after the colon: the value on the key's own line, never a following line's.
  const std::regex re("(\\n[ \t]*" + key + ":[ \t]*)[^\\s#]+");
  // "$01", not "$1": the value starts with a digit, and "$1" + "50.0" would read as group 15.
  return std::regex_replace(text, re, "$01" + value, std::regex_constants::format_first_only);
}

struct RunResult {
  int code;
  std::string err;
};

RunResult runService(const Service& s, std::vector<std::string> args, const std::string& dir,
               const std::vector<std::string>& env = {}) {
  std::filesystem::create_directories(dir);
  args.insert(args.begin(), s.args.begin(), s.args.end());
  Child child(s.binary, args, dir, env);
  EXPECT_TRUE(child.spawned());
  const int code = child.wait(30.0);
  return {code, child.err()};
}

TEST(BadInput, EveryServiceExitsTwoNamingTheKeyOrProfileOfABrokenConfig) {
  useTestDomain();
  const TempDir tmp;
  ASSERT_FALSE(tmp.path.empty());
  // A --root tree whose pilots.yaml lacks the first pilot's required `seed`.
  const std::string bad_root = tmp.path + "/root";
  for (const char* f : {"simulator/config/simulator.yaml", "services/perception/config/perception.yaml",
                        "services/trust/config/trust.yaml", "services/planner/config/planner.yaml",
                        "services/operator/config/operator.yaml", "services/mission/config/mission.yaml"}) {
    writeFile(bad_root + "/" + f, readFile(kRoot + "/" + f));
  }
  const std::string pilots = readFile(kRoot + "/services/operator/config/pilots.yaml");
  const std::string no_seed =
      std::regex_replace(pilots, std::regex("\\n\\s+seed:[^\\n]*"), "",
                         std::regex_constants::format_first_only);
  ASSERT_NE(no_seed, pilots);
  writeFile(bad_root + "/services/operator/config/pilots.yaml", no_seed);

  for (const Service& s : services()) {
    SCOPED_TRACE(s.name);
    const std::string dir = tmp.path + "/" + s.name;
    const std::string text = readFile(kRoot + "/" + s.config);
    ASSERT_FALSE(text.empty());

    // GIVEN an unknown key in the service's section
    const std::string unknown = dir + "/unknown.yaml";
    writeFile(unknown, std::regex_replace(text, std::regex("\\n" + s.section + ":\\n"),
                                          "\n" + s.section + ":\n  bogus_key_m: 1.0\n",
                                          std::regex_constants::format_first_only));
    RunResult r = runService(s, {"--config", unknown}, dir + "/unknown");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(s.section + ".bogus_key_m"), std::string::npos) << r.err;

    // GIVEN an out-of-range value
    const std::string range = dir + "/range.yaml";
    const std::string broken = withValue(text, s.range_key, s.range_value);
    ASSERT_NE(broken, text) << s.range_key;
    writeFile(range, broken);
    r = runService(s, {"--config", range}, dir + "/range");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(s.range_key), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("out of range"), std::string::npos) << r.err;

    // GIVEN a missing required key (the mission configs under --root)
    r = runService(s, {"--root", bad_root}, dir + "/missing");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("pilots[0].seed"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("required key is missing"), std::string::npos) << r.err;

    // GIVEN an unknown participant QoS profile
    r = runService(s, {}, dir + "/profile", {"TRUSTFLY_DDS_PARTICIPANT_PROFILE=nonexistent"});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("'nonexistent'"), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace trustfly::dds
