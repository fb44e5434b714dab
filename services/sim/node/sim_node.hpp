// trustfly-sim node: the simulator core (trustfly::simulator::Simulator) over DDS. It owns the
// clock of the closed loop (docs/loop.md): it publishes VehicleState(n) and /clock at every state
// tick, a PointCloud(n) (zero-copy loan) before the state of every cycle tick, and hands the
// planner's Trajectory to the follower: in lockstep after waiting for PlannerStatus(n) (and the
// Trajectory planned from n), in realtime / N x whatever arrived, never waiting. It records the
// flight with the MetricsRecorder exactly as the batch loop (services/mission/core/src/mission.cpp)
// does, with the per-cycle values taken from PlannerStatus(n) and the trust factors of the
// cycle's diagnostics from TrustState(n).
//
// Threads: DDS listener threads only push received samples into an inbox (mutex + condition
// variable); every piece of work (validation, physics, publication, recording) runs on the
// thread that calls run().
#pragma once

#include "checkpoint.hpp"
#include "trustfly/dds/endpoint.hpp"
#include "trustfly/mission/mission.hpp"
#include "trustfly/simulator/simulator.hpp"

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <utility>

namespace trustfly::sim {

struct SimNodeOptions {
  mission::FlightIdentity id;          // forest, method (label), pilot (label), seed
  bool lockstep{true};                 // false: pace on the wall clock at speed_factor x real time
  double speed_factor{1.0};            // realtime / N x: sim seconds per wall second, > 0
  double timeout_s{0.0};               // sim time limit; <= 0 takes mission.timeout_s
  std::string out_dir;                 // metrics.json, timeline.csv, forest.csv; empty: none
  int wait_subscribers{4};             // VehicleState readers to match before tick 0
  double wait_subscribers_timeout_s{60.0};  // wall s
  double lockstep_wait_timeout_s{10.0};     // wall s per wait (status, trajectory)
  // Flight checkpoint (checkpoint.hpp): journal every input there, committed every cycle tick;
  // when the file already holds this flight's journal, replay it and continue from its last
  // committed tick (a restarted sim resumes the flight). Empty: none.
  std::string checkpoint_path;
  // Plan watchdog: when no PlannerStatus has arrived for this long (sim s), the current plan is
  // cut at the present so the follower brakes to a hover now instead of flying out a plan up to
  // 2 s old (a killed or cut-off planner). <= 0: off (the plan is flown to its end).
  double plan_watchdog_s{0.5};
};

// What the node counted; printed as one line on exit.
// Atomic: the run thread counts, the status thread (service runner) reads (sequentially
// consistent increments; a line() reads each counter once, not a snapshot of all of them).
struct SimCounters {
  using Counter = std::atomic<std::uint64_t>;  // counted on the run thread, read anywhere
  Counter state_ticks{0};
  Counter cycle_ticks{0};
  Counter clouds_published{0};
  Counter cloud_loan_failures{0};
  Counter cloud_points_truncated{0};
  Counter statuses_received{0};
  Counter statuses_malformed{0};
  Counter statuses_late{0};  // lockstep: arrived after their tick was given up
  Counter status_wait_timeouts{0};
  Counter trust_states_received{0};
  Counter trust_states_malformed{0};
  Counter trust_wait_timeouts{0};  // lockstep: TrustState(n) not there in time
  Counter trajectories_received{0};
  Counter trajectories_applied{0};
  Counter trajectories_rejected{0};  // malformed on the wire or refused by the follower
  Counter trajectories_unused{0};    // superseded or not announced by their status
  Counter trajectory_wait_timeouts{0};
  Counter collision_events{0};
  Counter watchdog_brakes{0};  // plans cut by the plan watchdog
  Counter resumed_at_tick{0};  // 0: started from scratch
  Counter checkpoint_commits{0};
  std::string line() const;
};

// Result of one flight.
enum class RunOutcome {
  kFinished,         // goal reached or sim-time timeout
  kStopped,          // stop flag (SIGINT / SIGTERM) before the end
  kNoSubscribers,    // --wait-subscribers not met in time
  kSimulatorFailed,  // the physics state became non-finite
};

class SimNode {
 public:
  // Generates the forest, creates the participant, every writer and reader, and publishes the
  // latched ForestWorld and forest markers. Throws dds::DdsError / std::invalid_argument.
  SimNode(const mission::MissionConfigs& configs, const SimNodeOptions& options);
  ~SimNode();
  SimNode(const SimNode&) = delete;
  SimNode& operator=(const SimNode&) = delete;

  // Opens options.checkpoint_path (if set): replays an existing journal of this flight (the
  // state is then the one after its last committed tick) or starts a new one. False with *why
  // when the file belongs to another flight, is corrupt or cannot be written. Call before run().
  bool openCheckpoint(std::string* why);

  // Flies until the goal, the timeout, a non-finite physics state or `stop`; never throws.
  RunOutcome run(const std::atomic<bool>& stop);

  // Metrics of what has been flown so far (also after a stop).
  mission::FlightMetrics metrics() const;
  // Writes metrics.json, timeline.csv and forest.csv into options.out_dir (no-op when empty).
  // False with a message on stderr if the directory cannot be created.
  bool writeReports() const;

  const SimCounters& counters() const { return counters_; }
  // Sim time [s] of the newest published state (-1 before the first); safe from any thread.
  double simTime() const { return published_time_s_.load(); }
  const dds::Participant& participant() const { return *participant_; }
  const ForestWorld& world() const { return world_; }
  const std::string& failure() const { return failure_; }

 private:
  using StatusMsg = trustfly_msgs::msg::PlannerStatus;
  using TrajectoryMsg = trustfly_msgs::msg::Trajectory;
  using TrustMsg = trustfly_msgs::msg::TrustState;

  // What a TrustState gives a cycle's diagnostics (NaN: not available yet): S, F of the last
  // accepted sample, P, C of the last update.
  struct TrustFactors {
    double safety;
    double visibility;
    double performance;
    double capability;
  };
  // S, F once a sample was accepted (k > 0, or a sample since update 0), P, C once k > 0: what
  // mission::cycleDiagnostics takes from the estimator's snapshot.
  static TrustFactors trustFactorsOf(const TrustMsg& m);

  // The hand-over point between the DDS threads and the node's thread.
  struct Inbox {
    std::mutex mutex;
    std::condition_variable cv;
    std::deque<StatusMsg> statuses;
    std::deque<TrajectoryMsg> trajectories;
    std::deque<TrustMsg> trusts;
  };

  void publishWorld();
  bool waitForSubscribers(const std::atomic<bool>& stop);
  void publishCloud(std::uint64_t n);
  void publishState(const VehicleStateSample& state);
  void publishCollisions();
  void flushWriters();  // waits (bounded) until the readers acknowledged the last samples
  // Moves everything the DDS threads delivered into the node's own queues (validating statuses).
  void drainInbox();
  // Lockstep: waits for PlannerStatus(n) / Trajectory(n); nullptr on timeout or stop.
  const StatusMsg* waitForStatus(std::uint64_t n, const std::atomic<bool>& stop);
  const TrajectoryMsg* waitForTrajectory(std::uint64_t n, const std::atomic<bool>& stop);
  // Lockstep: waits for TrustState(n) while a TrustState publisher is matched; nullptr on
  // timeout, stop or no publisher.
  const TrustFactors* waitForTrust(std::uint64_t n, const std::atomic<bool>& stop);
  // The diagnostics of a cycle before the clearance: trust factors from `trust`, the planner's
  // from `status` (nullptr: none this cycle, e.g. a lockstep wait timed out).
  static mission::CycleDiagnostics diagnosticsOf(const TrustFactors* trust,
                                                 const StatusMsg* status);
  // The newest valid TrustState's factors; nullptr before the first.
  const TrustFactors* newestTrust() const {
    return newest_trust_ ? &newest_trust_->second : nullptr;
  }
  // Validates and hands one trajectory to the follower; counts and logs a rejection.
  void applyTrajectory(const TrajectoryMsg& msg);
  void rejectTrajectory(std::uint64_t planned_from, const std::string& why);
  // Realtime: applies every trajectory received since the last tick, oldest plan first.
  void applyArrivedTrajectories();
  // Records one cycle tick as the batch loop does, from `status` (nullptr: none available) and
  // the cycle's diagnostics `d` (its clearance is measured here).
  void recordCycle(std::uint64_t n, const VehicleStateSample& state, const CycleStatus* status,
                   mission::CycleDiagnostics d);
  void recordPlannerCycle(std::uint64_t n, double total_ms, int result);
  // Replays a journal's committed events (openCheckpoint); returns the tick to continue from.
  std::uint64_t replay(const Checkpoint& cp);
  void forgetBefore(std::uint64_t n);
  // The plan watchdog (SimNodeOptions::plan_watchdog_s), once per state tick.
  void checkPlanWatchdog(double now_s);

  mission::MissionConfigs configs_;
  SimNodeOptions options_;
  ForestWorld world_;
  simulator::Simulator sim_;
  mission::MetricsRecorder recorder_;
  simulator::DepthFrame frame_;
  int steps_per_state_{10};
  double timeout_s_{300.0};

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<trustfly_msgs::msg::ForestWorldPubSubType>> world_writer_;
  std::unique_ptr<dds::Writer<visualization_msgs::msg::MarkerArrayPubSubType>> markers_writer_;
  std::unique_ptr<dds::Writer<trustfly_msgs::msg::PointCloudPubSubType>> cloud_writer_;
  std::unique_ptr<dds::Writer<trustfly_msgs::msg::VehicleStatePubSubType>> state_writer_;
  std::unique_ptr<dds::Writer<rosgraph_msgs::msg::ClockPubSubType>> clock_writer_;
  std::unique_ptr<dds::Writer<nav_msgs::msg::OdometryPubSubType>> odom_writer_;
  std::unique_ptr<dds::Writer<tf2_msgs::msg::TFMessagePubSubType>> tf_writer_;
  std::unique_ptr<dds::Writer<trustfly_msgs::msg::CollisionEventPubSubType>> collision_writer_;
  Inbox inbox_;
  std::unique_ptr<dds::Reader<trustfly_msgs::msg::PlannerStatusPubSubType>> status_reader_;
  std::unique_ptr<dds::Reader<trustfly_msgs::msg::TrajectoryPubSubType>> trajectory_reader_;
  std::unique_ptr<dds::Reader<trustfly_msgs::msg::TrustStatePubSubType>> trust_reader_;

  // Node-thread state (never touched by DDS threads).
  std::map<std::uint64_t, StatusMsg> statuses_;           // by planned_from_sequence
  std::map<std::uint64_t, TrajectoryMsg> trajectories_;   // by planned_from_sequence
  std::optional<StatusMsg> newest_status_;
  std::map<std::uint64_t, TrustFactors> trusts_;         // lockstep: by sequence_number
  std::optional<std::pair<std::uint64_t, TrustFactors>> newest_trust_;
  std::size_t trust_window_{0};                           // longest valid *_since_update
  std::optional<CycleStatus> newest_cycle_status_;        // what newest_status_ records as
  std::optional<std::uint64_t> last_recorded_status_;     // realtime: cycles already recorded
  std::optional<std::uint64_t> last_applied_plan_;        // planned_from_sequence
  std::uint64_t given_up_before_{0};                      // lockstep: older ticks are over
  std::set<std::string> logged_reasons_;
  CheckpointWriter journal_;
  std::uint64_t start_tick_{0};                           // > 0 after a resume
  std::uint64_t tick_{0};                                 // the tick run() is at
  std::optional<Trajectory> current_plan_;                // the follower's newest plan
  double last_status_time_s_{0.0};                        // sim time a status last arrived
  bool watchdog_cut_{false};                              // current_plan_ already cut
  JournalEvent::Kind apply_phase_{JournalEvent::Kind::kTrajectoryAfterStatus};
  trustfly_msgs::msg::VehicleState state_msg_;
  nav_msgs::msg::Odometry odom_msg_;
  tf2_msgs::msg::TFMessage tf_msg_;
  SimCounters counters_;
  std::atomic<double> published_time_s_{-1.0};
  std::string failure_;
};

}  // namespace trustfly::sim
