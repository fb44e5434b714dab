#include "planner_node.hpp"

#include "trustfly/dds/convert.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>

namespace trustfly::planner_node {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kWaitSliceS = 0.05;  // lockstep waits wake up this often to honour stop()
constexpr std::size_t kKeyedCapacity = 64;  // OperatorInput / TrustState samples kept by sequence
constexpr std::uint64_t kMaxRepeatLogs = 5;  // then repeats are only counted

template <typename Map>
void keepBounded(Map* map) {
  while (map->size() > kKeyedCapacity) {
    map->erase(map->begin());
  }
}

std::uint8_t trajectoryKind(mission::CycleResult r) {
  switch (r) {
    case mission::CycleResult::kFallbackPrimitive:
      return trustfly_msgs::msg::Trajectory_Constants::KIND_PRIMITIVE;
    case mission::CycleResult::kFallbackBrake:
      return trustfly_msgs::msg::Trajectory_Constants::KIND_BRAKE;
    default:
      return trustfly_msgs::msg::Trajectory_Constants::KIND_OPTIMISED;
  }
}

geometry_msgs::msg::Quaternion yawQuaternion(double yaw_rad) {
  geometry_msgs::msg::Quaternion q;
  q.x(0.0);
  q.y(0.0);
  q.z(std::sin(0.5 * yaw_rad));
  q.w(std::cos(0.5 * yaw_rad));
  return q;
}

geometry_msgs::msg::Point point(const Eigen::Vector3d& p) {
  geometry_msgs::msg::Point m;
  m.x(p.x());
  m.y(p.y());
  m.z(p.z());
  return m;
}

// Newest valid loaned sample of one take (older ones in the batch are counted in *older, recycled
// ones in *overwritten), read in
// place: fn runs before the loan is returned. Realtime mode only: Reader::takeLoaned visits every
// sample, and the stage must plan exactly once per cycle, on the newest ESDF.
template <typename Message, typename Fn>
bool takeNewestLoaned(eprosima::fastdds::dds::DataReader* reader, std::uint64_t* older,
                      std::uint64_t* overwritten, Fn&& fn) {
  eprosima::fastdds::dds::LoanableSequence<Message> data;
  eprosima::fastdds::dds::SampleInfoSeq infos;
  if (reader->take(data, infos) != ReturnCode_t::RETCODE_OK) {
    return false;
  }
  using Index = eprosima::fastdds::dds::LoanableCollection::size_type;
  int newest = -1;
  for (Index i = 0; i < infos.length(); ++i) {
    // As Reader::takeLoaned: over data sharing the writer may have recycled the sample already.
    if (!infos[i].valid_data) continue;
    if (!reader->is_sample_valid(&data[i], &infos[i])) {
      ++*overwritten;
      continue;
    }
    if (newest >= 0) ++*older;
    newest = static_cast<int>(i);
  }
  if (newest >= 0) {
    const Index i = static_cast<Index>(newest);
    fn(data[i]);
    if (!reader->is_sample_valid(&data[i], &infos[i])) {
      ++*overwritten;  // recycled while it was read: the cycle's result is suspect
    }
  }
  reader->return_loan(data, infos);
  return newest >= 0;
}

}  // namespace

PlannerNode::PlannerNode(const mission::MissionConfigs& configs, const PlannerNodeOptions& options)
    : configs_(configs),
      options_(options),
      stage_(configs.planner, configs.loop.planner_stage, configs.trust) {
  // The operator clamps into its limits before publishing; anything outside the widest source
  // range (or the planner's own v_x bound) is malformed.
  accepted_limits_.max_forward_mps =
      std::max(accepted_limits_.max_forward_mps, configs.planner.max_operator_velocity_mps);
  // Before any TrustState: the estimator's initial state, as the batch loop starts with.
  last_trust_ = mission::TrustEstimator(configs.trust).snapshot();

  participant_ = std::make_unique<dds::Participant>(dds::ParticipantOptions::named("trustfly-planner"));
  trajectory_writer_ = std::make_unique<dds::Writer<trustfly_msgs::msg::TrajectoryPubSubType>>(
      *participant_, dds::topics::kTrajectory);
  status_writer_ = std::make_unique<dds::Writer<trustfly_msgs::msg::PlannerStatusPubSubType>>(
      *participant_, dds::topics::kPlannerStatus);
  path_writer_ = std::make_unique<dds::Writer<nav_msgs::msg::PathPubSubType>>(
      *participant_, dds::topics::kPlannedPath);
  candidates_writer_ =
      std::make_unique<dds::Writer<visualization_msgs::msg::MarkerArrayPubSubType>>(
          *participant_, dds::topics::kCandidatePaths);

  const std::uint64_t every = static_cast<std::uint64_t>(configs.loop.cycle_every_states);
  state_reader_ = std::make_unique<dds::Reader<trustfly_msgs::msg::VehicleStatePubSubType>>(
      *participant_, dds::topics::kVehicleState,
      [this, every](const VehicleStateMsg& m) {
        if (m.sequence_number() % every != 0) {
          return;  // between cycle ticks the planner has nothing to do
        }
        {
          std::lock_guard<std::mutex> lock(mutex_);
          states_.push_back(m);
          if (states_.size() > options_.max_queued_states) {
            states_.pop_front();
            std::lock_guard<std::mutex> c(counters_mutex_);
            ++counters_.state_skipped;
          }
        }
        cv_.notify_all();
      },
      "", dds::ReadMode::kLatest);
  operator_reader_ = std::make_unique<dds::Reader<trustfly_msgs::msg::OperatorInputPubSubType>>(
      *participant_, dds::topics::kOperatorInput,
      [this](const OperatorInputMsg& m) {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          inputs_[m.sequence_number()] = m;
          keepBounded(&inputs_);
        }
        cv_.notify_all();
      },
      "", dds::ReadMode::kLatest);
  trust_reader_ = std::make_unique<dds::Reader<trustfly_msgs::msg::TrustStatePubSubType>>(
      *participant_, dds::topics::kTrustState,
      [this](const TrustStateMsg& m) {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          trusts_[m.sequence_number()] = m;
          keepBounded(&trusts_);
        }
        cv_.notify_all();
      },
      "", dds::ReadMode::kLatest);
  esdf_reader_ = std::make_unique<dds::Reader<trustfly_msgs::msg::LocalEsdfPubSubType>>(
      *participant_, dds::topics::kLocalEsdf, dds::Reader<trustfly_msgs::msg::LocalEsdfPubSubType>::Callback{},
      "", dds::ReadMode::kLoaned);
}

PlannerNode::~PlannerNode() {
  stop();
  // Readers first: no callback may run into a half-destroyed node.
  esdf_reader_.reset();
  trust_reader_.reset();
  operator_reader_.reset();
  state_reader_.reset();
}

void PlannerNode::start() {
  thread_ = std::thread([this] {
    try {
      run();
    } catch (const std::exception& e) {
      failure_ = e.what();
      failed_.store(true);
    }
  });
}

void PlannerNode::stop() {
  stop_.store(true);
  cv_.notify_all();
  if (thread_.joinable()) {
    thread_.join();
  }
}

PlannerNodeCounters PlannerNode::counters() const {
  std::lock_guard<std::mutex> lock(counters_mutex_);
  PlannerNodeCounters c = counters_;
  c.esdf_overwritten = esdf_reader_->overwritten() + esdf_overwritten_.load();
  return c;
}

std::string PlannerNode::summary() const {
  const PlannerNodeCounters c = counters();
  std::ostringstream s;
  s << "cycles=" << c.cycles << " trajectories=" << c.trajectories << " statuses=" << c.statuses
    << " stale_esdf=" << c.stale_esdf << " no_trajectory=" << c.no_trajectory
    << " state_malformed=" << c.state_malformed << " state_skipped=" << c.state_skipped
    << " operator_rejected=" << c.operator_rejected << " operator_missing=" << c.operator_missing
    << " operator_stale=" << c.operator_stale
    << " trust_malformed=" << c.trust_malformed << " trust_missing=" << c.trust_missing
    << " esdf_malformed=" << c.esdf_malformed << " esdf_missing=" << c.esdf_missing
    << " esdf_dropped=" << c.esdf_dropped << " esdf_reused=" << c.esdf_reused
    << " esdf_overwritten=" << c.esdf_overwritten
    << " wait_timeouts=" << c.wait_timeouts << " state_stale=" << c.state_stale
    << " repeated_states=" << c.states_repeated << " republished=" << c.republished
    << " publish_failures=" << c.publish_failures;
  return s.str();
}

void PlannerNode::run() {
  while (!stop_.load()) {
    VehicleStateMsg msg;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_for(lock, std::chrono::duration<double>(kWaitSliceS),
                   [&] { return stop_.load() || !states_.empty(); });
      if (stop_.load()) {
        return;
      }
      if (states_.empty()) {
        continue;
      }
      if (!options_.lockstep && states_.size() > 1) {
        // Realtime: act on the newest cycle state; the backlog is late and dropped.
        std::lock_guard<std::mutex> c(counters_mutex_);
        counters_.state_skipped += states_.size() - 1;
        states_.erase(states_.begin(), states_.end() - 1);
      }
      msg = states_.front();
      states_.pop_front();
    }
    VehicleStateSample state;
    std::string why;
    if (!dds::fromMsg(msg, &state, &why)) {
      std::lock_guard<std::mutex> c(counters_mutex_);
      ++counters_.state_malformed;
      continue;
    }
    if (last_status_ && state.sequence <= last_status_->planned_from_sequence()) {
      if (state.sequence == last_status_->planned_from_sequence() && msg == last_state_msg_) {
        republishLast();
        continue;
      }
      if (options_.lockstep) {
        // An older tick than the one planned last: its cycle is over (lockstep plans every
        // tick once, in order); planning it again would wait for inputs nobody re-sends.
        std::lock_guard<std::mutex> c(counters_mutex_);
        ++counters_.state_stale;
        continue;
      }
    }
    current_state_msg_ = msg;
    cycle(state);
  }
}

void PlannerNode::republishLast() {
  // The cycle tick planned last, again and unchanged: a restarted sim resending the tick it had
  // not committed (docs/loop.md "Restarts in lockstep"). Planning it a second time would advance
  // the stage (current plan, warm start, trust prediction) past the uninterrupted flight; the
  // sim needs exactly what it got before, so Trajectory(n) and PlannerStatus(n) are re-sent.
  if (repeat_logs_++ < kMaxRepeatLogs) {
    std::fprintf(stderr, "trustfly-planner: VehicleState(%llu) repeated (a restarted sim): "
                         "%sPlannerStatus re-published\n",
                 static_cast<unsigned long long>(last_status_->planned_from_sequence()),
                 last_trajectory_ ? "Trajectory and " : "");
  }
  bool ok = true;
  if (last_trajectory_) ok = trajectory_writer_->write(*last_trajectory_) && ok;
  ok = status_writer_->write(*last_status_) && ok;
  std::lock_guard<std::mutex> c(counters_mutex_);
  ++counters_.states_repeated;
  ++counters_.republished;
  counters_.publish_failures += ok ? 0 : 1;
}

template <typename Map>
bool PlannerNode::waitKeyed(Map& map, std::uint64_t n, const char* what) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(options_.wait_timeout_s);
  std::unique_lock<std::mutex> lock(mutex_);
  while (map.find(n) == map.end()) {
    if (stop_.load()) {
      return false;
    }
    if (Clock::now() >= deadline) {
      lock.unlock();
      std::fprintf(stderr, "trustfly-planner: no %s for tick %llu after %.1f s, proceeding\n", what,
                   static_cast<unsigned long long>(n), options_.wait_timeout_s);
      std::lock_guard<std::mutex> c(counters_mutex_);
      ++counters_.wait_timeouts;
      return false;
    }
    cv_.wait_for(lock, std::chrono::duration<double>(kWaitSliceS));
  }
  return true;
}

PlannerNode::CommandUsed PlannerNode::selectCommand(std::uint64_t n) {
  std::optional<OperatorInputMsg> m;
  if (options_.lockstep) {
    if (waitKeyed(inputs_, n, "OperatorInput")) {
      std::lock_guard<std::mutex> lock(mutex_);
      m = inputs_.at(n);
      inputs_.erase(inputs_.begin(), inputs_.upper_bound(n));
    }
  } else {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!inputs_.empty()) {
      m = inputs_.rbegin()->second;  // newest by sequence
      inputs_.erase(inputs_.begin(), std::prev(inputs_.end()));
      const double age_s = (static_cast<double>(n) - static_cast<double>(m->sequence_number())) *
                           configs_.loop.state_period_s;
      if (age_s > options_.operator_timeout_s) {
        m.reset();  // the operator answered no state for a while: centred stick, not its last
        std::lock_guard<std::mutex> c(counters_mutex_);
        ++counters_.operator_stale;
      }
    }
  }
  if (!m) {
    // Missing input: the stick is centred (lockstep timeout; realtime before the first input).
    std::lock_guard<std::mutex> c(counters_mutex_);
    ++counters_.operator_missing;
    CommandUsed centred;
    centred.input_count = last_command_.input_count;
    last_command_ = centred;
    return last_command_;
  }
  const double vx = m->forward_velocity_mps(), w = m->yaw_rate_radps(), vz = m->vertical_velocity_mps();
  const dds::OperatorInputLimits limits{accepted_limits_.min_forward_mps,
                                        accepted_limits_.max_forward_mps,
                                        accepted_limits_.max_yaw_rate_radps,
                                        accepted_limits_.max_vertical_mps};
  if (!dds::validateOperatorInput(*m, limits, nullptr)) {
    std::lock_guard<std::mutex> c(counters_mutex_);
    ++counters_.operator_rejected;
    return last_command_;  // rejected: the previous command holds
  }
  last_command_.command.forward_velocity_mps = vx;
  last_command_.command.yaw_rate_radps = w;
  last_command_.command.vertical_velocity_mps = vz;
  last_command_.input_count = m->input_count();
  return last_command_;
}

mission::TrustSnapshot PlannerNode::selectTrust(std::uint64_t n) {
  std::optional<TrustStateMsg> m;
  if (options_.lockstep) {
    if (waitKeyed(trusts_, n, "TrustState")) {
      std::lock_guard<std::mutex> lock(mutex_);
      m = trusts_.at(n);
      trusts_.erase(trusts_.begin(), trusts_.upper_bound(n));
    }
  } else {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!trusts_.empty()) {
      m = trusts_.rbegin()->second;
    }
  }
  if (!m) {
    std::lock_guard<std::mutex> c(counters_mutex_);
    ++counters_.trust_missing;
    return last_trust_;  // missing trust: the previous snapshot
  }
  const auto& safety = m->safety_since_update();
  const auto& visibility = m->visibility_since_update();
  const double stamp_s = dds::timeFromMsg(m->stamp());
  const std::size_t window = static_cast<std::size_t>(
      std::max(0, std::min(trust::kMaxWindowSamples, configs_.trust.window_samples)));
  if (!dds::validateTrustState(*m, window, nullptr)) {
    std::lock_guard<std::mutex> c(counters_mutex_);
    ++counters_.trust_malformed;
    return last_trust_;
  }
  mission::TrustSnapshot s;
  s.stamp_s = stamp_s;
  s.sequence = m->sequence_number();
  s.k = static_cast<int>(m->k());
  s.is_update = m->is_update();
  s.trust = m->trust();
  s.safety = m->safety();
  s.visibility = m->visibility();
  s.performance_safety = m->performance_safety();
  s.performance_visibility = m->performance_visibility();
  s.performance = m->performance();
  s.capability = m->capability();
  s.alpha_star = m->alpha_star();
  s.skipped_samples = m->skipped_samples();
  s.since_update_count = static_cast<int>(safety.size());
  std::copy(safety.begin(), safety.end(), s.safety_since_update.begin());
  std::copy(visibility.begin(), visibility.end(), s.visibility_since_update.begin());
  last_trust_ = s;
  return s;
}

bool PlannerNode::validEsdf(const LocalEsdfMsg& m, EsdfView* view) const {
  // The one LocalEsdf validator (common/dds convert), shared with trustfly-trust.
  return dds::validateLocalEsdf(m, nullptr) && bindEsdf(m, view);
}

bool PlannerNode::bindEsdf(const LocalEsdfMsg& m, EsdfView* view) {
  const Eigen::Vector3d origin(m.origin_x_m(), m.origin_y_m(), m.origin_z_m());
  const Eigen::Vector3i size(static_cast<int>(m.size_x()), static_cast<int>(m.size_y()),
                             static_cast<int>(m.size_z()));
  return view->reset(m.distance_m().data(), size, origin, m.resolution_m());
}

void PlannerNode::cycle(const VehicleStateSample& state) {
  const std::uint64_t n = state.sequence;
  // The batch order (mission.cpp): ESDF and trust of tick n exist before the pilot's command;
  // the planner needs all of them, so the order of the waits does not matter.
  const CommandUsed command = selectCommand(n);
  const mission::TrustSnapshot trust = selectTrust(n);
  planAndPublish(state, command, trust);
}

void PlannerNode::planAndPublish(const VehicleStateSample& state, const CommandUsed& command,
                                 const mission::TrustSnapshot& trust) {
  const std::uint64_t n = state.sequence;
  bool planned = false;
  if (options_.lockstep) {
    // Wait for LocalEsdf(n); plan inside the take so the loaned sample outlives the view.
    const auto deadline = Clock::now() + std::chrono::duration<double>(options_.wait_timeout_s);
    bool timed_out = false;
    bool overtaken = false;  // a later tick's ESDF came: LocalEsdf(n) will not (one writer)
    if (held_esdf_ && held_esdf_->sequence_number() < n) {
      held_esdf_.reset();  // its tick was skipped
      std::lock_guard<std::mutex> c(counters_mutex_);
      ++counters_.esdf_dropped;
    }
    if (held_esdf_ && held_esdf_->sequence_number() == n) {
      planWith(state, command, trust, held_esdf_.get());  // kept from an earlier wait (a copy)
      held_esdf_.reset();
      planned = true;
    }
    while (!planned && !overtaken && !stop_.load()) {
      const std::uint64_t seen = esdf_reader_->received();
      // One sample per take: once LocalEsdf(n) is planned with, the next tick's ESDF (which
      // perception may publish as soon as the sim got PlannerStatus(n), i.e. while this loan
      // is still open) stays in the reader for cycle n + 1.
      bool took = true;
      while (!planned && took) took = esdf_reader_->takeOneLoaned([&](const LocalEsdfMsg& m) {
        EsdfView view;
        if (!validEsdf(m, &view)) {
          std::lock_guard<std::mutex> c(counters_mutex_);
          ++counters_.esdf_malformed;
          return;
        }
        if (m.sequence_number() > n) {
          // After a lost or repeated tick (e.g. a restarted sim): keep it for its own cycle,
          // copied (the loan ends here), instead of dropping it and timing out there too.
          if (!held_esdf_) held_esdf_ = std::make_unique<LocalEsdfMsg>();
          *held_esdf_ = m;
          overtaken = true;
          return;
        }
        if (m.sequence_number() < n) {
          std::lock_guard<std::mutex> c(counters_mutex_);
          ++counters_.esdf_dropped;  // an older tick's window
          return;
        }
        planWith(state, command, trust, &m);
        planned = true;
      });
      if (planned || overtaken) break;
      if (Clock::now() >= deadline) {
        timed_out = true;
        break;
      }
      esdf_reader_->waitForData(seen, kWaitSliceS);
    }
    if (stop_.load() && !planned) {
      return;
    }
    if (timed_out) {
      std::fprintf(stderr, "trustfly-planner: no LocalEsdf for tick %llu after %.1f s, proceeding\n",
                   static_cast<unsigned long long>(n), options_.wait_timeout_s);
      std::lock_guard<std::mutex> c(counters_mutex_);
      ++counters_.wait_timeouts;
    }
  } else {
    std::uint64_t older = 0, overwritten = 0;
    takeNewestLoaned<LocalEsdfMsg>(esdf_reader_->raw(), &older, &overwritten,
                                   [&](const LocalEsdfMsg& m) {
      EsdfView view;
      if (!validEsdf(m, &view)) {
        std::lock_guard<std::mutex> c(counters_mutex_);
        ++counters_.esdf_malformed;
        return;
      }
      planWith(state, command, trust, &m);
      planned = true;
      // Kept (copied after publishing, so off the latency path) for a cycle whose state
      // arrives before the next window: the stage then judges its age by stamps
      // (max_esdf_age_s) instead of refusing for want of a sample.
      if (!held_esdf_) held_esdf_ = std::make_unique<LocalEsdfMsg>();
      *held_esdf_ = m;
    });
    esdf_overwritten_.fetch_add(overwritten);
    std::lock_guard<std::mutex> c(counters_mutex_);
    counters_.esdf_dropped += older;
  }
  if (!planned && !options_.lockstep && held_esdf_) {
    {
      std::lock_guard<std::mutex> c(counters_mutex_);
      ++counters_.esdf_reused;
    }
    planWith(state, command, trust, held_esdf_.get());
    planned = true;
  }
  if (!planned) {
    {
      std::lock_guard<std::mutex> c(counters_mutex_);
      ++counters_.esdf_missing;
    }
    planWith(state, command, trust, nullptr);  // the stage refuses: RESULT_STALE_ESDF
  }
}

void PlannerNode::planWith(const VehicleStateSample& state, const CommandUsed& command,
                           const mission::TrustSnapshot& trust, const LocalEsdfMsg* esdf) {
  EsdfView view;
  const DistanceField* field = nullptr;
  double esdf_stamp_s = 0.0;
  if (esdf != nullptr && bindEsdf(*esdf, &view)) {  // validated by the caller
    field = &view;
    esdf_stamp_s = dds::timeFromMsg(esdf->stamp());
  }
  const mission::CycleOutput& out =
      stage_.cycle(state.time_s, state, field, esdf_stamp_s, command.command, trust);
  publish(state, command, trust, out);
  // Candidates come from the tree of this cycle: publish while it is current.
  if (field != nullptr && options_.candidate_every_cycles > 0 &&
      cycle_index_ % static_cast<std::uint64_t>(options_.candidate_every_cycles) == 0) {
    publishCandidates(state.time_s);
  }
  ++cycle_index_;
}

void PlannerNode::publish(const VehicleStateSample& state, const CommandUsed& command,
                          const mission::TrustSnapshot& trust, const mission::CycleOutput& out) {
  const std::uint64_t n = state.sequence;
  bool write_ok = true;
  last_trajectory_.reset();
  if (out.has_trajectory) {
    trustfly_msgs::msg::Trajectory& traj = last_trajectory_.emplace();
    dds::toMsg(out.trajectory, trajectoryKind(out.result), cycle_index_, n, state.time_s, &traj);
    write_ok = trajectory_writer_->write(traj) && write_ok;
  }
  const planner::PlannerStatus& s = out.status;
  trustfly_msgs::msg::PlannerStatus m;
  m.stamp(dds::timeToMsg(state.time_s));
  m.sequence_number(cycle_index_);
  m.planned_from_sequence(n);
  m.result(static_cast<std::uint8_t>(out.result));
  m.message(eprosima::fastrtps::fixed_string<256>(s.message.substr(0, 255).c_str()));
  m.tree_ms(s.tree_ms);
  m.selection_ms(s.selection_ms);
  m.optimisation_ms(s.optimization_ms);
  m.total_ms(s.total_ms);
  m.tree_size(static_cast<std::uint32_t>(std::max(0, s.tree_nodes)));
  m.candidates(static_cast<std::uint32_t>(std::max(0, s.candidates)));
  m.cost_frechet_current(s.frechet_current_m);
  m.cost_frechet_human(s.frechet_human_m);
  m.predicted_trust(s.predicted_trust);
  m.trust_used(trust.trust);
  m.lambda_t(s.lambda_time);
  m.lambda_o(s.lambda_obstacle);
  m.stale_esdf_count(out.stale_esdf_count);
  m.command_forward_velocity_mps(command.command.forward_velocity_mps);
  m.command_yaw_rate_radps(command.command.yaw_rate_radps);
  m.command_vertical_velocity_mps(command.command.vertical_velocity_mps);
  m.input_count(command.input_count);
  // Diagnostics of how trust acted (mission::cycleDiagnostics reads the same from the core).
  m.safety_distance_m(s.safety_distance_m);
  m.trust_spread(s.trust_spread);
  m.trust_decided(s.trust_decided);
  m.selected(s.selected_node > 0);
  // Optimiser samples only when it ran this cycle (its terms are zero otherwise).
  const auto samples = [&s](int count) {
    return s.optimized ? static_cast<std::uint32_t>(std::max(0, count)) : 0u;
  };
  m.optimizer_samples(samples(s.optimizer_terms.samples));
  m.obstacle_active_samples(samples(s.optimizer_terms.obstacle_active_samples));
  write_ok = status_writer_->write(m) && write_ok;
  last_status_ = m;  // what a repeat of tick n gets again (republishLast)
  last_state_msg_ = current_state_msg_;
  {
    std::lock_guard<std::mutex> c(counters_mutex_);
    ++counters_.cycles;
    ++counters_.statuses;
    counters_.trajectories += out.has_trajectory ? 1 : 0;
    counters_.stale_esdf += out.result == mission::CycleResult::kStaleEsdf ? 1 : 0;
    counters_.no_trajectory += out.result == mission::CycleResult::kNoTrajectory ? 1 : 0;
    counters_.publish_failures += write_ok ? 0 : 1;
  }
  if (out.has_trajectory) {
    publishPath(out.trajectory, state.time_s);
  }
}

void PlannerNode::publishPath(const Trajectory& trajectory, double stamp_s) {
  nav_msgs::msg::Path path;
  path.header().stamp(dds::timeToMsg(stamp_s));
  path.header().frame_id("map");
  const double t0 = trajectory.startTime(), t1 = trajectory.endTime();
  const double dt = options_.path_sample_dt_s;
  const int count = static_cast<int>(std::floor((t1 - t0) / dt + 1e-9)) + 1;
  auto& poses = path.poses();
  poses.reserve(static_cast<std::size_t>(count) + 1);
  auto add = [&](double t) {
    const std::optional<FlatOutput> f = trajectory.flatOutputClamped(t);
    if (!f || !f->position_W.allFinite()) return;
    geometry_msgs::msg::PoseStamped p;
    p.header().stamp(dds::timeToMsg(t));
    p.header().frame_id("map");
    p.pose().position(point(f->position_W));
    const Eigen::Vector3d& v = f->velocity_W;
    p.pose().orientation(yawQuaternion(std::hypot(v.x(), v.y()) > 1e-3 ? std::atan2(v.y(), v.x()) : 0.0));
    poses.push_back(std::move(p));
  };
  for (int i = 0; i < count; ++i) add(t0 + dt * i);
  if (t0 + dt * (count - 1) < t1 - 1e-9) add(t1);
  if (!path_writer_->write(path)) {
    std::lock_guard<std::mutex> c(counters_mutex_);
    ++counters_.publish_failures;
  }
}

void PlannerNode::publishCandidates(double stamp_s) {
  const planner::PrimitiveTree& tree = stage_.planner().tree();
  const std::vector<planner::TreeNode>& nodes = tree.nodes();
  const std::vector<double>& costs = stage_.planner().lastSelectionCosts();
  // The best candidates by selection cost (eq. 25), else the first ones built.
  std::vector<int> order;
  for (int i = 1; i < static_cast<int>(nodes.size()); ++i) order.push_back(i);
  auto cost = [&](int i) {
    return static_cast<std::size_t>(i) < costs.size() ? costs[static_cast<std::size_t>(i)]
                                                       : std::numeric_limits<double>::infinity();
  };
  const std::size_t keep =
      std::min(order.size(), static_cast<std::size_t>(std::max(0, options_.max_candidate_paths)));
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep), order.end(),
                    [&](int a, int b) { return cost(a) < cost(b) || (cost(a) == cost(b) && a < b); });
  order.resize(keep);

  visualization_msgs::msg::MarkerArray array;
  visualization_msgs::msg::Marker clear;
  clear.header().stamp(dds::timeToMsg(stamp_s));
  clear.header().frame_id("map");
  clear.ns("candidates");
  clear.action(visualization_msgs::msg::Marker_Constants::DELETEALL);
  array.markers().push_back(clear);
  std::vector<int> chain;
  int id = 0;
  for (int node : order) {
    tree.chainTo(node, &chain);
    visualization_msgs::msg::Marker m;
    m.header().stamp(dds::timeToMsg(stamp_s));
    m.header().frame_id("map");
    m.ns("candidates");
    m.id(id++);
    m.type(visualization_msgs::msg::Marker_Constants::LINE_STRIP);
    m.action(visualization_msgs::msg::Marker_Constants::ADD);
    m.pose().orientation().w(1.0);
    m.scale().x(0.02);
    m.color().r(0.2f);
    m.color().g(0.6f);
    m.color().b(1.0f);
    m.color().a(0.6f);
    for (std::size_t c = 0; c < chain.size(); ++c) {
      const planner::TreeNode& piece = nodes[static_cast<std::size_t>(chain[c])];
      const double dt = options_.path_sample_dt_s;
      const int steps = std::max(1, static_cast<int>(std::ceil(piece.duration_s / dt)));
      for (int k = (c == 0 ? 0 : 1); k <= steps; ++k) {
        const double tau = std::min(piece.duration_s, k * dt);
        const Eigen::Vector3d p = evaluatePiece(piece.coeffs_W, tau, 0);
        if (p.allFinite()) m.points().push_back(point(p));
      }
    }
    array.markers().push_back(std::move(m));
  }
  if (!candidates_writer_->write(array)) {
    std::lock_guard<std::mutex> c(counters_mutex_);
    ++counters_.publish_failures;
  }
}

}  // namespace trustfly::planner_node
