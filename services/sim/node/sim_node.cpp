#include "sim_node.hpp"

#include "trustfly/dds/convert.hpp"
#include "trustfly/simulator/forest_generator.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <thread>

namespace trustfly::sim {

namespace {

using trustfly_msgs::msg::PlannerStatus_Constants::RESULT_FALLBACK_BRAKE;
using trustfly_msgs::msg::PlannerStatus_Constants::RESULT_FALLBACK_PRIMITIVE;
using trustfly_msgs::msg::PlannerStatus_Constants::RESULT_NO_STATE;
using trustfly_msgs::msg::PlannerStatus_Constants::RESULT_STALE_ESDF;
using trustfly_msgs::msg::PlannerStatus_Constants::RESULT_OK;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInboxPollS = 0.05;  // wall s: how often a wait looks at the stop flag

// A status says a trajectory was published for its cycle (docs/loop.md step 5).
bool announcesTrajectory(std::uint8_t result) {
  return result == RESULT_OK || result == RESULT_FALLBACK_PRIMITIVE ||
         result == RESULT_FALLBACK_BRAKE;
}

// Empty when the status can be recorded; else why not (dds::validatePlannerStatus).
std::string statusProblem(const trustfly_msgs::msg::PlannerStatus& s) {
  std::string why;
  return dds::validatePlannerStatus(s, &why) ? std::string() : why;
}

bool makeDirs(const std::string& path) {
  std::string partial;
  for (size_t i = 0; i <= path.size(); ++i) {
    if (i == path.size() || path[i] == '/') {
      if (!partial.empty()) mkdir(partial.c_str(), 0755);
    }
    if (i < path.size()) partial += path[i];
  }
  struct stat st {};
  return stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

CycleStatus cycleStatusOf(const trustfly_msgs::msg::PlannerStatus& s) {
  CycleStatus c;
  c.trust_used = s.trust_used();
  c.input_count = s.input_count();
  c.command = {s.command_forward_velocity_mps(), s.command_yaw_rate_radps(),
               s.command_vertical_velocity_mps()};
  c.lambda_t = s.lambda_t();
  c.lambda_o = s.lambda_o();
  c.total_ms = s.total_ms();
  return c;
}

void setPoint(geometry_msgs::msg::Point* p, const Eigen::Vector3d& v) {
  p->x(v.x());
  p->y(v.y());
  p->z(v.z());
}
void setVector(geometry_msgs::msg::Vector3* p, const Eigen::Vector3d& v) {
  p->x(v.x());
  p->y(v.y());
  p->z(v.z());
}
void setQuaternion(geometry_msgs::msg::Quaternion* q, const Eigen::Quaterniond& r) {
  q->x(r.x());
  q->y(r.y());
  q->z(r.z());
  q->w(r.w());
}

}  // namespace

std::string SimCounters::line() const {
  std::ostringstream s;
  s << "trustfly-sim: state_ticks=" << state_ticks << " cycle_ticks=" << cycle_ticks
    << " clouds=" << clouds_published << " cloud_loan_failures=" << cloud_loan_failures
    << " cloud_points_truncated=" << cloud_points_truncated
    << " statuses=" << statuses_received << " statuses_malformed=" << statuses_malformed
    << " statuses_late=" << statuses_late << " status_wait_timeouts=" << status_wait_timeouts
    << " trust_states=" << trust_states_received
    << " trust_states_malformed=" << trust_states_malformed
    << " trust_wait_timeouts=" << trust_wait_timeouts
    << " trajectories=" << trajectories_received << " trajectories_applied=" << trajectories_applied
    << " trajectories_rejected=" << trajectories_rejected
    << " trajectories_unused=" << trajectories_unused
    << " trajectory_wait_timeouts=" << trajectory_wait_timeouts
    << " collision_events=" << collision_events << " watchdog_brakes=" << watchdog_brakes
    << " resumed_at_tick=" << resumed_at_tick
    << " checkpoint_commits=" << checkpoint_commits;
  return s.str();
}

SimNode::SimNode(const mission::MissionConfigs& configs, const SimNodeOptions& options)
    : configs_(configs),
      options_(options),
      world_(simulator::generateForest(simulator::parseDensity(options.id.forest), options.id.seed)),
      sim_(configs.simulator, world_),
      recorder_(world_.length_m) {
  if (!(options_.speed_factor > 0.0) || !std::isfinite(options_.speed_factor)) {
    throw std::invalid_argument("speed factor must be a finite number > 0");
  }
  // As the batch loop: lambda_o_coverage is relative to Lambda_o of a trust-aware planner.
  if (mission::parseMethod(options_.id.method) == planner::PlannerMode::kTrustAware) {
    recorder_.setLambdaObstacleSpan(configs_.planner.trust_weights.obstacle_weight_gain);
  }
  trust_window_ = static_cast<std::size_t>(
      std::max(0, std::min(trust::kMaxWindowSamples, configs_.trust.window_samples)));
  sim_.setTrackMinClearance(true);
  steps_per_state_ =
      std::max(1, static_cast<int>(std::lround(configs_.loop.state_period_s / sim_.stepSize())));
  timeout_s_ = options_.timeout_s > 0.0 ? options_.timeout_s : configs_.loop.timeout_s;

  participant_ = std::make_unique<dds::Participant>(dds::ParticipantOptions::named("trustfly-sim"));
  dds::Participant& p = *participant_;
  world_writer_ = std::make_unique<decltype(world_writer_)::element_type>(p, dds::topics::kWorld);
  markers_writer_ =
      std::make_unique<decltype(markers_writer_)::element_type>(p, dds::topics::kForestMarkers);
  cloud_writer_ = std::make_unique<decltype(cloud_writer_)::element_type>(p, dds::topics::kDepthCloud);
  state_writer_ =
      std::make_unique<decltype(state_writer_)::element_type>(p, dds::topics::kVehicleState);
  clock_writer_ = std::make_unique<decltype(clock_writer_)::element_type>(p, dds::topics::kClock);
  odom_writer_ = std::make_unique<decltype(odom_writer_)::element_type>(p, dds::topics::kOdom);
  tf_writer_ = std::make_unique<decltype(tf_writer_)::element_type>(p, dds::topics::kTf);
  collision_writer_ =
      std::make_unique<decltype(collision_writer_)::element_type>(p, dds::topics::kCollision);
  // The listeners only copy the sample into the inbox (validation runs on the node's thread).
  status_reader_ = std::make_unique<decltype(status_reader_)::element_type>(
      p, dds::topics::kPlannerStatus, [this](const StatusMsg& m) {
        {
          std::lock_guard<std::mutex> lock(inbox_.mutex);
          inbox_.statuses.push_back(m);
        }
        inbox_.cv.notify_all();
      });
  trajectory_reader_ = std::make_unique<decltype(trajectory_reader_)::element_type>(
      p, dds::topics::kTrajectory, [this](const TrajectoryMsg& m) {
        {
          std::lock_guard<std::mutex> lock(inbox_.mutex);
          inbox_.trajectories.push_back(m);
        }
        inbox_.cv.notify_all();
      });
  // TrustState: only for the diagnostics (trust factors); the flight does not depend on it.
  trust_reader_ = std::make_unique<decltype(trust_reader_)::element_type>(
      p, dds::topics::kTrustState, [this](const TrustMsg& m) {
        {
          std::lock_guard<std::mutex> lock(inbox_.mutex);
          inbox_.trusts.push_back(m);
        }
        inbox_.cv.notify_all();
      });

  odom_msg_.header().frame_id("map");
  odom_msg_.child_frame_id("base_link");
  tf_msg_.transforms().resize(1);
  tf_msg_.transforms()[0].header().frame_id("map");
  tf_msg_.transforms()[0].child_frame_id("base_link");
  publishWorld();
}

SimNode::~SimNode() {
  // Readers first: their listeners capture `this`.
  status_reader_.reset();
  trajectory_reader_.reset();
  trust_reader_.reset();
}

SimNode::TrustFactors SimNode::trustFactorsOf(const TrustMsg& m) {
  const bool has_sample = m.k() > 0 || !m.safety_since_update().empty();
  const bool has_update = m.k() > 0;
  return TrustFactors{has_sample ? m.safety() : kNaN, has_sample ? m.visibility() : kNaN,
                      has_update ? m.performance() : kNaN, has_update ? m.capability() : kNaN};
}

mission::CycleDiagnostics SimNode::diagnosticsOf(const TrustFactors* trust,
                                                 const StatusMsg* status) {
  // mission::cycleDiagnostics (stages.cpp) on the values the messages carry.
  mission::CycleDiagnostics d;
  if (trust != nullptr) {
    d.safety = trust->safety;
    d.visibility = trust->visibility;
    d.performance = trust->performance;
    d.capability = trust->capability;
  }
  if (status == nullptr) return d;
  d.planned = status->result() != RESULT_STALE_ESDF && status->result() != RESULT_NO_STATE;
  if (!d.planned) return d;
  const auto count = [](std::uint32_t v) {
    return static_cast<int>(std::min<std::uint32_t>(v, std::numeric_limits<int>::max()));
  };
  d.lambda_t = status->lambda_t();
  d.lambda_o = status->lambda_o();
  d.safety_distance_m = status->safety_distance_m();
  d.trust_spread = status->trust_spread();
  d.selected = status->selected();
  d.trust_decided = status->trust_decided();
  d.intent_distance_m = status->selected() ? status->cost_frechet_human() : kNaN;
  d.optimizer_samples = count(status->optimizer_samples());
  d.obstacle_active_samples = count(status->obstacle_active_samples());
  return d;
}

void SimNode::publishWorld() {
  trustfly_msgs::msg::ForestWorld w;
  w.seed(world_.seed);
  w.density(options_.id.forest);
  w.length_m(world_.length_m);
  w.width_m(world_.width_m);
  w.height_m(world_.height_m);
  w.min_altitude_m(world_.min_altitude_m);
  w.max_altitude_m(world_.max_altitude_m);
  visualization_msgs::msg::MarkerArray markers;
  for (size_t i = 0; i < world_.trees.size(); ++i) {
    const Tree& t = world_.trees[i];
    trustfly_msgs::msg::Tree tm;
    tm.x_m(t.x_m);
    tm.y_m(t.y_m);
    tm.radius_m(t.radius_m);
    tm.height_m(t.height_m);
    w.trees().push_back(tm);

    visualization_msgs::msg::Marker m;
    m.header().frame_id("map");
    m.ns("forest");
    m.id(static_cast<int32_t>(i));
    m.type(visualization_msgs::msg::Marker_Constants::CYLINDER);
    m.action(visualization_msgs::msg::Marker_Constants::ADD);
    setPoint(&m.pose().position(), {t.x_m, t.y_m, 0.5 * t.height_m});  // cylinder centre
    m.pose().orientation().w(1.0);
    setVector(&m.scale(), {2.0 * t.radius_m, 2.0 * t.radius_m, t.height_m});
    m.color().r(0.45f);
    m.color().g(0.32f);
    m.color().b(0.18f);
    m.color().a(1.0f);
    markers.markers().push_back(m);
  }
  world_writer_->write(w);
  markers_writer_->write(markers);
}

bool SimNode::waitForSubscribers(const std::atomic<bool>& stop) {
  const size_t k = static_cast<size_t>(std::max(0, options_.wait_subscribers));
  if (k == 0) return true;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(options_.wait_subscribers_timeout_s);
  while (!stop.load()) {
    // Perception's cloud reader too: a cloud published before it matched would be lost to it
    // (volatile), and in lockstep the whole loop would then wait out a timeout.
    if (state_writer_->matched() >= k && cloud_writer_->matched() >= 1 &&
        trajectory_reader_->matched() >= 1 && status_reader_->matched() >= 1) {
      // Each side of a DDS match sees it at its own time, and the services also match each
      // other (operator -> planner, trust -> planner, ...): a settle time keeps the volatile
      // samples of tick 0 from reaching a reader that is not matched yet.
      std::this_thread::sleep_for(std::chrono::milliseconds(1000));
      return true;
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      char wall[32];
      std::snprintf(wall, sizeof(wall), "%.0f", options_.wait_subscribers_timeout_s);
      failure_ = std::string("after ") + wall + " s: " +
                 std::to_string(state_writer_->matched()) + " of " + std::to_string(k) +
                 " VehicleState subscribers, " + std::to_string(cloud_writer_->matched()) +
                 " PointCloud subscribers, " + std::to_string(trajectory_reader_->matched()) +
                 " Trajectory and " + std::to_string(status_reader_->matched()) +
                 " PlannerStatus publishers matched (need 1 each)";
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;  // stopped: run() sees the flag
}

void SimNode::publishCloud(std::uint64_t n) {
  sim_.captureDepth(&frame_);
  trustfly_msgs::msg::PointCloud* m = cloud_writer_->loan();
  if (m == nullptr) {
    ++counters_.cloud_loan_failures;
    return;
  }
  // Loaned memory is not zeroed: every field the readers use is written.
  const size_t capacity = trustfly_msgs::msg::PointCloud_Constants::CAPACITY;
  const size_t count = std::min(frame_.points_W.size(), capacity);
  counters_.cloud_points_truncated += frame_.points_W.size() - count;
  float* out = m->points_m().data();
  for (size_t i = 0; i < count; ++i) {
    out[3 * i + 0] = frame_.points_W[i].x();
    out[3 * i + 1] = frame_.points_W[i].y();
    out[3 * i + 2] = frame_.points_W[i].z();
  }
  m->sensor_position_m({frame_.position_W.x(), frame_.position_W.y(), frame_.position_W.z()});
  m->sensor_orientation_xyzw({frame_.orientation_WC.x(), frame_.orientation_WC.y(),
                              frame_.orientation_WC.z(), frame_.orientation_WC.w()});
  m->stamp(dds::timeToMsg(frame_.time_s));
  m->sequence_number(n);
  m->point_count(static_cast<uint32_t>(count));
  m->reserved(0);
  if (cloud_writer_->publish(m)) {
    ++counters_.clouds_published;
  } else {
    ++counters_.cloud_loan_failures;
  }
}

void SimNode::publishState(const VehicleStateSample& state) {
  const builtin_interfaces::msg::Time stamp = dds::timeToMsg(state.time_s);
  dds::toMsg(state, &state_msg_);
  state_writer_->write(state_msg_);
  published_time_s_.store(state.time_s);

  rosgraph_msgs::msg::Clock clock;
  clock.clock(stamp);
  clock_writer_->write(clock);

  // ROS conventions: pose in map, twist in the child frame (base_link).
  odom_msg_.header().stamp(stamp);
  setPoint(&odom_msg_.pose().pose().position(), state.position_W);
  setQuaternion(&odom_msg_.pose().pose().orientation(), state.attitude_WB);
  setVector(&odom_msg_.twist().twist().linear(), state.attitude_WB.conjugate() * state.velocity_W);
  setVector(&odom_msg_.twist().twist().angular(), state.body_rates_B);
  odom_writer_->write(odom_msg_);

  geometry_msgs::msg::TransformStamped& tf = tf_msg_.transforms()[0];
  tf.header().stamp(stamp);
  setVector(&tf.transform().translation(), state.position_W);
  setQuaternion(&tf.transform().rotation(), state.attitude_WB);
  tf_writer_->write(tf_msg_);
}

void SimNode::publishCollisions() {
  for (const simulator::CollisionEvent& e : sim_.takeCollisionEvents()) {
    ++counters_.collision_events;
    trustfly_msgs::msg::CollisionEvent m;
    m.stamp(dds::timeToMsg(e.time_s));
    m.sequence_number(counters_.collision_events);
    setPoint(&m.position(), e.position_W);
    m.tree_index(e.tree_index);
    collision_writer_->write(m);
  }
}

void SimNode::drainInbox() {
  std::deque<StatusMsg> statuses;
  std::deque<TrajectoryMsg> trajectories;
  std::deque<TrustMsg> trusts;
  {
    std::lock_guard<std::mutex> lock(inbox_.mutex);
    statuses.swap(inbox_.statuses);
    trajectories.swap(inbox_.trajectories);
    trusts.swap(inbox_.trusts);
  }
  for (const TrustMsg& m : trusts) {
    ++counters_.trust_states_received;
    std::string why;
    if (!dds::validateTrustState(m, trust_window_, &why)) {
      ++counters_.trust_states_malformed;
      if (logged_reasons_.insert(why).second) {
        std::fprintf(stderr, "trustfly-sim: dropped a trust state (sequence %llu): %s\n",
                     static_cast<unsigned long long>(m.sequence_number()), why.c_str());
      }
      continue;
    }
    const std::uint64_t key = m.sequence_number();
    const TrustFactors factors = trustFactorsOf(m);
    if (!newest_trust_ || key >= newest_trust_->first) newest_trust_.emplace(key, factors);
    if (options_.lockstep && key >= given_up_before_) trusts_[key] = factors;
  }
  for (StatusMsg& s : statuses) {
    ++counters_.statuses_received;
    const std::string why = statusProblem(s);
    if (!why.empty()) {
      ++counters_.statuses_malformed;
      if (logged_reasons_.insert(why).second) {
        std::fprintf(stderr, "trustfly-sim: dropped a planner status (planned_from_sequence %llu): %s\n",
                     static_cast<unsigned long long>(s.planned_from_sequence()), why.c_str());
      }
      continue;
    }
    // The planner is alive (even if this one is late) and planning: a STALE_ESDF status says it
    // cannot plan, so for the watchdog it counts as silence. Otherwise the vehicle would fly its
    // last plan out to the end, at speed, while the map is gone (seen: a contact 1.8 s into an
    // ESDF outage, the plan ending 0.5 m from a trunk at 1.75 m/s).
    if (s.result() != RESULT_STALE_ESDF) last_status_time_s_ = sim_.time();
    const std::uint64_t key = s.planned_from_sequence();
    if (options_.lockstep && key < given_up_before_) {
      ++counters_.statuses_late;
      continue;
    }
    if (!newest_status_ || key >= newest_status_->planned_from_sequence()) {
      newest_status_ = s;
      newest_cycle_status_ = cycleStatusOf(s);
    }
    statuses_[key] = std::move(s);
  }
  for (TrajectoryMsg& t : trajectories) {
    ++counters_.trajectories_received;
    const std::uint64_t key = t.planned_from_sequence();
    if ((options_.lockstep && key < given_up_before_) ||
        (last_applied_plan_ && key <= *last_applied_plan_)) {
      ++counters_.trajectories_unused;
      continue;
    }
    if (trajectories_.count(key) != 0) ++counters_.trajectories_unused;  // replaced
    trajectories_[key] = std::move(t);
  }
}

const SimNode::StatusMsg* SimNode::waitForStatus(std::uint64_t n, const std::atomic<bool>& stop) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(options_.lockstep_wait_timeout_s);
  for (;;) {
    drainInbox();
    const auto it = statuses_.find(n);
    if (it != statuses_.end()) return &it->second;
    if (stop.load() || std::chrono::steady_clock::now() >= deadline) return nullptr;
    std::unique_lock<std::mutex> lock(inbox_.mutex);
    inbox_.cv.wait_for(lock, std::chrono::duration<double>(kInboxPollS),
                       [&] { return !inbox_.statuses.empty(); });
  }
}

const SimNode::TrustFactors* SimNode::waitForTrust(std::uint64_t n,
                                                   const std::atomic<bool>& stop) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(options_.lockstep_wait_timeout_s);
  for (;;) {
    drainInbox();
    const auto it = trusts_.find(n);
    if (it != trusts_.end()) return &it->second;
    // No trust service (a test flying the sim alone, a killed trust): nothing to wait for.
    if (trust_reader_->matched() == 0 || stop.load()) return nullptr;
    if (std::chrono::steady_clock::now() >= deadline) {
      ++counters_.trust_wait_timeouts;
      std::fprintf(stderr, "trustfly-sim: no TrustState(%llu) within %.1f s; diagnostics take "
                   "the newest\n", static_cast<unsigned long long>(n),
                   options_.lockstep_wait_timeout_s);
      return nullptr;
    }
    std::unique_lock<std::mutex> lock(inbox_.mutex);
    inbox_.cv.wait_for(lock, std::chrono::duration<double>(kInboxPollS),
                       [&] { return !inbox_.trusts.empty(); });
  }
}

const SimNode::TrajectoryMsg* SimNode::waitForTrajectory(std::uint64_t n,
                                                         const std::atomic<bool>& stop) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(options_.lockstep_wait_timeout_s);
  for (;;) {
    drainInbox();
    const auto it = trajectories_.find(n);
    if (it != trajectories_.end()) return &it->second;
    if (stop.load() || std::chrono::steady_clock::now() >= deadline) return nullptr;
    std::unique_lock<std::mutex> lock(inbox_.mutex);
    inbox_.cv.wait_for(lock, std::chrono::duration<double>(kInboxPollS),
                       [&] { return !inbox_.trajectories.empty(); });
  }
}

void SimNode::rejectTrajectory(std::uint64_t planned_from, const std::string& why) {
  ++counters_.trajectories_rejected;
  if (logged_reasons_.insert(why).second) {
    std::fprintf(stderr, "trustfly-sim: rejected a trajectory (planned_from_sequence %llu): %s\n",
                 static_cast<unsigned long long>(planned_from), why.c_str());
  }
}

void SimNode::applyTrajectory(const TrajectoryMsg& msg) {
  Trajectory trajectory;
  std::string why;
  if (!dds::fromMsg(msg, &trajectory, &why)) {
    rejectTrajectory(msg.planned_from_sequence(), why);
    return;
  }
  if (!sim_.setTrajectory(trajectory, &why)) {
    rejectTrajectory(msg.planned_from_sequence(), "follower: " + why);
    return;
  }
  ++counters_.trajectories_applied;
  last_applied_plan_ = msg.planned_from_sequence();
  current_plan_ = trajectory;
  watchdog_cut_ = false;
  JournalEvent e;
  e.kind = apply_phase_;
  e.tick = tick_;
  e.planned_from = msg.planned_from_sequence();
  e.trajectory = trajectory;
  journal_.add(e);
}

void SimNode::applyArrivedTrajectories() {
  drainInbox();
  // Oldest plan first, so the newest one ends up with the follower.
  for (auto& [key, msg] : trajectories_) {
    (void)key;
    applyTrajectory(msg);
  }
  trajectories_.clear();
}

namespace {
// `t` flown up to end_s only (end_s inside it): pieces after end_s dropped, the one holding it
// shortened (pieces are polynomials in their local time, so shortening keeps the path).
std::optional<Trajectory> truncatedAt(const Trajectory& t, double end_s) {
  if (!(end_s > t.startTime()) || !(end_s < t.endTime())) return std::nullopt;
  std::vector<PolynomialPiece> pieces;
  double piece_start_s = t.startTime();
  for (const PolynomialPiece& p : t.pieces()) {
    pieces.push_back(p);
    if (piece_start_s + p.duration_s >= end_s) {
      pieces.back().duration_s = end_s - piece_start_s;
      break;
    }
    piece_start_s += p.duration_s;
  }
  return Trajectory(t.startTime(), std::move(pieces));
}
}  // namespace

void SimNode::checkPlanWatchdog(double now_s) {
  if (!(options_.plan_watchdog_s > 0.0) || !current_plan_ || watchdog_cut_) return;
  const double silence_s = now_s - last_status_time_s_;
  if (silence_s <= options_.plan_watchdog_s) return;
  // One state tick of the plan is left, then the follower brakes from where the plan is.
  const std::optional<Trajectory> cut = truncatedAt(*current_plan_, now_s + configs_.loop.state_period_s);
  watchdog_cut_ = true;
  if (!cut) return;  // the plan ends within a tick anyway
  std::string why;
  if (!sim_.setTrajectory(*cut, &why)) return;
  ++counters_.watchdog_brakes;
  std::fprintf(stderr, "trustfly-sim: no plan (planner silent or without an ESDF) for %.2f s at t = %.2f s: braking to a hover\n",
               silence_s, now_s);
  JournalEvent e;
  e.kind = JournalEvent::Kind::kTrajectoryBeforeState;
  e.tick = tick_;
  e.planned_from = last_applied_plan_.value_or(0);
  e.trajectory = *cut;
  journal_.add(e);
}

void SimNode::forgetBefore(std::uint64_t n) {
  given_up_before_ = std::max(given_up_before_, n);
  statuses_.erase(statuses_.begin(), statuses_.lower_bound(n));
  trusts_.erase(trusts_.begin(), trusts_.lower_bound(n));
  for (auto it = trajectories_.begin(); it != trajectories_.end() && it->first < n;) {
    ++counters_.trajectories_unused;
    it = trajectories_.erase(it);
  }
}

void SimNode::recordPlannerCycle(std::uint64_t n, double total_ms, int result) {
  recorder_.onPlannerCycle(total_ms, result);
  JournalEvent e;
  e.kind = JournalEvent::Kind::kPlannerCycle;
  e.tick = n;
  e.total_ms = total_ms;
  e.result = result;
  journal_.add(e);
}

void SimNode::recordCycle(std::uint64_t n, const VehicleStateSample& state,
                          const CycleStatus* status, mission::CycleDiagnostics d) {
  // The batch loop's calls (mission.cpp), with trust / inputs / planner values from the status
  // the planner published; pilot trust is not known to the simulator.
  if (status != nullptr) {
    recorder_.onTrust(status->trust_used);
    recorder_.onInputs(status->input_count);
    sim_.setOperatorYawRate(status->command.y());  // turning on the spot while hovering
  }
  d.clearance_m = sim_.clearance();
  recorder_.onDiagnostics(d);
  mission::TimelineRow row;
  row.t_s = state.time_s;
  row.position_W = state.position_W;
  row.velocity_W = state.velocity_W;
  row.yaw_rad = state.yaw_rad;
  if (status != nullptr) {
    row.command = status->command;
    row.input_count = status->input_count;
    row.trust = status->trust_used;
    row.lambda_t = status->lambda_t;
    row.lambda_o = status->lambda_o;
    row.planner_ms = status->total_ms;
  } else {
    row.command = Eigen::Vector3d::Constant(kNaN);
    row.trust = kNaN;
    row.lambda_t = kNaN;
    row.lambda_o = kNaN;
    row.planner_ms = kNaN;
  }
  row.pilot_trust = kNaN;
  row.clearance_m = sim_.clearance();
  row.collisions = sim_.collisionCount();
  row.failsafe = state.failsafe_hover;
  mission::setRowDiagnostics(d, &row);
  recorder_.addRow(row);
  JournalEvent e;
  e.kind = JournalEvent::Kind::kRecord;
  e.tick = n;
  e.has_status = status != nullptr;
  if (status != nullptr) e.status = *status;
  e.diagnostics = d;
  journal_.add(e);
}

bool SimNode::openCheckpoint(std::string* why) {
  if (options_.checkpoint_path.empty()) return true;
  CheckpointHeader header;
  header.forest = options_.id.forest;
  header.seed = options_.id.seed;
  header.method = options_.id.method;
  header.pilot = options_.id.pilot;
  header.lockstep = options_.lockstep;
  struct stat st {};
  if (stat(options_.checkpoint_path.c_str(), &st) != 0) {
    return journal_.open(options_.checkpoint_path, header, nullptr, why);
  }
  const std::optional<Checkpoint> cp = loadCheckpoint(options_.checkpoint_path, why);
  if (!cp) return false;
  if (!(cp->header == header)) {
    *why = options_.checkpoint_path + " is the checkpoint of another flight (" +
           cp->header.describe() + "; this one: " + header.describe() +
           "); delete it to start afresh";
    return false;
  }
  if (cp->committed) {
    const auto t0 = std::chrono::steady_clock::now();
    start_tick_ = replay(*cp);
    counters_.resumed_at_tick = start_tick_;
    std::printf("trustfly-sim: resumed from %s at tick %llu (t = %.2f s, %zu events replayed in "
                "%.2f s)\n",
                options_.checkpoint_path.c_str(), static_cast<unsigned long long>(start_tick_),
                sim_.time(), cp->events.size(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    std::fflush(stdout);
  }
  return journal_.open(options_.checkpoint_path, header, &*cp, why);
}

std::uint64_t SimNode::replay(const Checkpoint& cp) {
  // The live loop of run() without DDS: the same calls on the simulator and the recorder in the
  // same order, with every input taken from the journal. Depth frames are captured (and
  // dropped) so the sensor's noise stream stays where it was.
  const auto cycle_every = static_cast<std::uint64_t>(configs_.loop.cycle_every_states);
  const std::vector<JournalEvent>& ev = cp.events;
  size_t i = 0;
  auto apply = [&](const JournalEvent& e) {
    std::string why;
    if (sim_.setTrajectory(e.trajectory, &why)) {
      ++counters_.trajectories_applied;
      last_applied_plan_ = e.planned_from;
      current_plan_ = e.trajectory;
    }
  };
  const std::uint64_t last = *cp.committed;
  for (std::uint64_t n = 0; n <= last; ++n) {
    while (i < ev.size() && ev[i].tick == n &&
           ev[i].kind == JournalEvent::Kind::kTrajectoryBeforeState) {
      apply(ev[i++]);
    }
    const VehicleStateSample state = mission::vehicleStateOf(sim_, n);
    recorder_.onState(state.time_s, state.position_W);
    recorder_.onClearance(sim_.clearance());
    recorder_.onCollisions(sim_.collisionCount());
    ++counters_.state_ticks;
    if (n % cycle_every == 0) {
      ++counters_.cycle_ticks;
      sim_.captureDepth(&frame_);
    }
    for (; i < ev.size() && ev[i].tick == n; ++i) {
      const JournalEvent& e = ev[i];
      switch (e.kind) {
        case JournalEvent::Kind::kTrajectoryBeforeState:
        case JournalEvent::Kind::kTrajectoryAfterStatus:
          apply(e);
          break;
        case JournalEvent::Kind::kPlannerCycle:
          recorder_.onPlannerCycle(e.total_ms, e.result);
          break;
        case JournalEvent::Kind::kRecord:
          if (e.has_status) newest_cycle_status_ = e.status;
          // The journal writer is not open yet: recordCycle adds nothing to the file.
          recordCycle(n, state, e.has_status ? &e.status : nullptr, e.diagnostics);
          break;
      }
    }
    for (int s = 0; s < steps_per_state_; ++s) {
      sim_.step();
      recorder_.onPhysicsStep(sim_.stepSize(), sim_.lastReference().jerk_W);
    }
    counters_.collision_events += sim_.takeCollisionEvents().size();
  }
  // Statuses and plans of the journal's ticks are over.
  given_up_before_ = last + 1;
  last_recorded_status_ = last;
  last_status_time_s_ = sim_.time();  // the restarted services get a fresh watchdog period
  watchdog_cut_ = false;
  return last + 1;
}

void SimNode::flushWriters() {
  // The mission is over and the process exits next: its last states, clouds and clock ticks
  // must reach the readers (an integration test once got 196 of 200 states). Bounded: a reader
  // that died does not hold the exit up for more than half a second per stream.
  constexpr double kFlushTimeoutS = 0.5;
  state_writer_->waitForAcknowledgments(kFlushTimeoutS);
  cloud_writer_->waitForAcknowledgments(kFlushTimeoutS);
  clock_writer_->waitForAcknowledgments(kFlushTimeoutS);
  collision_writer_->waitForAcknowledgments(kFlushTimeoutS);
}

RunOutcome SimNode::run(const std::atomic<bool>& stop) {
  if (!waitForSubscribers(stop)) return RunOutcome::kNoSubscribers;
  if (stop.load()) return RunOutcome::kStopped;
  const auto cycle_every = static_cast<std::uint64_t>(configs_.loop.cycle_every_states);
  const auto wall_start = std::chrono::steady_clock::now();
  const double wall_per_tick_s = configs_.loop.state_period_s / options_.speed_factor;

  for (std::uint64_t n = start_tick_;; ++n) {
    if (stop.load()) return RunOutcome::kStopped;
    tick_ = n;
    if (!options_.lockstep) {
      std::this_thread::sleep_until(
          wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(static_cast<double>(n - start_tick_) *
                                                         wall_per_tick_s)));
      apply_phase_ = JournalEvent::Kind::kTrajectoryBeforeState;
      applyArrivedTrajectories();
    }
    apply_phase_ = JournalEvent::Kind::kTrajectoryBeforeState;
    checkPlanWatchdog(sim_.time());
    apply_phase_ = JournalEvent::Kind::kTrajectoryAfterStatus;
    const VehicleStateSample state = mission::vehicleStateOf(sim_, n);
    const bool done = recorder_.onState(state.time_s, state.position_W);
    recorder_.onClearance(sim_.clearance());
    recorder_.onCollisions(sim_.collisionCount());
    if (!sim_.ok()) {
      failure_ = "simulator failed at tick " + std::to_string(n) + ": " + sim_.error();
      return RunOutcome::kSimulatorFailed;
    }
    if (done || state.time_s >= timeout_s_) {
      flushWriters();
      return RunOutcome::kFinished;
    }

    ++counters_.state_ticks;
    const bool cycle = n % cycle_every == 0;
    if (cycle) {
      ++counters_.cycle_ticks;
      publishCloud(n);
    }
    publishState(state);
    if (cycle) {
      if (options_.lockstep) {
        const StatusMsg* status = waitForStatus(n, stop);
        if (stop.load()) return RunOutcome::kStopped;
        if (status == nullptr) {
          ++counters_.status_wait_timeouts;
          std::fprintf(stderr, "trustfly-sim: no PlannerStatus(%llu) within %.1f s; going on\n",
                       static_cast<unsigned long long>(n), options_.lockstep_wait_timeout_s);
          // No planner cycle to describe; the trust factors of n if they are there (no wait).
          const auto trust = trusts_.find(n);
          recordCycle(n, state, newest_cycle_status_ ? &*newest_cycle_status_ : nullptr,
                      diagnosticsOf(trust != trusts_.end() ? &trust->second : newestTrust(),
                                    nullptr));
        } else {
          const StatusMsg current = *status;
          recordPlannerCycle(n, current.total_ms(), static_cast<int>(current.result()));
          if (announcesTrajectory(current.result())) {
            const TrajectoryMsg* trajectory = waitForTrajectory(n, stop);
            if (stop.load()) return RunOutcome::kStopped;
            if (trajectory == nullptr) {
              ++counters_.trajectory_wait_timeouts;
              std::fprintf(stderr, "trustfly-sim: no Trajectory(%llu) within %.1f s; going on\n",
                           static_cast<unsigned long long>(n), options_.lockstep_wait_timeout_s);
            } else {
              const TrajectoryMsg copy = *trajectory;
              trajectories_.erase(n);
              applyTrajectory(copy);
            }
          }
          const CycleStatus used = cycleStatusOf(current);
          // The planner waited for TrustState(n) too: it is normally here already.
          const TrustFactors* trust = waitForTrust(n, stop);
          if (stop.load()) return RunOutcome::kStopped;
          recordCycle(n, state, &used,
                      diagnosticsOf(trust != nullptr ? trust : newestTrust(), &current));
        }
        forgetBefore(n + 1);
      } else {
        // Realtime: every status received since the previous cycle tick is one planner cycle;
        // the newest one labels this tick.
        drainInbox();
        std::optional<StatusMsg> newest_new;  // the newest status first recorded now
        for (const auto& [key, s] : statuses_) {
          if (!last_recorded_status_ || key > *last_recorded_status_) {
            recordPlannerCycle(n, s.total_ms(), static_cast<int>(s.result()));
            last_recorded_status_ = key;
            newest_new = s;
          }
        }
        statuses_.clear();
        // Diagnostics: the newest trust state, and the newest planner cycle if one is new.
        recordCycle(n, state, newest_cycle_status_ ? &*newest_cycle_status_ : nullptr,
                    diagnosticsOf(newestTrust(), newest_new ? &*newest_new : nullptr));
      }
      journal_.commit(n);
      counters_.checkpoint_commits = journal_.commits();
    }
    for (int s = 0; s < steps_per_state_; ++s) {
      sim_.step();
      recorder_.onPhysicsStep(sim_.stepSize(), sim_.lastReference().jerk_W);
    }
    publishCollisions();
  }
}

mission::FlightMetrics SimNode::metrics() const {
  mission::MetricsRecorder copy = recorder_;
  copy.onCollisions(sim_.collisionCount());
  return copy.finish(options_.id);
}

bool SimNode::writeReports() const {
  if (options_.out_dir.empty()) return true;
  if (!makeDirs(options_.out_dir)) {
    std::fprintf(stderr, "trustfly-sim: cannot create %s\n", options_.out_dir.c_str());
    return false;
  }
  mission::writeMetricsJson(options_.out_dir + "/metrics.json", metrics());
  mission::writeTimelineCsv(options_.out_dir + "/timeline.csv", recorder_.rows());
  mission::writeForestCsv(options_.out_dir + "/forest.csv", world_);
  return true;
}

}  // namespace trustfly::sim
