// trustfly-planner as a child process in lockstep mode; this test plays the simulator, perception,
// trust and operator services over DDS (docs/loop.md) and checks what the planner publishes.
#include "trustfly/dds/convert.hpp"
#include "trustfly/dds/endpoint.hpp"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace trustfly::dds {
namespace {

using trustfly_msgs::msg::LocalEsdf;
using trustfly_msgs::msg::OperatorInput;
using trustfly_msgs::msg::PlannerStatus;
namespace PlannerStatus_Constants = trustfly_msgs::msg::PlannerStatus_Constants;
using trustfly_msgs::msg::TrustState;
using trustfly_msgs::msg::VehicleState;

const Eigen::Vector3d kVehicle_W(0.0, 0.0, 1.5);

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool waitFor(const std::function<bool()>& done, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return done();
}

// The planner process: started with --lockstep, stdout captured in a file.
class PlannerProcess {
 public:
  // lockstep with the given per-input wait, or realtime when wait_timeout_s <= 0.
  explicit PlannerProcess(double wait_timeout_s) {
    stdout_path_ = ::testing::TempDir() + "planner_dds_stdout_" + std::to_string(getpid()) + ".txt";
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, stdout_path_.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<std::string> args = {TRUSTFLY_PLANNER_EXE};
    if (wait_timeout_s > 0.0) {
      args.insert(args.end(), {"--lockstep", "--wait-timeout-s", std::to_string(wait_timeout_s)});
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    spawned_ = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) == 0;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~PlannerProcess() {
    if (spawned_ && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    std::remove(stdout_path_.c_str());
  }
  bool spawned() const { return spawned_; }
  std::string output() const { return readFile(stdout_path_); }
  // SIGINT and wait; the exit code, or -1 if it did not exit normally within the timeout.
  int interrupt(double timeout_s) {
    kill(pid_, SIGINT);
    int status = 0;
    const bool exited = waitFor([&] { return waitpid(pid_, &status, WNOHANG) == pid_; }, timeout_s);
    if (!exited) return -1;
    reaped_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  std::string stdout_path_;
  pid_t pid_{0};
  bool spawned_{false};
  bool reaped_{false};
};

// What the planner published, collected on the DDS threads.
struct Collected {
  std::mutex mutex;
  std::map<std::uint64_t, PlannerStatus> statuses;                      // by planned_from
  std::map<std::uint64_t, trustfly_msgs::msg::Trajectory> trajectories;  // by planned_from
  int paths{0};
};

class PlannerDds : public ::testing::Test {
 protected:
  PlannerDds()
      : participant_(ParticipantOptions::named("planner_dds_test")),
        state_(participant_, topics::kVehicleState),
        input_(participant_, topics::kOperatorInput),
        trust_(participant_, topics::kTrustState),
        esdf_(participant_, topics::kLocalEsdf),
        status_(participant_, topics::kPlannerStatus,
                [this](const PlannerStatus& m) {
                  std::lock_guard<std::mutex> lock(got_.mutex);
                  got_.statuses[m.planned_from_sequence()] = m;
                }),
        trajectory_(participant_, topics::kTrajectory,
                    [this](const trustfly_msgs::msg::Trajectory& m) {
                      std::lock_guard<std::mutex> lock(got_.mutex);
                      got_.trajectories[m.planned_from_sequence()] = m;
                    }),
        path_(participant_, topics::kPlannedPath, [this](const nav_msgs::msg::Path&) {
          std::lock_guard<std::mutex> lock(got_.mutex);
          ++got_.paths;
        }) {}

  // Our writers see the planner's readers (and our readers its writers). Its readers may match
  // our writers a little later, and a volatile reader misses what was sent before: settle first.
  bool matched(double timeout_s) {
    const bool ok = state_.waitForMatched(1, timeout_s) && input_.waitForMatched(1, timeout_s) &&
                    trust_.waitForMatched(1, timeout_s) && esdf_.waitForMatched(1, timeout_s) &&
                    status_.waitForMatched(1, timeout_s) &&
                    trajectory_.waitForMatched(1, timeout_s) && path_.waitForMatched(1, timeout_s);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    return ok;
  }
  // A writer may match the planner's reader before that reader matches the writer; a zero-copy
  // sample sent in between is lost (volatile, data sharing). The first ESDF is therefore repeated
  // until the planner's status for tick n shows it planned (duplicates are dropped and counted).
  std::optional<PlannerStatus> repeatEsdfUntilStatus(std::uint64_t n, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    std::optional<PlannerStatus> s;
    while (!s && std::chrono::steady_clock::now() < end) {
      sendEsdf(n);
      s = status(n, 0.1);
    }
    return s;
  }

  void sendState(std::uint64_t n) {
    VehicleStateSample s;
    s.time_s = 0.01 * static_cast<double>(n);
    s.sequence = n;
    s.position_W = kVehicle_W;
    VehicleState m;
    toMsg(s, &m);
    ASSERT_TRUE(state_.write(m));
  }
  void sendInput(std::uint64_t n, double forward_mps, std::uint32_t input_count) {
    OperatorInput m;
    m.stamp(timeToMsg(0.01 * static_cast<double>(n)));
    m.sequence_number(n);
    m.forward_velocity_mps(forward_mps);
    m.yaw_rate_radps(0.0);
    m.vertical_velocity_mps(0.0);
    m.input_count(input_count);
    ASSERT_TRUE(input_.write(m));
  }
  void sendTrust(std::uint64_t n) {
    TrustState m;
    m.stamp(timeToMsg(0.01 * static_cast<double>(n)));
    m.sequence_number(n);
    m.k(0);
    m.trust(0.5);
    m.safety(1.0);
    m.visibility(1.0);
    m.capability(0.85);
    m.safety_since_update({1.0, 1.0});
    m.visibility_since_update({1.0, 1.0});
    ASSERT_TRUE(trust_.write(m));
  }
  // A free window around the vehicle: every voxel 5 m from any obstacle.
  void sendEsdf(std::uint64_t n, std::uint32_t size_x = 128) { sendEsdfStamped(n, n, size_x); }
  void sendEsdfStamped(std::uint64_t n, std::uint64_t stamp_tick, std::uint32_t size_x = 128) {
    LocalEsdf* m = esdf_.loan();
    ASSERT_NE(m, nullptr);
    m->origin_x_m(kVehicle_W.x() - 6.35);
    m->origin_y_m(kVehicle_W.y() - 6.35);
    m->origin_z_m(0.0);
    m->resolution_m(0.1);
    m->stamp(timeToMsg(0.01 * static_cast<double>(stamp_tick)));
    m->sequence_number(n);
    m->size_x(size_x);
    m->size_y(128);
    m->size_z(32);
    m->flags(0);
    std::fill(m->distance_m().begin(), m->distance_m().end(), 5.0f);
    ASSERT_TRUE(esdf_.publish(m));
  }

  std::optional<PlannerStatus> status(std::uint64_t n, double timeout_s) {
    std::optional<PlannerStatus> out;
    waitFor([&] {
      std::lock_guard<std::mutex> lock(got_.mutex);
      auto it = got_.statuses.find(n);
      if (it == got_.statuses.end()) return false;
      out = it->second;
      return true;
    }, timeout_s);
    return out;
  }
  std::optional<trustfly_msgs::msg::Trajectory> trajectory(std::uint64_t n, double timeout_s) {
    std::optional<trustfly_msgs::msg::Trajectory> out;
    waitFor([&] {
      std::lock_guard<std::mutex> lock(got_.mutex);
      auto it = got_.trajectories.find(n);
      if (it == got_.trajectories.end()) return false;
      out = it->second;
      return true;
    }, timeout_s);
    return out;
  }

  Collected got_;
  Participant participant_;
  Writer<trustfly_msgs::msg::VehicleStatePubSubType> state_;
  Writer<trustfly_msgs::msg::OperatorInputPubSubType> input_;
  Writer<trustfly_msgs::msg::TrustStatePubSubType> trust_;
  Writer<trustfly_msgs::msg::LocalEsdfPubSubType> esdf_;
  Reader<trustfly_msgs::msg::PlannerStatusPubSubType> status_;
  Reader<trustfly_msgs::msg::TrajectoryPubSubType> trajectory_;
  Reader<nav_msgs::msg::PathPubSubType> path_;
};

TEST_F(PlannerDds, LockstepPlansRefusesStaleEsdfAndCountsMalformedInputs) {
  // GIVEN trustfly-planner --lockstep (1 s per-input wait) matched with this test's endpoints
  PlannerProcess planner(1.0);
  ASSERT_TRUE(planner.spawned());
  ASSERT_TRUE(matched(20.0)) << "planner endpoints did not match; stdout:\n" << planner.output();
  ASSERT_TRUE(waitFor([&] { return planner.output().find("trustfly-planner: ready") != std::string::npos; }, 5.0));

  // WHEN tick 0 arrives complete with a forward command in a free ESDF window
  sendTrust(0);
  sendInput(0, 1.0, 1);
  sendState(0);
  // THEN PlannerStatus(0) and Trajectory(planned_from 0) arrive; the trajectory is finite, starts
  // at the vehicle and flies +x
  const auto s0 = repeatEsdfUntilStatus(0, 10.0);
  ASSERT_TRUE(s0) << planner.output();
  std::printf("tick 0: result %u '%s', %u nodes, %u candidates, %.1f ms\n",
              static_cast<unsigned>(s0->result()), s0->message().c_str(), s0->tree_size(),
              s0->candidates(), s0->total_ms());
  EXPECT_LE(s0->result(), PlannerStatus_Constants::RESULT_FALLBACK_BRAKE) << s0->message().to_string();
  EXPECT_EQ(s0->planned_from_sequence(), 0u);
  EXPECT_DOUBLE_EQ(s0->command_forward_velocity_mps(), 1.0);
  EXPECT_EQ(s0->input_count(), 1u);
  EXPECT_DOUBLE_EQ(s0->trust_used(), 0.5);
  EXPECT_GT(s0->tree_size(), 1u);
  EXPECT_GT(s0->candidates(), 0u);
  EXPECT_GT(s0->total_ms(), 0.0);
  EXPECT_GT(s0->lambda_t(), 0.0);
  EXPECT_GT(s0->lambda_o(), 0.0);
  EXPECT_EQ(s0->stale_esdf_count(), 0u);
  // The diagnostics of the core's status: Xi_thr, the selection, the optimiser's samples.
  EXPECT_GT(s0->safety_distance_m(), 0.0);
  EXPECT_TRUE(s0->selected());
  EXPECT_TRUE(std::isfinite(s0->cost_frechet_human()));
  EXPECT_TRUE(std::isnan(s0->trust_spread()) || s0->trust_spread() >= 0.0) << s0->trust_spread();
  EXPECT_LE(s0->obstacle_active_samples(), s0->optimizer_samples());
  if (s0->result() == PlannerStatus_Constants::RESULT_OK) {
    EXPECT_GT(s0->optimizer_samples(), 0u);
  }
  std::string status_why;
  EXPECT_TRUE(validatePlannerStatus(*s0, &status_why)) << status_why;
  const auto t0 = trajectory(0, 2.0);
  ASSERT_TRUE(t0);
  EXPECT_EQ(t0->planned_from_sequence(), 0u);
  Trajectory traj;
  std::string why;
  ASSERT_TRUE(fromMsg(*t0, &traj, &why)) << why;  // finite, consistent sizes
  const auto start = traj.evaluate(traj.startTime(), 0);
  ASSERT_TRUE(start);
  EXPECT_LT((*start - kVehicle_W).norm(), 0.01);
  const auto end = traj.evaluate(traj.endTime(), 0);
  ASSERT_TRUE(end);
  EXPECT_GT(end->x() - kVehicle_W.x(), 0.3);
  EXPECT_LT(std::abs(end->y() - kVehicle_W.y()), 0.5 * (end->x() - kVehicle_W.x()));
  for (double t = traj.startTime(); t <= traj.endTime(); t += 0.05) {
    ASSERT_TRUE(traj.evaluate(t, 0)->allFinite());
  }
  EXPECT_TRUE(waitFor([&] { std::lock_guard<std::mutex> l(got_.mutex); return got_.paths >= 1; }, 2.0));

  // WHEN tick 5 carries a NaN operator command
  sendEsdf(5);
  sendTrust(5);
  sendInput(5, std::nan(""), 2);
  sendState(5);
  // THEN it is rejected: the cycle plans with the previous command (echoed) and does not crash
  const auto s5 = status(5, 10.0);
  ASSERT_TRUE(s5) << planner.output();
  EXPECT_NE(s5->result(), PlannerStatus_Constants::RESULT_STALE_ESDF);
  EXPECT_DOUBLE_EQ(s5->command_forward_velocity_mps(), 1.0);
  EXPECT_EQ(s5->input_count(), 1u);

  // WHEN tick 10 has no ESDF at all
  sendTrust(10);
  sendInput(10, 1.0, 3);
  sendState(10);
  // THEN after the wait the stage refuses: RESULT_STALE_ESDF, and no trajectory for tick 10
  const auto s10 = status(10, 10.0);
  ASSERT_TRUE(s10) << planner.output();
  EXPECT_EQ(s10->result(), PlannerStatus_Constants::RESULT_STALE_ESDF);
  EXPECT_EQ(s10->stale_esdf_count(), 1u);
  EXPECT_FALSE(s10->message().to_string().empty());
  EXPECT_EQ(s10->input_count(), 3u);
  EXPECT_FALSE(s10->selected());
  EXPECT_FALSE(s10->trust_decided());
  EXPECT_EQ(s10->optimizer_samples(), 0u);
  EXPECT_TRUE(std::isnan(s10->trust_spread()));
  EXPECT_TRUE(validatePlannerStatus(*s10, &status_why)) << status_why;  // NaN spread is valid

  // WHEN tick 15's ESDF is malformed (size_x = 1)
  sendEsdf(15, 1);
  sendTrust(15);
  sendInput(15, 1.0, 4);
  sendState(15);
  // THEN it is dropped and counted; the cycle is refused as stale
  const auto s15 = status(15, 10.0);
  ASSERT_TRUE(s15) << planner.output();
  EXPECT_EQ(s15->result(), PlannerStatus_Constants::RESULT_STALE_ESDF);
  EXPECT_EQ(s15->stale_esdf_count(), 2u);
  EXPECT_FALSE(trajectory(10, 0.3)) << "no trajectory may be published for a stale cycle";
  EXPECT_FALSE(trajectory(15, 0.0));

  // AND a clean stop prints the counters
  EXPECT_EQ(planner.interrupt(10.0), 0);
  const std::string out = planner.output();
  EXPECT_NE(out.find("cycles=4 "), std::string::npos) << out;
  EXPECT_NE(out.find("trajectories=2 "), std::string::npos) << out;
  EXPECT_NE(out.find("stale_esdf=2 "), std::string::npos) << out;
  EXPECT_NE(out.find("operator_rejected=1 "), std::string::npos) << out;
  EXPECT_NE(out.find("esdf_malformed=1 "), std::string::npos) << out;
  EXPECT_NE(out.find("esdf_missing=2 "), std::string::npos) << out;
}

// A restarted sim resends the cycle tick it had not committed (docs/loop.md "Restarts in
// lockstep"): the planner answers it with what it sent, without planning it again.
TEST_F(PlannerDds, LockstepRepeatOfTheLastTickIsAnsweredWithoutPlanningAgain) {
  PlannerProcess planner(1.0);
  ASSERT_TRUE(planner.spawned());
  ASSERT_TRUE(matched(20.0)) << "planner endpoints did not match; stdout:\n" << planner.output();
  sendTrust(0);
  sendInput(0, 1.0, 1);
  sendState(0);
  ASSERT_TRUE(repeatEsdfUntilStatus(0, 10.0)) << planner.output();
  sendEsdf(5);
  sendTrust(5);
  sendInput(5, 1.0, 2);
  sendState(5);
  const auto s5 = status(5, 10.0);
  ASSERT_TRUE(s5) << planner.output();
  const auto t5 = trajectory(5, 2.0);
  ASSERT_TRUE(t5) << "tick 5 planned a trajectory (" << s5->message().to_string() << ")";
  {
    std::lock_guard<std::mutex> lock(got_.mutex);
    got_.statuses.erase(5);
    got_.trajectories.erase(5);
  }

  // WHEN VehicleState(5) arrives again, unchanged (no new inputs before it)
  sendState(5);
  // THEN PlannerStatus(5) and Trajectory(5) come again, exactly as the first time (the same
  // cycle number and even the same cycle time: nothing was planned)
  const auto again = status(5, 5.0);
  ASSERT_TRUE(again) << planner.output();
  EXPECT_TRUE(*again == *s5);
  EXPECT_EQ(again->sequence_number(), s5->sequence_number());
  EXPECT_EQ(again->total_ms(), s5->total_ms());
  const auto t_again = trajectory(5, 2.0);
  ASSERT_TRUE(t_again);
  EXPECT_TRUE(*t_again == *t5);

  // AND the inputs of tick 5 resent by the other services afterwards are late and ignored:
  // tick 10 is the next cycle (cycle number + 1) and plans with tick 10's command
  sendEsdf(5);
  sendTrust(5);
  sendInput(5, 1.0, 2);
  sendEsdf(10);
  sendTrust(10);
  sendInput(10, 0.5, 3);
  sendState(10);
  const auto s10 = status(10, 10.0);
  ASSERT_TRUE(s10) << planner.output();
  EXPECT_EQ(s10->sequence_number(), s5->sequence_number() + 1);
  EXPECT_NE(s10->result(), PlannerStatus_Constants::RESULT_STALE_ESDF) << s10->message().to_string();
  EXPECT_DOUBLE_EQ(s10->command_forward_velocity_mps(), 0.5);
  EXPECT_EQ(s10->input_count(), 3u);

  // WHEN an older cycle state comes (tick 5 after 10) THEN it is dropped, nothing re-sent
  {
    std::lock_guard<std::mutex> lock(got_.mutex);
    got_.statuses.erase(5);
  }
  sendState(5);
  EXPECT_FALSE(status(5, 1.0)) << "only the last tick is answered again";

  EXPECT_EQ(planner.interrupt(10.0), 0);
  const std::string out = planner.output();
  EXPECT_NE(out.find("cycles=3 "), std::string::npos) << out;
  EXPECT_NE(out.find("wait_timeouts=0 state_stale=1 repeated_states=1 republished=1 "),
            std::string::npos)
      << out;
}

TEST_F(PlannerDds, RealtimeUsesNewestInputsAndRefusesAnOldEsdfByStamp) {
  // GIVEN trustfly-planner in realtime mode
  PlannerProcess planner(0.0);
  ASSERT_TRUE(planner.spawned());
  ASSERT_TRUE(matched(20.0)) << "planner endpoints did not match; stdout:\n" << planner.output();
  // WHEN two operator inputs, a TrustState and a fresh ESDF precede VehicleState(0)
  sendTrust(0);
  sendInput(0, 0.5, 1);
  sendInput(1, 1.5, 2);
  for (int i = 0; i < 4; ++i) {  // see repeatEsdfUntilStatus
    sendEsdf(0);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  sendState(0);
  // THEN the cycle plans with the newest input
  const auto s0 = status(0, 10.0);
  ASSERT_TRUE(s0) << planner.output();
  EXPECT_LE(s0->result(), PlannerStatus_Constants::RESULT_FALLBACK_BRAKE) << s0->message().to_string();
  EXPECT_DOUBLE_EQ(s0->command_forward_velocity_mps(), 1.5);
  EXPECT_EQ(s0->input_count(), 2u);
  EXPECT_TRUE(trajectory(0, 2.0));

  // WHEN VehicleState(50) (t = 0.5 s) arrives with only an ESDF stamped t = 0 (older than
  // max_esdf_age_s = 0.3 s)
  sendEsdfStamped(45, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  sendState(50);
  // THEN the stage refuses it by stamp and nothing is published but the status
  const auto s50 = status(50, 10.0);
  ASSERT_TRUE(s50) << planner.output();
  EXPECT_EQ(s50->result(), PlannerStatus_Constants::RESULT_STALE_ESDF);
  EXPECT_EQ(s50->message().to_string(), "ESDF is stale");
  EXPECT_FALSE(trajectory(50, 0.3));
  // AND a state between cycle ticks is ignored
  sendState(51);
  EXPECT_FALSE(status(51, 0.5));
  EXPECT_EQ(planner.interrupt(10.0), 0);
  EXPECT_NE(planner.output().find("cycles=2 "), std::string::npos) << planner.output();
}

TEST_F(PlannerDds, RealtimeTakesAStaleOperatorInputAsACentredStick) {
  // GIVEN trustfly-planner in realtime mode and an operator whose last input answered state 0
  PlannerProcess planner(0.0);
  ASSERT_TRUE(planner.spawned());
  ASSERT_TRUE(matched(20.0)) << "planner endpoints did not match; stdout:\n" << planner.output();
  sendInput(0, 1.5, 7);
  sendTrust(100);
  for (int i = 0; i < 4; ++i) {  // see repeatEsdfUntilStatus
    sendEsdf(100);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  // WHEN VehicleState(100) (t = 1 s) arrives, the input being 1 s old (> 0.5 s: the operator died
  // or its link is cut)
  sendState(100);
  // THEN the cycle plans with a centred stick, not the old 1.5 m/s
  const auto s100 = status(100, 10.0);
  ASSERT_TRUE(s100) << planner.output();
  EXPECT_EQ(s100->command_forward_velocity_mps(), 0.0);
  // WHEN the operator answers again
  sendInput(100, 1.0, 8);
  sendTrust(105);
  for (int i = 0; i < 3; ++i) {
    sendEsdf(105);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  sendState(105);
  // THEN its command is flown
  const auto s105 = status(105, 10.0);
  ASSERT_TRUE(s105) << planner.output();
  EXPECT_DOUBLE_EQ(s105->command_forward_velocity_mps(), 1.0);
  EXPECT_EQ(s105->input_count(), 8u);
  EXPECT_EQ(planner.interrupt(10.0), 0);
  EXPECT_NE(planner.output().find("operator_stale=1 "), std::string::npos) << planner.output();
}

}  // namespace
}  // namespace trustfly::dds
