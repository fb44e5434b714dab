// trustfly-sim over DDS, lockstep. The real executable runs as a child process; this test plays
// perception (reads the loaned PointCloud), trust (TrustState(n) at every cycle tick) and the
// planner (answers every cycle tick with a forward Trajectory and PlannerStatus(n)).
// GIVEN a sparse forest, --speed lockstep, --wait-subscribers 1, a 2 s sim-time limit
// WHEN the fake planner answers every cycle tick, except: at tick 50 the trajectory holds a NaN,
//      at tick 100 only a malformed status (NaN trust) is sent
// THEN states arrive consecutively, a cloud with finite points precedes each cycle state, no
//      state of the next cycle arrives before the status of the previous cycle was sent, the NaN
//      trajectory and the malformed status are dropped and counted, the missing status costs one
//      wait timeout, the vehicle stays finite and flies on, and the reports are written on exit,
//      with the diagnostics of every cycle taken from TrustState(n) and PlannerStatus(n).
#include "trustfly/dds/convert.hpp"
#include "trustfly/dds/endpoint.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace trustfly::dds {
namespace {

using Clock = std::chrono::steady_clock;
using trustfly_msgs::msg::PlannerStatus;
using trustfly_msgs::msg::PointCloud;
using trustfly_msgs::msg::VehicleState;

constexpr std::uint64_t kCycle = 5;
constexpr std::uint64_t kNanTrajectoryTick = 50;
constexpr std::uint64_t kMalformedStatusTick = 100;
constexpr double kWaitTimeoutS = 1.0;  // the sim's lockstep wait, shortened for the test

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Integer value of "key=<n>" in the sim's counter line; -1 if absent.
long long counter(const std::string& text, const std::string& key) {
  const auto pos = text.find(" " + key + "=");
  if (pos == std::string::npos) return -1;
  return std::atoll(text.c_str() + pos + key.size() + 2);
}

// Number after "key": in metrics.json; NaN if absent.
double jsonNumber(const std::string& text, const std::string& key) {
  const auto pos = text.find("\"" + key + "\":");
  if (pos == std::string::npos) return std::numeric_limits<double>::quiet_NaN();
  return std::strtod(text.c_str() + pos + key.size() + 3, nullptr);
}

bool finite(const VehicleState& s) {
  return std::isfinite(s.position().x()) && std::isfinite(s.position().y()) &&
         std::isfinite(s.position().z()) && std::isfinite(s.velocity().x()) &&
         std::isfinite(s.velocity().y()) && std::isfinite(s.velocity().z()) &&
         std::isfinite(s.orientation().w());
}

struct CloudSeen {
  std::uint32_t point_count{0};
  bool finite{true};
};

class SimProcess {
 public:
  SimProcess(const std::vector<std::string>& args, const std::string& stdout_path) {
    std::vector<std::string> all = {TRUSTFLY_SIM_EXE};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    const std::string stderr_path = stdout_path + ".err";
    posix_spawn_file_actions_addopen(&actions, 2, stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    spawned_ = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) == 0;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~SimProcess() {
    if (spawned_ && !reaped_) {
      kill(pid_, SIGKILL);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
  }
  bool spawned() const { return spawned_; }
  // Exit code once the child has exited, -1 while it runs (or after a signal: -2).
  int poll() {
    if (reaped_) return code_;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) != pid_) return -1;
    reaped_ = true;
    code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -2;
    return code_;
  }
  int wait(double timeout_s) {
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (Clock::now() < deadline) {
      const int c = poll();
      if (c != -1) return c;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }

 private:
  pid_t pid_{0};
  bool spawned_{false};
  bool reaped_{false};
  int code_{-1};
};

TEST(SimNodeLockstep, FliesWithFakePlannerAndRecords) {
  char dir_template[] = "/tmp/trustfly_sim_dds_XXXXXX";
  ASSERT_NE(mkdtemp(dir_template), nullptr);
  const std::string dir = dir_template;
  const std::string out_dir = dir + "/out";

  Participant participant(ParticipantOptions::named("sim_dds_test"));

  // States: the listener only queues them and checks the lockstep order on arrival.
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<VehicleState> states;
  std::atomic<long long> last_status_sent{-1};
  std::atomic<int> order_violations{0};
  std::atomic<long long> first_violation{-1};
  // A deeper history than state_stream's 4 (compatible QoS), so no state is lost while the test
  // thread is busy.
  Reader<trustfly_msgs::msg::VehicleStatePubSubType> state_reader(
      participant, topics::kVehicleState,
      [&](const VehicleState& s) {
        const auto seq = static_cast<long long>(s.sequence_number());
        if (seq > 0) {
          const long long needed = ((seq - 1) / static_cast<long long>(kCycle)) *
                                   static_cast<long long>(kCycle);
          if (last_status_sent.load() < needed && order_violations.fetch_add(1) == 0) {
            first_violation.store(seq);
          }
        }
        {
          std::lock_guard<std::mutex> lock(mutex);
          states.push_back(s);
        }
        cv.notify_all();
      },
      "status_reader");
  Reader<trustfly_msgs::msg::PointCloudPubSubType> cloud_reader(participant, topics::kDepthCloud);
  Reader<trustfly_msgs::msg::ForestWorldPubSubType> world_reader(participant, topics::kWorld);
  Writer<trustfly_msgs::msg::TrajectoryPubSubType> trajectory_writer(participant,
                                                                     topics::kTrajectory);
  Writer<trustfly_msgs::msg::PlannerStatusPubSubType> status_writer(participant,
                                                                    topics::kPlannerStatus);
  Writer<trustfly_msgs::msg::TrustStatePubSubType> trust_writer(participant, topics::kTrustState);

  SimProcess sim({"--forest", "sparse", "--seed", "3", "--speed", "lockstep", "--wait-subscribers",
                  "1", "--timeout-s", "2.0", "--wait-timeout-s", std::to_string(kWaitTimeoutS),
                  "--method", "trust-aware", "--pilot", "2", "--out", out_dir},
                 dir + "/stdout.txt");
  ASSERT_TRUE(sim.spawned());

  std::map<std::uint64_t, CloudSeen> clouds;
  auto takeClouds = [&] {
    cloud_reader.takeLoaned([&](const PointCloud& c) {
      CloudSeen seen;
      seen.point_count = c.point_count();
      for (std::uint32_t i = 0; i < std::min<std::uint32_t>(c.point_count(), 32768u) * 3; ++i) {
        seen.finite = seen.finite && std::isfinite(c.points_m()[i]);
      }
      clouds[c.sequence_number()] = seen;
    });
  };

  std::vector<VehicleState> received;
  std::uint64_t plan_seq = 0;
  Clock::time_point malformed_sent{};
  double malformed_to_next_state_s = -1.0;
  const auto give_up = Clock::now() + std::chrono::seconds(60);
  while (Clock::now() < give_up) {
    VehicleState s;
    {
      std::unique_lock<std::mutex> lock(mutex);
      if (!cv.wait_for(lock, std::chrono::milliseconds(200), [&] { return !states.empty(); })) {
        lock.unlock();
        if (sim.poll() != -1) break;  // exited and drained
        continue;
      }
      s = states.front();
      states.pop_front();
    }
    received.push_back(s);
    const std::uint64_t n = s.sequence_number();
    if (n == 0) {
      // Matching is seen from each side on its own: the sim knows our writers, but a status
      // written before our writer knows the sim's reader would be lost (volatile).
      EXPECT_TRUE(trajectory_writer.waitForMatched(1, 10.0));
      EXPECT_TRUE(status_writer.waitForMatched(1, 10.0));
      EXPECT_TRUE(trust_writer.waitForMatched(1, 10.0));
    }
    if (n == kMalformedStatusTick + 1) {
      malformed_to_next_state_s =
          std::chrono::duration<double>(Clock::now() - malformed_sent).count();
    }
    if (n % kCycle != 0) continue;

    // Perception's part: the cloud of tick n was published before state n.
    const auto cloud_deadline = Clock::now() + std::chrono::seconds(3);
    takeClouds();
    while (clouds.count(n) == 0 && Clock::now() < cloud_deadline) {
      cloud_reader.waitForData(cloud_reader.received(), 0.05);
      takeClouds();
    }

    // Trust's part: no sample before tick 5, update 1 from tick 100 on (docs/loop.md step 3).
    trustfly_msgs::msg::TrustState trust;
    trust.stamp(s.stamp());
    trust.sequence_number(n);
    trust.k(n >= 100 ? 1 : 0);
    trust.trust(0.7);
    trust.safety(0.8);
    trust.visibility(0.6);
    trust.performance(0.9);
    trust.capability(0.95);
    if (n > 0 && n < 100) {
      trust.safety_since_update().push_back(0.8);
      trust.visibility_since_update().push_back(0.6);
    }
    trust_writer.write(trust);

    // The planner's part: trajectory first, then the status (docs/loop.md step 5).
    const double t = timeFromMsg(s.stamp());
    PolynomialPiece piece;
    piece.duration_s = 1.0;
    piece.coeffs_W.col(0) = Eigen::Vector3d(s.position().x(), s.position().y(), 1.0);
    piece.coeffs_W(0, 1) = 0.5;  // forward at 0.5 m/s, level at 1 m
    trustfly_msgs::msg::Trajectory traj;
    toMsg(Trajectory(t, {piece}), trustfly_msgs::msg::Trajectory_Constants::KIND_OPTIMISED,
          plan_seq, n, t, &traj);
    if (n == kNanTrajectoryTick) {
      traj.coefficients()[1] = std::numeric_limits<double>::quiet_NaN();
    }
    PlannerStatus status;
    status.stamp(s.stamp());
    status.sequence_number(plan_seq++);
    status.planned_from_sequence(n);
    status.result(trustfly_msgs::msg::PlannerStatus_Constants::RESULT_OK);
    status.total_ms(1.5);
    status.trust_used(0.7);
    status.lambda_t(1.0);
    status.lambda_o(n % 10 == 5 ? 3.0 : 2.0);
    status.command_forward_velocity_mps(0.5);
    status.input_count(static_cast<std::uint32_t>(n / kCycle));
    status.cost_frechet_human(0.3);
    status.safety_distance_m(0.75);
    status.trust_spread(n % 10 == 5 ? 0.2 : std::numeric_limits<double>::quiet_NaN());
    status.trust_decided(n % 10 == 0);
    status.selected(true);
    status.optimizer_samples(40);
    status.obstacle_active_samples(10);
    if (n == kMalformedStatusTick) {
      status.trust_used(std::numeric_limits<double>::quiet_NaN());
    } else {
      trajectory_writer.write(traj);
    }
    if (n == 25) {
      std::this_thread::sleep_for(std::chrono::milliseconds(150));  // a slow planner cycle
    }
    last_status_sent.store(static_cast<long long>(n));  // before write: see the order check
    if (n == kMalformedStatusTick) malformed_sent = Clock::now();
    status_writer.write(status);
  }
  const int code = sim.wait(30.0);
  takeClouds();
  const std::string out = readFile(dir + "/stdout.txt");
  SCOPED_TRACE("trustfly-sim stdout:\n" + out + "\nstderr:\n" + readFile(dir + "/stdout.txt.err"));
  EXPECT_EQ(code, 0);
  EXPECT_NE(out.find("trustfly-sim: ready"), std::string::npos);

  // Ticks: 0, 1, 2, ... consecutive up to the 2 s limit (tick 199 or 200).
  ASSERT_GE(received.size(), 199u);
  for (size_t i = 0; i < received.size(); ++i) {
    ASSERT_EQ(received[i].sequence_number(), i) << "state ticks must be consecutive";
    EXPECT_TRUE(finite(received[i])) << "tick " << i;
    EXPECT_NEAR(timeFromMsg(received[i].stamp()), 0.01 * static_cast<double>(i), 1e-6);
  }
  // Clouds exactly at the cycle ticks, with finite points.
  for (const auto& [seq, c] : clouds) {
    EXPECT_EQ(seq % kCycle, 0u) << "cloud " << seq << " is not at a cycle tick";
    EXPECT_GT(c.point_count, 0u) << "cloud " << seq;
    EXPECT_TRUE(c.finite) << "cloud " << seq;
  }
  for (std::uint64_t n = 0; n < received.size(); n += kCycle) {
    EXPECT_EQ(clouds.count(n), 1u) << "no cloud for cycle tick " << n;
  }
  // Lockstep: no state after cycle tick c before status(c) was sent.
  EXPECT_EQ(order_violations.load(), 0) << "first early state: " << first_violation.load();
  // The malformed status was dropped: the sim waited its full timeout for status(100).
  EXPECT_GE(malformed_to_next_state_s, 0.9 * kWaitTimeoutS);
  EXPECT_EQ(counter(out, "statuses_malformed"), 1);
  EXPECT_EQ(counter(out, "status_wait_timeouts"), 1);
  EXPECT_EQ(counter(out, "trajectories_rejected"), 1);
  EXPECT_EQ(counter(out, "trajectory_wait_timeouts"), 0);
  EXPECT_EQ(counter(out, "trajectories_applied"),
            static_cast<long long>((received.size() + kCycle - 1) / kCycle) - 2);
  // The vehicle flew on after the NaN plan: forward, level, finite.
  const VehicleState& last = received.back();
  EXPECT_GT(last.position().x(), received.front().position().x() + 0.2);
  EXPECT_NEAR(last.position().z(), 1.0, 0.3);
  EXPECT_EQ(last.collision_count(), 0u);

  // The latched world.
  EXPECT_TRUE(world_reader.waitForData(0, 5.0));
  const auto world = world_reader.latest();
  ASSERT_TRUE(world.has_value());
  EXPECT_EQ(world->trees().size(), 50u);
  EXPECT_EQ(world->seed(), 3u);

  // Reports, recorded from the statuses (trust 0.7 throughout, last input count 39).
  const std::string metrics = readFile(out_dir + "/metrics.json");
  ASSERT_FALSE(metrics.empty()) << "metrics.json not written";
  EXPECT_NE(metrics.find("\"forest\": \"sparse\""), std::string::npos);
  EXPECT_NE(metrics.find("\"pilot\": 2"), std::string::npos);
  EXPECT_NEAR(jsonNumber(metrics, "avg_trust"), 0.7, 1e-9);
  EXPECT_EQ(jsonNumber(metrics, "num_inputs"), 39.0);
  EXPECT_EQ(jsonNumber(metrics, "planner_cycles"), 39.0);  // 40 cycles, one status dropped
  EXPECT_NEAR(jsonNumber(metrics, "duration_s"), 0.01 * static_cast<double>(received.size()), 0.02);
  const std::string timeline = readFile(out_dir + "/timeline.csv");
  EXPECT_EQ(static_cast<size_t>(std::count(timeline.begin(), timeline.end(), '\n')), 1u + 40u);
  EXPECT_FALSE(readFile(out_dir + "/forest.csv").empty());

  // Diagnostics: S, F from tick 5 on (the first sample), P, C from update 1 (tick 100); the
  // planner's from the 39 recorded statuses (tick 100 had none): lambda_o 3 at the 20 ticks
  // n % 10 == 5 (so it spans a range of Lambda_o), the trust term decided at 19 of them.
  EXPECT_NEAR(jsonNumber(metrics, "avg_safety"), 0.8, 1e-12);
  EXPECT_NEAR(jsonNumber(metrics, "avg_visibility"), 0.6, 1e-12);
  EXPECT_NEAR(jsonNumber(metrics, "avg_performance"), 0.9, 1e-12);
  EXPECT_NEAR(jsonNumber(metrics, "avg_capability"), 0.95, 1e-12);
  EXPECT_NEAR(jsonNumber(metrics, "avg_lambda_t"), 1.0, 1e-12);
  EXPECT_NEAR(jsonNumber(metrics, "avg_lambda_o"), (39.0 * 2.0 + 20.0) / 39.0, 1e-8);
  EXPECT_GT(jsonNumber(metrics, "lambda_o_coverage"), 0.0);  // Lambda_o of the trust-aware config
  EXPECT_NEAR(jsonNumber(metrics, "avg_safety_distance_m"), 0.75, 1e-12);
  EXPECT_NEAR(jsonNumber(metrics, "avg_trust_spread"), 0.2, 1e-12);
  EXPECT_NEAR(jsonNumber(metrics, "trust_decided_share"), 19.0 / 39.0, 1e-8);
  EXPECT_NEAR(jsonNumber(metrics, "obstacle_active_share"), 0.25, 1e-12);
  EXPECT_NEAR(jsonNumber(metrics, "avg_intent_distance_m"), 0.3, 1e-12);
  // Timeline columns: row 1 (tick 0) before the first sample, row 21 (tick 100) without a status.
  std::istringstream lines(timeline);
  std::string header_line, line;
  std::getline(lines, header_line);
  std::vector<std::string> header;
  {
    std::istringstream cells(header_line);
    for (std::string c; std::getline(cells, c, ',');) header.push_back(c);
  }
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(lines, line)) {
    std::istringstream cells(line);
    std::map<std::string, std::string> row;
    std::size_t i = 0;
    for (std::string c; std::getline(cells, c, ',') && i < header.size(); ++i) row[header[i]] = c;
    rows.push_back(row);
  }
  ASSERT_EQ(rows.size(), 40u);
  EXPECT_EQ(rows[0]["safety"], "nan");
  EXPECT_EQ(rows[0]["performance"], "nan");
  EXPECT_EQ(rows[0]["safety_distance_m"], "0.75");
  EXPECT_EQ(rows[0]["trust_decided"], "1");
  EXPECT_EQ(rows[0]["trust_spread"], "nan");
  EXPECT_EQ(rows[1]["safety"], "0.8");
  EXPECT_EQ(rows[1]["trust_spread"], "0.2");
  EXPECT_EQ(rows[1]["obstacle_active_share"], "0.25");
  EXPECT_EQ(rows[1]["intent_distance_m"], "0.3");
  EXPECT_EQ(rows[19]["performance"], "nan");
  EXPECT_EQ(rows[20]["performance"], "0.9");
  EXPECT_EQ(rows[20]["safety_distance_m"], "nan");  // no status of tick 100: not planned
  EXPECT_EQ(rows[20]["trust_decided"], "0");
  EXPECT_EQ(rows[20]["intent_distance_m"], "nan");
  EXPECT_EQ(rows[21]["capability"], "0.95");
  EXPECT_EQ(counter(out, "trust_states"), 40);
  EXPECT_EQ(counter(out, "trust_wait_timeouts"), 0);
}

// GIVEN --speed 5 (5x real time) and a planner that answers late (after each cycle state)
// WHEN the flight runs
// THEN the sim never waits: 2 s of sim time take about 0.4 s of wall time, the trajectories
//      that arrived are applied at later ticks, and every status counts as one planner cycle.
TEST(SimNodeRealtime, PacesOnTheWallClockAndAppliesWhatArrived) {
  char dir_template[] = "/tmp/trustfly_sim_dds_XXXXXX";
  ASSERT_NE(mkdtemp(dir_template), nullptr);
  const std::string dir = dir_template;
  Participant participant(ParticipantOptions::named("sim_dds_test_rt"));
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<VehicleState> states;
  Reader<trustfly_msgs::msg::VehicleStatePubSubType> state_reader(
      participant, topics::kVehicleState,
      [&](const VehicleState& s) {
        {
          std::lock_guard<std::mutex> lock(mutex);
          states.push_back(s);
        }
        cv.notify_all();
      },
      "status_reader");
  Reader<trustfly_msgs::msg::PointCloudPubSubType> cloud_reader(participant, topics::kDepthCloud);
  Writer<trustfly_msgs::msg::TrajectoryPubSubType> trajectory_writer(participant,
                                                                     topics::kTrajectory);
  Writer<trustfly_msgs::msg::PlannerStatusPubSubType> status_writer(participant,
                                                                    topics::kPlannerStatus);
  SimProcess sim({"--forest", "sparse", "--speed", "5", "--wait-subscribers", "1", "--timeout-s",
                  "2.0", "--out", dir + "/out"},
                 dir + "/stdout.txt");
  ASSERT_TRUE(sim.spawned());
  Clock::time_point first{}, last{};
  std::uint64_t statuses_sent = 0, last_seq = 0;
  bool any = false;
  const auto give_up = Clock::now() + std::chrono::seconds(30);
  while (Clock::now() < give_up) {
    VehicleState s;
    {
      std::unique_lock<std::mutex> lock(mutex);
      if (!cv.wait_for(lock, std::chrono::milliseconds(200), [&] { return !states.empty(); })) {
        lock.unlock();
        if (sim.poll() != -1) break;
        continue;
      }
      s = states.front();
      states.pop_front();
    }
    last = Clock::now();
    if (!any) {
      first = last;
      EXPECT_TRUE(trajectory_writer.waitForMatched(1, 10.0));
      EXPECT_TRUE(status_writer.waitForMatched(1, 10.0));
    }
    any = true;
    last_seq = s.sequence_number();
    EXPECT_TRUE(finite(s));
    cloud_reader.takeLoaned([](const PointCloud&) {});
    if (s.sequence_number() % kCycle != 0) continue;
    const double t = timeFromMsg(s.stamp());
    PolynomialPiece piece;
    piece.duration_s = 1.0;
    piece.coeffs_W.col(0) = Eigen::Vector3d(s.position().x(), s.position().y(), 1.0);
    piece.coeffs_W(0, 1) = 0.5;
    trustfly_msgs::msg::Trajectory traj;
    toMsg(Trajectory(t, {piece}), trustfly_msgs::msg::Trajectory_Constants::KIND_OPTIMISED,
          statuses_sent, s.sequence_number(), t, &traj);
    trajectory_writer.write(traj);
    PlannerStatus status;
    status.stamp(s.stamp());
    status.sequence_number(statuses_sent++);
    status.planned_from_sequence(s.sequence_number());
    status.result(trustfly_msgs::msg::PlannerStatus_Constants::RESULT_OK);
    status.total_ms(2.0);
    status.trust_used(0.6);
    status_writer.write(status);
  }
  const int code = sim.wait(30.0);
  const std::string out = readFile(dir + "/stdout.txt");
  SCOPED_TRACE("trustfly-sim stdout:\n" + out + "\nstderr:\n" + readFile(dir + "/stdout.txt.err"));
  EXPECT_EQ(code, 0);
  ASSERT_TRUE(any);
  EXPECT_GE(last_seq, 195u);
  const double wall_s = std::chrono::duration<double>(last - first).count();
  EXPECT_GT(wall_s, 0.3) << "5x real time: 2 s of sim time is 0.4 s of wall time";
  EXPECT_LT(wall_s, 1.5);
  EXPECT_EQ(counter(out, "status_wait_timeouts"), 0);
  EXPECT_GE(counter(out, "trajectories_applied"), 30);
  EXPECT_EQ(counter(out, "trajectories_rejected"), 0);
  const std::string metrics = readFile(dir + "/out/metrics.json");
  ASSERT_FALSE(metrics.empty());
  EXPECT_GE(jsonNumber(metrics, "planner_cycles"), 30.0);
  EXPECT_NEAR(jsonNumber(metrics, "avg_trust"), 0.6, 1e-9);
}

// GIVEN a simulator config with an unknown key / a bad flag
// THEN trustfly-sim exits 2 with a message naming the key (before any DDS traffic).
TEST(SimNodeStartup, ConfigErrorNamesTheKeyAndExitsTwo) {
  char dir_template[] = "/tmp/trustfly_sim_dds_XXXXXX";
  ASSERT_NE(mkdtemp(dir_template), nullptr);
  const std::string dir = dir_template;
  std::string yaml = readFile(std::string(TRUSTFLY_SOURCE_ROOT) + "/simulator/config/simulator.yaml");
  ASSERT_FALSE(yaml.empty());
  yaml += "  bogus_rate_hz: 3.0\n";
  std::ofstream(dir + "/bad.yaml") << yaml;
  {
    SimProcess sim({"--config", dir + "/bad.yaml"}, dir + "/stdout.txt");
    ASSERT_TRUE(sim.spawned());
    EXPECT_EQ(sim.wait(30.0), 2);
    EXPECT_NE(readFile(dir + "/stdout.txt.err").find("bogus_rate_hz"), std::string::npos)
        << readFile(dir + "/stdout.txt.err");
  }
  {
    SimProcess sim({"--speed", "-3"}, dir + "/stdout2.txt");
    ASSERT_TRUE(sim.spawned());
    EXPECT_EQ(sim.wait(30.0), 2);
  }
}

}  // namespace
}  // namespace trustfly::dds
