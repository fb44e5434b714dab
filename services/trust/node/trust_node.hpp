// trustfly-trust's DDS node: at every cycle tick n (n % cycle_every_states == 0) it samples S, F
// from VehicleState(n) and the LocalEsdf with mission::TrustEstimator -- the very call the batch
// loop makes (services/mission/core/src/mission.cpp) -- and publishes TrustState(n) and
// /trustfly/trust (docs/loop.md, step 3).
//   lockstep: waits for VehicleState(n) and LocalEsdf(n) (matched by sequence number); after
//             wait_timeout_s without LocalEsdf(n) the sample is taken with no field (skipped,
//             counted). LocalEsdf(n) is read in place (zero-copy loan) through an EsdfView.
//   realtime: on VehicleState(n) uses the newest valid ESDF if its stamp is within
//             max_esdf_age_s of t, else no field (skipped). The newest ESDF is kept in a
//             preallocated buffer, because it may serve several later ticks after its loan ended.
// DDS callbacks only queue cycle-tick states; validation and all the work run on the node's
// thread. Malformed inputs are dropped and counted, never propagated.
// Restarts (docs/loop.md "Restarts in lockstep"): the VehicleState of the tick last sampled,
// arriving again unchanged, is not sampled twice; TrustState(n) is re-published as it was.
#pragma once

#include "trustfly/common/esdf_view.hpp"
#include "trustfly/dds/endpoint.hpp"
#include "trustfly/mission/stages.hpp"
#include "trustfly/trust/trust_model.hpp"

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace trustfly::trust {

struct TrustNodeConfig {
  TrustConfig trust;            // the model (services/trust/config/trust.yaml)
  int cycle_every_states{5};    // LoopConfig::cycle_every_states (services/mission/config)
  bool lockstep{false};         // wait for the inputs of tick n by sequence number
  double wait_timeout_s{10.0};  // lockstep: wall-clock wait for LocalEsdf(n) (docs/loop.md)
  double max_esdf_age_s{0.5};   // realtime: sim-time staleness bound of the ESDF (README)
  std::size_t max_queued_states{64};  // cycle-tick states waiting for the node thread
};

// Everything the node counts. Written by the node thread (and the DDS thread for the queue),
// read for the exit summary.
struct TrustNodeCounters {
  std::atomic<std::uint64_t> states_received{0};   // VehicleState samples (every tick)
  std::atomic<std::uint64_t> states_queued{0};     // cycle-tick states handed to the node thread
  std::atomic<std::uint64_t> states_dropped_queue{0};  // oldest queued state dropped: queue full
  std::atomic<std::uint64_t> states_malformed{0};  // non-finite / non-unit quaternion: dropped
  std::atomic<std::uint64_t> states_out_of_order{0};   // sequence <= the last processed tick
  std::atomic<std::uint64_t> states_repeated{0};  // the last sampled tick again (restarted sim)
  std::atomic<std::uint64_t> samples_republished{0};  // TrustState(n) re-sent for such a repeat
  std::atomic<std::uint64_t> esdf_received{0};     // valid LocalEsdf samples taken
  std::atomic<std::uint64_t> esdf_malformed{0};    // inconsistent layout / non-finite: dropped
  std::atomic<std::uint64_t> esdf_in_place{0};    // lockstep samples read in the loaned ESDF
  std::atomic<std::uint64_t> esdf_late{0};         // lockstep: older than the tick waited for
  std::atomic<std::uint64_t> esdf_wait_timeouts{0};  // lockstep: no LocalEsdf(n) in time
  std::atomic<std::uint64_t> esdf_missing{0};      // tick sampled without a field (any reason)
  std::atomic<std::uint64_t> esdf_stale{0};        // realtime: newest ESDF older than the bound
  std::atomic<std::uint64_t> samples_published{0};  // TrustState messages
  std::atomic<std::uint64_t> samples_valid{0};     // fed to the filter
  std::atomic<std::uint64_t> samples_skipped{0};   // TrustSnapshot::skipped_samples
  std::atomic<std::uint64_t> updates{0};           // trust updates k
  std::atomic<std::uint64_t> publish_failures{0};  // write() returned false
};

// Checks a LocalEsdf before it is read: dds::validateLocalEsdf (common/dds convert.hpp, the one
// validator the planner uses too). False with *why otherwise. Exposed for tests.
bool validateLocalEsdf(const trustfly_msgs::msg::LocalEsdf& msg, std::string* why);

class TrustNode {
 public:
  // Creates the participant, readers and writers (throws dds::DdsError on failure).
  explicit TrustNode(const TrustNodeConfig& config);
  ~TrustNode();
  TrustNode(const TrustNode&) = delete;
  TrustNode& operator=(const TrustNode&) = delete;

  void start();  // starts the node thread
  void stop();   // asks it to finish and joins it (idempotent)
  // True once the node thread ended with an error (then failure() says why).
  bool failed() const { return failed_.load(); }
  std::string failure() const;

  int domainId() const { return participant_->domainId(); }
  const TrustNodeCounters& counters() const { return counters_; }
  const dds::Participant& participant() const { return *participant_; }
  std::string summary() const;  // one line of counters

 private:
  using VehicleStateMsg = trustfly_msgs::msg::VehicleState;
  using LocalEsdfMsg = trustfly_msgs::msg::LocalEsdf;

  // DDS thread: hands a cycle-tick state over to the node thread.
  void onVehicleState(const VehicleStateMsg& msg);
  void run();
  // Pops the oldest queued state; false after ~100 ms without one (to check stop_).
  bool popState(VehicleStateMsg* out);
  void handleState(const VehicleStateMsg& msg);
  void sampleLockstep(const VehicleStateSample& state);
  void sampleRealtime(const VehicleStateSample& state);
  // Keeps a copy of a validated ESDF (realtime, or one that belongs to a later tick).
  void hold(const LocalEsdfMsg& msg);
  // Feeds the estimator (field may be null) and publishes TrustState(n) and /trustfly/trust.
  void sampleAndPublish(const VehicleStateSample& state, const DistanceField* field);

  TrustNodeConfig config_;
  TrustNodeCounters counters_;
  mission::TrustEstimator estimator_;
  bool have_processed_{false};
  std::uint64_t last_sequence_{0};
  VehicleStateMsg last_state_msg_;  // the state of last_sequence_
  bool have_published_{false};      // trust_msg_ holds TrustState(last_sequence_)

  // The newest held ESDF (see hold()).
  std::vector<float> held_distance_m_;
  mission::EsdfMeta held_meta_;
  bool held_valid_{false};
  EsdfView held_view_;
  // Lockstep: the newest malformed LocalEsdf of a later tick than the one being sampled.
  bool have_malformed_sequence_{false};
  std::uint64_t malformed_sequence_{0};

  trustfly_msgs::msg::TrustState trust_msg_;

  mutable std::mutex mutex_;  // guards queue_, failure_
  std::condition_variable queue_cv_;
  std::map<std::uint64_t, VehicleStateMsg> queue_;  // by sequence number
  std::string failure_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};

  // DDS entities last, so they are destroyed first (the participant after its endpoints).
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<trustfly_msgs::msg::TrustStatePubSubType>> trust_state_writer_;
  std::unique_ptr<dds::Writer<std_msgs::msg::Float64PubSubType>> trust_writer_;
  std::unique_ptr<dds::Reader<trustfly_msgs::msg::LocalEsdfPubSubType>> esdf_reader_;
  std::unique_ptr<dds::Reader<trustfly_msgs::msg::VehicleStatePubSubType>> state_reader_;
  std::thread thread_;
};

}  // namespace trustfly::trust
