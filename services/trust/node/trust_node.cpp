#include "trust_node.hpp"

#include "trustfly/dds/convert.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace trustfly::trust {

namespace {

constexpr std::uint64_t kEsdfCapacity = trustfly_msgs::msg::LocalEsdf_Constants::CAPACITY;
// Malformed inputs are logged for the first few of each kind only (then just counted), so a
// faulty publisher cannot flood the log.
constexpr std::uint64_t kLoggedPerKind = 5;

void logDropped(const char* what, std::uint64_t count, std::uint64_t sequence,
                const std::string& why) {
  if (count <= kLoggedPerKind) {
    std::fprintf(stderr, "trustfly-trust: dropped %s (sequence %llu): %s%s\n", what,
                 static_cast<unsigned long long>(sequence), why.c_str(),
                 count == kLoggedPerKind ? " (further ones are only counted)" : "");
  }
}

Eigen::Vector3i sizeOf(const trustfly_msgs::msg::LocalEsdf& m) {
  return {static_cast<int>(m.size_x()), static_cast<int>(m.size_y()),
          static_cast<int>(m.size_z())};
}

Eigen::Vector3d originOf(const trustfly_msgs::msg::LocalEsdf& m) {
  return {m.origin_x_m(), m.origin_y_m(), m.origin_z_m()};
}

}  // namespace

bool validateLocalEsdf(const trustfly_msgs::msg::LocalEsdf& m, std::string* why) {
  return dds::validateLocalEsdf(m, why);  // the one LocalEsdf validator, shared with the planner
}

TrustNode::TrustNode(const TrustNodeConfig& config)
    : config_(config),
      estimator_(config.trust),
      held_distance_m_(static_cast<std::size_t>(kEsdfCapacity), 0.0f) {
  participant_ = std::make_unique<dds::Participant>(dds::ParticipantOptions::named("trustfly-trust"));
  trust_state_writer_ =
      std::make_unique<dds::Writer<trustfly_msgs::msg::TrustStatePubSubType>>(
          *participant_, dds::topics::kTrustState);
  trust_writer_ = std::make_unique<dds::Writer<std_msgs::msg::Float64PubSubType>>(
      *participant_, dds::topics::kTrust);
  esdf_reader_ = std::make_unique<dds::Reader<trustfly_msgs::msg::LocalEsdfPubSubType>>(
      *participant_, dds::topics::kLocalEsdf, nullptr, "", dds::ReadMode::kLoaned);
  state_reader_ = std::make_unique<dds::Reader<trustfly_msgs::msg::VehicleStatePubSubType>>(
      *participant_, dds::topics::kVehicleState,
      [this](const VehicleStateMsg& m) { onVehicleState(m); }, "", dds::ReadMode::kLatest);
  trust_msg_.safety_since_update().reserve(static_cast<std::size_t>(kMaxWindowSamples));
  trust_msg_.visibility_since_update().reserve(static_cast<std::size_t>(kMaxWindowSamples));
}

TrustNode::~TrustNode() {
  stop();
  // Endpoints go before the state their callbacks touch (members are destroyed in reverse).
  state_reader_.reset();
  esdf_reader_.reset();
}

void TrustNode::start() {
  if (!thread_.joinable()) {
    stop_.store(false);
    thread_ = std::thread([this] { run(); });
  }
}

void TrustNode::stop() {
  stop_.store(true);
  queue_cv_.notify_all();
  if (thread_.joinable()) {
    thread_.join();
  }
}

std::string TrustNode::failure() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return failure_;
}

std::string TrustNode::summary() const {
  const TrustNodeCounters& c = counters_;
  std::ostringstream s;
  s << "trustfly-trust: samples=" << c.samples_published << " valid=" << c.samples_valid
    << " skipped=" << c.samples_skipped << " updates=" << c.updates
    << " states=" << c.states_received << " cycle_states=" << c.states_queued
    << " malformed_states=" << c.states_malformed << " out_of_order_states=" << c.states_out_of_order
    << " queue_drops=" << c.states_dropped_queue << " esdf=" << c.esdf_received
    << " malformed_esdf=" << c.esdf_malformed << " in_place_esdf=" << c.esdf_in_place
    << " late_esdf=" << c.esdf_late
    << " esdf_timeouts=" << c.esdf_wait_timeouts << " stale_esdf=" << c.esdf_stale
    << " no_esdf=" << c.esdf_missing << " repeated_states=" << c.states_repeated
    << " republished=" << c.samples_republished << " publish_failures=" << c.publish_failures;
  return s.str();
}

void TrustNode::onVehicleState(const VehicleStateMsg& msg) {
  // DDS thread: count and hand over; validation happens on the node thread.
  counters_.states_received.fetch_add(1);
  const auto every = static_cast<std::uint64_t>(config_.cycle_every_states);
  if (msg.sequence_number() % every != 0) {
    return;  // between cycle ticks trust has nothing to do (docs/loop.md)
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queue_.size() >= config_.max_queued_states && queue_.count(msg.sequence_number()) == 0) {
      queue_.erase(queue_.begin());
      counters_.states_dropped_queue.fetch_add(1);
    }
    queue_[msg.sequence_number()] = msg;
  }
  counters_.states_queued.fetch_add(1);
  queue_cv_.notify_one();
}

bool TrustNode::popState(VehicleStateMsg* out) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!queue_cv_.wait_for(lock, std::chrono::milliseconds(100),
                          [&] { return stop_.load() || !queue_.empty(); }) ||
      queue_.empty()) {
    return false;
  }
  auto first = queue_.begin();
  *out = first->second;
  queue_.erase(first);
  return true;
}

void TrustNode::run() {
  try {
    VehicleStateMsg msg;
    while (!stop_.load()) {
      if (popState(&msg)) {
        handleState(msg);
      }
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    failure_ = e.what();
    failed_.store(true);
  }
}

void TrustNode::handleState(const VehicleStateMsg& msg) {
  VehicleStateSample state;
  std::string why;
  if (!dds::fromMsg(msg, &state, &why)) {
    logDropped("VehicleState", counters_.states_malformed.fetch_add(1) + 1, msg.sequence_number(),
               why);
    return;
  }
  if (have_processed_ && state.sequence <= last_sequence_) {
    if (have_published_ && msg == last_state_msg_) {
      // The tick just sampled, again (a restarted sim resending its uncommitted tick,
      // docs/loop.md "Restarts in lockstep"): sampling twice would feed the filter twice.
      // TrustState(n) is re-sent as it was, for a planner that may be waiting for it.
      if (counters_.states_repeated.fetch_add(1) < kLoggedPerKind) {
        std::fprintf(stderr, "trustfly-trust: VehicleState(%llu) repeated (a restarted sim): "
                             "TrustState re-published, the filter unchanged\n",
                     static_cast<unsigned long long>(state.sequence));
      }
      const bool ok = trust_state_writer_->write(trust_msg_);
      counters_.samples_republished.fetch_add(1);
      if (!ok) counters_.publish_failures.fetch_add(1);
      return;
    }
    counters_.states_out_of_order.fetch_add(1);  // an older tick: already sampled
    return;
  }
  have_processed_ = true;
  last_sequence_ = state.sequence;
  last_state_msg_ = msg;
  have_published_ = false;
  if (config_.lockstep) {
    sampleLockstep(state);
  } else {
    sampleRealtime(state);
  }
}

void TrustNode::hold(const LocalEsdfMsg& m) {
  const double stamp_s = dds::timeFromMsg(m.stamp());
  if (held_valid_ && (m.sequence_number() < held_meta_.sequence || stamp_s < held_meta_.stamp_s)) {
    return;  // keep the newest
  }
  const Eigen::Vector3i size = sizeOf(m);
  const std::size_t n = static_cast<std::size_t>(size.x()) * static_cast<std::size_t>(size.y()) *
                        static_cast<std::size_t>(size.z());
  std::copy_n(m.distance_m().data(), n, held_distance_m_.data());
  held_meta_.stamp_s = stamp_s;
  held_meta_.sequence = m.sequence_number();
  held_meta_.origin_W = originOf(m);
  held_meta_.size = size;
  held_meta_.resolution_m = m.resolution_m();
  held_meta_.unknown_as_occupied =
      (m.flags() & trustfly_msgs::msg::LocalEsdf_Constants::FLAG_UNKNOWN_AS_OCCUPIED) != 0;
  held_valid_ = held_view_.reset(held_distance_m_.data(), size, held_meta_.origin_W,
                                 held_meta_.resolution_m);
}

void TrustNode::sampleLockstep(const VehicleStateSample& state) {
  const std::uint64_t n = state.sequence;
  // LocalEsdf(n) may have been taken with an earlier tick's (a take drains every sample
  // available): then it was held if valid, or its sequence remembered if malformed.
  if (held_valid_ && held_meta_.sequence == n) {
    sampleAndPublish(state, &held_view_);
    return;
  }
  enum class Outcome { kWaiting, kSampled, kMalformed, kOvertaken, kTimeout };
  Outcome outcome = have_malformed_sequence_ && malformed_sequence_ == n ? Outcome::kMalformed
                                                                          : Outcome::kWaiting;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(config_.wait_timeout_s));
  while (outcome == Outcome::kWaiting && !stop_.load()) {
    const std::uint64_t seen = esdf_reader_->received();
    esdf_reader_->takeLoaned([&](const LocalEsdfMsg& m) {
      const std::uint64_t seq = m.sequence_number();
      std::string why;
      if (!validateLocalEsdf(m, &why)) {
        logDropped("LocalEsdf", counters_.esdf_malformed.fetch_add(1) + 1, seq, why);
        if (seq == n && outcome == Outcome::kWaiting) {
          outcome = Outcome::kMalformed;  // LocalEsdf(n) came and is unusable: do not wait on
        } else if (seq > n) {
          have_malformed_sequence_ = true;  // remembered for that later tick
          malformed_sequence_ = seq;
        }
        return;
      }
      counters_.esdf_received.fetch_add(1);
      if (seq > n) {
        hold(m);  // for a later tick; LocalEsdf(n) will not come any more (one ordered writer)
        if (outcome == Outcome::kWaiting) outcome = Outcome::kOvertaken;
        return;
      }
      if (seq < n || outcome != Outcome::kWaiting) {
        counters_.esdf_late.fetch_add(1);
        return;
      }
      // In place: the view reads the loaned sample (data-sharing segment) until the loan ends.
      EsdfView view(m.distance_m().data(), sizeOf(m), originOf(m), m.resolution_m());
      sampleAndPublish(state, &view);
      counters_.esdf_in_place.fetch_add(1);
      outcome = Outcome::kSampled;
    });
    if (outcome != Outcome::kWaiting) {
      break;
    }
    const double remaining_s =
        std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (remaining_s <= 0.0) {
      outcome = Outcome::kTimeout;
      break;
    }
    esdf_reader_->waitForData(seen, std::min(remaining_s, 0.1));
  }
  if (outcome == Outcome::kSampled || outcome == Outcome::kWaiting) {
    return;  // sampled, or stopping while waiting
  }
  if (outcome == Outcome::kTimeout) {
    const std::uint64_t c = counters_.esdf_wait_timeouts.fetch_add(1) + 1;
    if (c <= kLoggedPerKind) {
      std::fprintf(stderr, "trustfly-trust: no LocalEsdf(%llu) within %.1f s; sample skipped\n",
                   static_cast<unsigned long long>(n), config_.wait_timeout_s);
    }
  }
  counters_.esdf_missing.fetch_add(1);
  sampleAndPublish(state, nullptr);
}

void TrustNode::sampleRealtime(const VehicleStateSample& state) {
  esdf_reader_->takeLoaned([&](const LocalEsdfMsg& m) {
    std::string why;
    if (!validateLocalEsdf(m, &why)) {
      logDropped("LocalEsdf", counters_.esdf_malformed.fetch_add(1) + 1, m.sequence_number(), why);
      return;
    }
    counters_.esdf_received.fetch_add(1);
    hold(m);
  });
  // Staleness on sim time stamps (docs/loop.md): the ESDF must be within the bound of t.
  if (held_valid_ && std::abs(state.time_s - held_meta_.stamp_s) <= config_.max_esdf_age_s) {
    sampleAndPublish(state, &held_view_);
    return;
  }
  if (held_valid_) {
    counters_.esdf_stale.fetch_add(1);
  }
  counters_.esdf_missing.fetch_add(1);
  sampleAndPublish(state, nullptr);
}

void TrustNode::sampleAndPublish(const VehicleStateSample& state, const DistanceField* field) {
  // Exactly the batch loop's call (mission.cpp): trust.sample(t, n, state, field or null).
  const std::uint32_t skipped_before = estimator_.snapshot().skipped_samples;
  const mission::TrustSnapshot& s = estimator_.sample(state.time_s, state.sequence, state, field);
  if (s.skipped_samples != skipped_before) {
    counters_.samples_skipped.fetch_add(1);
  } else {
    counters_.samples_valid.fetch_add(1);
  }
  if (s.is_update) {
    counters_.updates.fetch_add(1);
  }

  trustfly_msgs::msg::TrustState& m = trust_msg_;
  m.stamp(dds::timeToMsg(s.stamp_s));
  m.sequence_number(s.sequence);
  m.k(static_cast<std::uint32_t>(s.k));
  m.is_update(s.is_update);
  m.trust(s.trust);
  m.safety(s.safety);
  m.visibility(s.visibility);
  m.performance_safety(s.performance_safety);
  m.performance_visibility(s.performance_visibility);
  m.performance(s.performance);
  m.capability(s.capability);
  m.alpha_star(s.alpha_star);
  m.skipped_samples(s.skipped_samples);
  const auto count = static_cast<std::size_t>(std::clamp(s.since_update_count, 0, kMaxWindowSamples));
  m.safety_since_update().assign(s.safety_since_update.begin(),
                                 s.safety_since_update.begin() + static_cast<std::ptrdiff_t>(count));
  m.visibility_since_update().assign(
      s.visibility_since_update.begin(),
      s.visibility_since_update.begin() + static_cast<std::ptrdiff_t>(count));
  bool ok = trust_state_writer_->write(m);
  have_published_ = true;  // trust_msg_ is TrustState(last_sequence_) now
  std_msgs::msg::Float64 trust;
  trust.data(s.trust);
  ok = trust_writer_->write(trust) && ok;
  counters_.samples_published.fetch_add(1);
  if (!ok) {
    counters_.publish_failures.fetch_add(1);
  }
}

}  // namespace trustfly::trust
