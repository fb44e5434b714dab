// trustfly-planner node: the DDS wrapper of mission::PlannerStage (docs/loop.md step 5).
// Subscribes VehicleState (cycle ticks queued by the callback), OperatorInput and TrustState
// (kept by sequence number and newest), LocalEsdf (zero-copy, read in place while loaned);
// publishes Trajectory (when the cycle has one), then always PlannerStatus, plus the RViz
// displays /trustfly/planned_path and /trustfly/candidate_paths.
// DDS callbacks only hand data over; every cycle runs on the node's own thread, in the order and
// on the values of the batch loop (services/mission/core/src/mission.cpp).
// Restarts (docs/loop.md "Restarts in lockstep"): the VehicleState of the tick planned last,
// arriving again unchanged, is not planned twice; that cycle's Trajectory and PlannerStatus are
// re-sent as they were. In lockstep an older cycle state is dropped (state_stale).
#pragma once

#include "trustfly/dds/endpoint.hpp"
#include "trustfly/mission/mission.hpp"
#include "trustfly/mission/stages.hpp"
#include "trustfly/operator/stick_command.hpp"

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace trustfly::planner_node {

struct PlannerNodeOptions {
  bool lockstep{false};              // wait for the inputs of tick n by sequence number
  double wait_timeout_s{10.0};       // per input, lockstep only (docs/loop.md: 10 s)
  // Realtime: an OperatorInput answering a state older than this (sim time) counts as missing,
  // i.e. the stick centred: a dead or cut-off operator's last command is not flown on.
  double operator_timeout_s{0.5};
  int candidate_every_cycles{4};     // /trustfly/candidate_paths at most every Nth cycle
  int max_candidate_paths{30};       // line strips per candidate MarkerArray
  double path_sample_dt_s{0.1};      // /trustfly/planned_path spacing along the trajectory
  std::size_t max_queued_states{64};  // cycle-tick VehicleStates waiting for the loop
};

// Counters of everything dropped, missing or published (printed on exit).
struct PlannerNodeCounters {
  std::uint64_t cycles{0};
  std::uint64_t trajectories{0};
  std::uint64_t statuses{0};
  std::uint64_t stale_esdf{0};            // cycles refused by the stage (no or stale ESDF)
  std::uint64_t no_trajectory{0};         // cycles where the planner kept the current plan
  std::uint64_t state_malformed{0};       // VehicleState rejected by dds::fromMsg
  std::uint64_t state_skipped{0};         // cycle states dropped (realtime backlog, overflow)
  std::uint64_t operator_rejected{0};     // non-finite / out-of-range OperatorInput
  std::uint64_t operator_missing{0};      // no OperatorInput(n) (lockstep) / none yet
  std::uint64_t operator_stale{0};        // realtime: newest input older than operator_timeout_s
  std::uint64_t trust_malformed{0};       // non-finite / inconsistent TrustState
  std::uint64_t trust_missing{0};         // no TrustState(n) (lockstep) / none yet
  std::uint64_t esdf_malformed{0};        // LocalEsdf with bad dimensions, origin, resolution
  std::uint64_t esdf_missing{0};          // cycles planned without an ESDF sample
  std::uint64_t esdf_dropped{0};          // older or out-of-order samples taken and not used
  std::uint64_t esdf_reused{0};           // realtime: no new window yet, the last one planned with
  std::uint64_t esdf_overwritten{0};      // loaned samples the writer recycled (data sharing)
  std::uint64_t wait_timeouts{0};         // lockstep waits that hit wait_timeout_s
  std::uint64_t publish_failures{0};      // DataWriter::write returned false
  std::uint64_t state_stale{0};           // lockstep: a cycle state older than the last planned
  std::uint64_t states_repeated{0};       // the last planned tick again, unchanged (restarted sim)
  std::uint64_t republished{0};           // its Trajectory + PlannerStatus re-sent
};

class PlannerNode {
 public:
  // `configs.planner` is used as given (mode already set). Throws ConfigError / DdsError.
  PlannerNode(const mission::MissionConfigs& configs, const PlannerNodeOptions& options);
  ~PlannerNode();
  PlannerNode(const PlannerNode&) = delete;
  PlannerNode& operator=(const PlannerNode&) = delete;

  void start();  // launches the cycle thread
  void stop();   // stops and joins it (idempotent)
  bool failed() const { return failed_.load(); }
  const std::string& failure() const { return failure_; }
  PlannerNodeCounters counters() const;
  const dds::Participant& participant() const { return *participant_; }
  std::string summary() const;

 private:
  using VehicleStateMsg = trustfly_msgs::msg::VehicleState;
  using OperatorInputMsg = trustfly_msgs::msg::OperatorInput;
  using TrustStateMsg = trustfly_msgs::msg::TrustState;
  using LocalEsdfMsg = trustfly_msgs::msg::LocalEsdf;

  // What the cycle planned with (echoed in PlannerStatus).
  struct CommandUsed {
    planner::UnicycleCommand command;
    std::uint32_t input_count{0};
  };

  void run();
  void cycle(const VehicleStateSample& state);
  // Waits (lockstep) for the keyed message of tick n; false on timeout or stop.
  template <typename Map>
  bool waitKeyed(Map& map, std::uint64_t n, const char* what);
  CommandUsed selectCommand(std::uint64_t n);
  mission::TrustSnapshot selectTrust(std::uint64_t n);
  // Plans with the ESDF chosen for tick n (in place, while loaned) and publishes.
  void planAndPublish(const VehicleStateSample& state, const CommandUsed& command,
                      const mission::TrustSnapshot& trust);
  void planWith(const VehicleStateSample& state, const CommandUsed& command,
                const mission::TrustSnapshot& trust, const LocalEsdfMsg* esdf);
  bool validEsdf(const LocalEsdfMsg& m, EsdfView* view) const;  // dds::validateLocalEsdf + bind
  static bool bindEsdf(const LocalEsdfMsg& m, EsdfView* view);   // view over a valid sample
  void publish(const VehicleStateSample& state, const CommandUsed& command,
               const mission::TrustSnapshot& trust, const mission::CycleOutput& out);
  void publishPath(const Trajectory& trajectory, double stamp_s);
  // Re-sends the last cycle's Trajectory (if it had one) and PlannerStatus.
  void republishLast();
  void publishCandidates(double stamp_s);

  mission::MissionConfigs configs_;
  PlannerNodeOptions options_;
  mission::PlannerStage stage_;
  op::CommandLimits accepted_limits_;  // the widest range any operator source publishes

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<trustfly_msgs::msg::TrajectoryPubSubType>> trajectory_writer_;
  std::unique_ptr<dds::Writer<trustfly_msgs::msg::PlannerStatusPubSubType>> status_writer_;
  std::unique_ptr<dds::Writer<nav_msgs::msg::PathPubSubType>> path_writer_;
  std::unique_ptr<dds::Writer<visualization_msgs::msg::MarkerArrayPubSubType>> candidates_writer_;
  std::unique_ptr<dds::Reader<trustfly_msgs::msg::VehicleStatePubSubType>> state_reader_;
  std::unique_ptr<dds::Reader<trustfly_msgs::msg::OperatorInputPubSubType>> operator_reader_;
  std::unique_ptr<dds::Reader<trustfly_msgs::msg::TrustStatePubSubType>> trust_reader_;
  std::unique_ptr<dds::Reader<trustfly_msgs::msg::LocalEsdfPubSubType>> esdf_reader_;
  // Lockstep: a LocalEsdf of a later tick taken while waiting for tick n. Realtime: a copy of the
  // last window planned with (esdf_reused). Cycle thread only.
  std::unique_ptr<LocalEsdfMsg> held_esdf_;

  // Handed over by the DDS callbacks (guarded by mutex_).
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<VehicleStateMsg> states_;
  std::map<std::uint64_t, OperatorInputMsg> inputs_;
  std::map<std::uint64_t, TrustStateMsg> trusts_;

  // Loop state (cycle thread only, counters also read by counters()).
  CommandUsed last_command_;
  mission::TrustSnapshot last_trust_;
  std::atomic<std::uint64_t> esdf_overwritten_{0};  // realtime path (lockstep: the Reader counts)
  std::uint64_t cycle_index_{0};
  // The last cycle published: its state, Trajectory (none when it had no plan) and status.
  VehicleStateMsg current_state_msg_;  // of the cycle running
  VehicleStateMsg last_state_msg_;
  std::optional<trustfly_msgs::msg::Trajectory> last_trajectory_;
  std::optional<trustfly_msgs::msg::PlannerStatus> last_status_;
  std::uint64_t repeat_logs_{0};
  mutable std::mutex counters_mutex_;
  PlannerNodeCounters counters_;

  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};
  std::string failure_;
  std::thread thread_;
};

}  // namespace trustfly::planner_node
