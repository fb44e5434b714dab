#include "trustfly/operator/synthetic_pilot.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "trustfly/common/config.hpp"

namespace trustfly::op {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalfPi = 0.5 * kPi;

double wrapAngle(double a) { return std::remainder(a, 2.0 * kPi); }  // [-pi, pi]

double signedClamp(double v, double limit) { return std::clamp(v, -limit, limit); }

bool finite(const VehicleObservation& o) {
  return std::isfinite(o.stamp_s) && o.position_W.allFinite() && o.velocity_W.allFinite() &&
         std::isfinite(o.yaw_rad);
}

}  // namespace

const char* toString(CorrectionReason reason) {
  switch (reason) {
    case CorrectionReason::kNone:
      return "none";
    case CorrectionReason::kStart:
      return "start";
    case CorrectionReason::kHeading:
      return "heading";
    case CorrectionReason::kCollisionRisk:
      return "collision_risk";
    case CorrectionReason::kRiskCleared:
      return "risk_cleared";
    case CorrectionReason::kStall:
      return "stall";
    case CorrectionReason::kAltitude:
      return "altitude";
  }
  return "unknown";
}

const char* toString(PilotStyle style) {
  switch (style) {
    case PilotStyle::kGapChoosing:
      return "gap";
    case PilotStyle::kAssistive:
      return "assistive";
  }
  return "unknown";
}

PilotStyle parsePilotStyle(const std::string& name) {
  if (name == "gap") return PilotStyle::kGapChoosing;
  if (name == "assistive") return PilotStyle::kAssistive;
  throw std::invalid_argument("pilot style '" + name + "' is not one of {gap, assistive}");
}

double trustToleranceScale(double trust, const PilotConfig& config) {
  const double ratio = trust / config.nominal_trust;
  // Exactly the ratio for the proportional pilot (pow(x, 1) need not be bit-exact everywhere).
  const double scaled = config.trust_coupling == 1.0   ? ratio
                        : config.trust_coupling == 0.0 ? 1.0
                                                       : std::pow(ratio, config.trust_coupling);
  return std::clamp(scaled, config.min_tolerance_scale, config.max_tolerance_scale);
}

// ---- PerceivedForestField -------------------------------------------------------------------

bool PerceivedForestField::distance(const Eigen::Vector3d& p_W, double* distance_m) const {
  Eigen::Vector3d unused;
  return distanceAndGradient(p_W, distance_m, &unused);
}

bool PerceivedForestField::distanceAndGradient(const Eigen::Vector3d& p_W, double* distance_m,
                                               Eigen::Vector3d* gradient_W) const {
  double best = max_distance_m_;
  // Nothing perceived: far from everything; an upward gradient gives no approach speed for
  // level flight (eq. 11), so S ~ 1.
  Eigen::Vector3d grad(0.0, 0.0, 1.0);
  for (const PerceivedTree& tree : *trees_) {
    const double dx = p_W.x() - tree.x_m;
    const double dy = p_W.y() - tree.y_m;
    const double centre = std::hypot(dx, dy);
    const double d = centre - tree.radius_m;
    if (d < best) {
      best = d;
      grad = centre > 1e-9 ? Eigen::Vector3d(dx / centre, dy / centre, 0.0)
                           : Eigen::Vector3d(1.0, 0.0, 0.0);
    }
  }
  *distance_m = best;
  *gradient_W = grad;
  return true;
}

// ---- SyntheticPilot -------------------------------------------------------------------------

SyntheticPilot::SyntheticPilot(const PilotProfile& profile, const ForestWorld& world,
                               std::uint64_t seed, const PilotConfig& config)
    : profile_(profile),
      world_(world),
      config_(config),
      noise_seed_(hashMix(static_cast<std::uint64_t>(profile.seed), seed)),
      prng_(hashMix(noise_seed_, 0x5eedULL)),
      counter_(profile.dead_band) {
  if (!(config_.trust_coupling >= 0.0 && config_.trust_coupling <= 10.0)) {
    throw ConfigError("synthetic pilot: trust_coupling " + std::to_string(config_.trust_coupling) +
                      " is out of range [0, 10]");
  }
  config_.trust.trust_initial = profile.trust.initial_trust;
  config_.trust.performance_factor = profile.trust.alpha_p;
  config_.trust.rate_increase = profile.trust.alpha_plus;
  config_.trust.rate_decrease = profile.trust.alpha_minus;
  trust::validateTrustConfig(config_.trust);  // throws ConfigError on bad parameters
  trust_state_ = trust::initialTrustState(config_.trust);
  delay_line_.resize(static_cast<std::size_t>(std::max(config_.delay_line_capacity, 2)));
  perceived_.reserve(world_.trees.size());
  remembered_.resize(world_.trees.size());
  last_seen_s_.assign(world_.trees.size(), -1e300);
  hidden_.assign(world_.trees.size(), 0);
  intent_heading_rad_ = 0.0;
}

double SyntheticPilot::toleranceScale() const {
  return trustToleranceScale(trust_state_.trust, config_);
}

SyntheticPilot::Tolerances SyntheticPilot::tolerances() const {
  Tolerances tol;
  tol.scale = toleranceScale();
  tol.heading_rad = profile_.heading_tolerance_rad * tol.scale;
  tol.clearance_m = profile_.clearance_tolerance_m / tol.scale;
  tol.time_to_contact_s = profile_.time_to_contact_tolerance_s / tol.scale;
  return tol;
}

const VehicleObservation* SyntheticPilot::delayedObservation(double t_s, double delay_s) const {
  const double seen_by = t_s - delay_s + 1e-9;
  const int capacity = static_cast<int>(delay_line_.size());
  for (int i = 1; i <= delay_count_; ++i) {
    const int index = (delay_head_ - i + capacity) % capacity;
    if (delay_line_[static_cast<std::size_t>(index)].stamp_s <= seen_by) {
      return &delay_line_[static_cast<std::size_t>(index)];
    }
  }
  return nullptr;
}

void SyntheticPilot::perceive(const VehicleObservation& obs, double perceived_yaw_rad) {
  (void)perceived_yaw_rad;
  perceived_.clear();
  const double half_fov = 0.5 * config_.camera_horizontal_fov_rad;
  for (std::size_t i = 0; i < world_.trees.size(); ++i) {
    const Tree& tree = world_.trees[i];
    const double dx = tree.x_m - obs.position_W.x();
    const double dy = tree.y_m - obs.position_W.y();
    const double range = std::hypot(dx, dy);
    if (range - tree.radius_m > config_.camera_range_m || range < 1e-6) {
      continue;
    }
    // What is in the image depends on where the camera really points (true yaw).
    const double bearing = wrapAngle(std::atan2(dy, dx) - obs.yaw_rad);
    const double half_width = std::asin(std::min(1.0, tree.radius_m / range));
    if (std::abs(bearing) - half_width > half_fov) {
      continue;
    }
    // Persistent misjudgement per tree (a pilot misjudges depth, and keeps misjudging it the
    // same way), proportional to range: it shrinks as the vehicle approaches.
    const double u1 = unitFromBits(hashMix(noise_seed_, 2 * i + 1));
    const double u2 = unitFromBits(hashMix(noise_seed_, 2 * i + 2));
    const double rr = std::sqrt(-2.0 * std::log(1.0 - u1));
    const double sigma = profile_.tree_noise_per_m * range;
    PerceivedTree seen;
    seen.index = static_cast<int>(i);
    seen.x_m = tree.x_m + sigma * rr * std::cos(2.0 * kPi * u2);
    seen.y_m = tree.y_m + sigma * rr * std::sin(2.0 * kPi * u2);
    seen.radius_m = tree.radius_m;
    seen.range_m = range;
    seen.bearing_rad = bearing;
    perceived_.push_back(seen);
  }
  if (config_.occlusion) {
    removeOccluded();
  }
  // What is in view now is remembered; trunks that left the view (beside the vehicle while it
  // passes or turns) stay in mind for a while.
  const std::size_t in_view = perceived_.size();
  for (std::size_t j = 0; j < in_view; ++j) {
    const auto index = static_cast<std::size_t>(perceived_[j].index);
    remembered_[index] = perceived_[j];
    last_seen_s_[index] = obs.stamp_s;
  }
  for (std::size_t i = 0; i < world_.trees.size(); ++i) {
    if (last_seen_s_[i] >= obs.stamp_s || obs.stamp_s - last_seen_s_[i] > config_.memory_s) {
      continue;
    }
    PerceivedTree memory = remembered_[i];
    const double dx = memory.x_m - obs.position_W.x();
    const double dy = memory.y_m - obs.position_W.y();
    memory.range_m = std::hypot(dx, dy);
    if (memory.range_m > config_.memory_range_m) {
      continue;
    }
    memory.bearing_rad = wrapAngle(std::atan2(dy, dx) - obs.yaw_rad);
    perceived_.push_back(memory);
  }
}

void SyntheticPilot::removeOccluded() {
  // A trunk is hidden when its angular interval lies inside that of a single nearer trunk.
  // Flags first, compaction after, so every test sees the unmodified list.
  const std::size_t n = perceived_.size();
  for (std::size_t j = 0; j < n; ++j) {
    const PerceivedTree& far = perceived_[j];
    const double far_half = std::asin(std::min(1.0, far.radius_m / far.range_m));
    bool hidden = false;
    for (std::size_t k = 0; k < n && !hidden; ++k) {
      const PerceivedTree& near = perceived_[k];
      if (k == j || near.range_m >= far.range_m) {
        continue;
      }
      const double near_half = std::asin(std::min(1.0, near.radius_m / near.range_m));
      hidden = std::abs(wrapAngle(far.bearing_rad - near.bearing_rad)) + far_half <= near_half;
    }
    hidden_[j] = hidden ? 1 : 0;
  }
  std::size_t kept = 0;
  for (std::size_t j = 0; j < n; ++j) {
    if (hidden_[j] == 0) {
      perceived_[kept++] = perceived_[j];
    }
  }
  perceived_.resize(kept);
}

double SyntheticPilot::pathFreeDistance(const Eigen::Vector3d& position_W, double yaw_rad,
                                        double heading_rad, double speed_mps,
                                        double half_width_m) const {
  const double edge = 0.5 * world_.width_m - config_.edge_margin_m;
  const double ds = config_.path_step_m;
  const double speed = std::max(speed_mps, 0.3);
  double x = position_W.x(), y = position_W.y(), psi = yaw_rad;
  for (double s = ds; s <= config_.camera_range_m; s += ds) {
    const double e = wrapAngle(heading_rad - psi);
    const double omega =
        signedClamp(profile_.turn_gain_per_s * e, config_.limits.max_yaw_rate_radps);
    const double turn = omega / speed * ds;
    psi += std::abs(turn) < std::abs(e) ? turn : e;
    x += ds * std::cos(psi);
    y += ds * std::sin(psi);
    if (std::abs(y) > edge && std::abs(y) > std::abs(position_W.y())) {
      return s - ds;
    }
    for (const PerceivedTree& tree : perceived_) {
      const double reach = tree.radius_m + half_width_m;
      const double dx = x - tree.x_m, dy = y - tree.y_m;
      if (dx * dx + dy * dy < reach * reach) {
        return s - ds;
      }
    }
  }
  return config_.camera_range_m;
}

void SyntheticPilot::updateOwnTrust(const VehicleObservation& obs) {
  // Samples every Δt of observed time, eq. (16) window; factors on what the pilot perceives.
  const double dt = config_.trust.sample_period_s;
  if (obs.stamp_s + 1e-9 < next_trust_sample_s_) {
    return;
  }
  next_trust_sample_s_ =
      (obs.stamp_s - next_trust_sample_s_ > dt) ? obs.stamp_s + dt : next_trust_sample_s_ + dt;
  const PerceivedForestField field(&perceived_, 1000.0);
  const std::optional<trust::SampleFactors> factors =
      trust::sampleFactors(config_.trust, obs.position_W, obs.velocity_W, obs.yaw_rad, field);
  if (factors) {
    trust::addTrustSample(config_.trust, &trust_state_, factors->safety, factors->visibility,
                          obs.stamp_s);
  }
}

double SyntheticPilot::freeDistance(const Eigen::Vector3d& position_W, double heading_rad,
                                    double half_width_m) const {
  const double ux = std::cos(heading_rad);
  const double uy = std::sin(heading_rad);
  double free = config_.camera_range_m;
  for (const PerceivedTree& tree : perceived_) {
    const double rx = tree.x_m - position_W.x();
    const double ry = tree.y_m - position_W.y();
    const double along = rx * ux + ry * uy;
    const double lateral = std::abs(rx * uy - ry * ux);
    const double reach = tree.radius_m + half_width_m;
    if (lateral >= reach || along < 0.0) {
      continue;
    }
    free = std::min(free, std::max(0.0, along - std::sqrt(reach * reach - lateral * lateral)));
  }
  // The forest's side edges (the pilot knows the course is 20 m wide).
  const double edge = 0.5 * world_.width_m - config_.edge_margin_m;
  if (uy > 1e-9) {
    free = std::min(free, std::max(0.0, (edge - position_W.y()) / uy));
  } else if (uy < -1e-9) {
    free = std::min(free, std::max(0.0, (-edge - position_W.y()) / uy));
  }
  return free;
}

double SyntheticPilot::goalHeading(const Eigen::Vector3d& position_W) const {
  return std::clamp(-config_.centre_pull_radpm * position_W.y(), -0.5, 0.5);
}

double SyntheticPilot::freeSpaceHeading(const Eigen::Vector3d& position_W) const {
  const double edge = 0.5 * world_.width_m - config_.edge_margin_m;
  if (std::abs(position_W.y()) > edge) {
    return std::copysign(0.5, -position_W.y());
  }
  return goalHeading(position_W);
}

double SyntheticPilot::scoreHeading(const VehicleObservation& obs, double perceived_yaw_rad,
                                    double heading_rad, double needed_free_m) const {
  const double scale = toleranceScale();
  const double half_width = config_.vehicle_radius_m + 0.6 * profile_.clearance_tolerance_m / scale;
  double free = pathFreeDistance(obs.position_W, perceived_yaw_rad, heading_rad,
                                 obs.velocity_W.head<2>().norm(), half_width);
  if (std::abs(wrapAngle(heading_rad - perceived_yaw_rad)) >
      0.5 * config_.camera_horizontal_fov_rad) {
    free = std::min(free, config_.unseen_free_m);  // it cannot see there: only a guess
  }
  const double goal = goalHeading(obs.position_W);
  double score = free / config_.camera_range_m -
                 config_.goal_weight * std::abs(wrapAngle(heading_rad - goal)) / kHalfPi;
  if (has_intent_) {
    score -= config_.keep_weight * std::abs(wrapAngle(heading_rad - intent_heading_rad_)) / kHalfPi;
  }
  if (free < needed_free_m) {
    // Blocked: only chosen when everything is, and then the longest way out wins.
    score -= 1.0 + 2.0 * (1.0 - free / needed_free_m);
  }
  if (obs.stamp_s < blocked_until_s_ &&
      std::abs(wrapAngle(heading_rad - blocked_heading_rad_)) < config_.blocked_half_width_rad) {
    score -= 1.0;  // it pushed this way for two stall windows and the vehicle would not go
  }
  return score;
}

void SyntheticPilot::chooseIntent(const VehicleObservation& obs, double perceived_yaw_rad,
                                  bool force) {
  const double speed = std::max(obs.velocity_W.head<2>().norm(), 0.5 * profile_.cruise_speed_mps);
  const double needed = speed * profile_.time_to_contact_tolerance_s / toleranceScale();
  const double goal = goalHeading(obs.position_W);
  const int n = std::max(config_.heading_candidates, 2);
  double best_heading = goal;
  double best_score = -std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) {
    const double heading =
        goal + config_.heading_search_rad * (2.0 * j / static_cast<double>(n - 1) - 1.0);
    const double score = scoreHeading(obs, perceived_yaw_rad, heading, needed);
    if (score > best_score) {
      best_score = score;
      best_heading = heading;
    }
  }
  if (!has_intent_ || force) {
    intent_heading_rad_ = best_heading;
    has_intent_ = true;
    return;
  }
  const double current = scoreHeading(obs, perceived_yaw_rad, intent_heading_rad_, needed);
  if (best_score > current + config_.switch_margin) {
    intent_heading_rad_ = best_heading;
  }
}

double SyntheticPilot::turnError(double yaw_rad) const {
  const double e = wrapAngle(intent_heading_rad_ - yaw_rad);
  const double omega = counter_.held().yaw_rate_radps;
  if (std::abs(omega) > profile_.dead_band.yaw_rate_radps && omega * e < 0.0 &&
      std::abs(e) > kPi - config_.turn_commit_rad) {
    return e + std::copysign(2.0 * kPi, omega);  // keep turning the way it turns
  }
  return e;
}

bool SyntheticPilot::progressStalled(const VehicleObservation& obs, double tol_scale) {
  const double window = profile_.stall_window_s * tol_scale;
  if (obs.stamp_s - progress_ref_time_s_ < window) {
    return false;
  }
  const double progress = obs.position_W.x() - progress_ref_x_m_;
  const double expected = profile_.stall_progress_fraction *
                          std::max(counter_.held().forward_mps, profile_.cautious_speed_mps) *
                          window;
  const bool stalled = progress_ref_time_s_ > -1e299 && progress < expected;
  stalls_in_a_row_ = stalled ? stalls_in_a_row_ + 1 : 0;
  progress_ref_x_m_ = obs.position_W.x();
  progress_ref_time_s_ = obs.stamp_s;
  return stalled;
}

double SyntheticPilot::noisy(double value) {
  return value * (1.0 + profile_.stick_noise_fraction * prng_.gaussian());
}

// ---- One look: perceive, predict, judge the risk, decide, act -------------------------------

bool SyntheticPilot::takeDelayedObservation(double t_s, const VehicleObservation& observation,
                                            VehicleObservation* seen) {
  // Delay line (ring buffer, fixed capacity: no allocation here).
  const int capacity = static_cast<int>(delay_line_.size());
  delay_line_[static_cast<std::size_t>(delay_head_)] = observation;
  delay_head_ = (delay_head_ + 1) % capacity;
  delay_count_ = std::min(delay_count_ + 1, capacity);

  // What it sees is reaction_time_s old; none while the pilot has not "seen" yet.
  const VehicleObservation* delayed = delayedObservation(t_s, profile_.reaction_time_s);
  if (delayed == nullptr || delayed->stamp_s <= last_processed_stamp_s_) {
    return false;
  }
  *seen = *delayed;
  last_processed_stamp_s_ = seen->stamp_s;
  if (seen->position_W.x() >= world_.length_m) {
    return false;  // across the finish line: nothing left to steer for
  }
  if (progress_ref_time_s_ < -1e299) {
    progress_ref_time_s_ = seen->stamp_s;
    progress_ref_x_m_ = seen->position_W.x();
  }
  return true;
}

VehicleObservation SyntheticPilot::predictState(double t_s, const VehicleObservation& obs,
                                                double seen_yaw_rad, double* yaw_hat) const {
  // The pilot knows it has been holding the stick while its view lagged: it extrapolates the
  // vehicle over (a fraction of) its reaction time with the held yaw rate and the seen motion;
  // when the view turns faster the same way than the stick asks, with the rate it sees.
  // Decisions use this predicted state; perception and trust use what was seen.
  const double lag = profile_.reaction_time_s * config_.delay_compensation;
  double yaw_rate = counter_.held().yaw_rate_radps;
  const VehicleObservation* before =
      delayedObservation(t_s, profile_.reaction_time_s + config_.yaw_rate_window_s);
  if (before != nullptr && obs.stamp_s - before->stamp_s > 1e-6) {
    const double seen_rate =
        wrapAngle(obs.yaw_rad - before->yaw_rad) / (obs.stamp_s - before->stamp_s);
    if (seen_rate * yaw_rate > 0.0 && std::abs(seen_rate) > std::abs(yaw_rate)) {
      yaw_rate = seen_rate;
    }
  }
  const double turn = yaw_rate * lag;
  const Eigen::Rotation2Dd half_turn(0.5 * turn), full_turn(turn);
  VehicleObservation predicted = obs;
  predicted.position_W.head<2>() += half_turn * obs.velocity_W.head<2>() * lag;
  predicted.position_W.z() += obs.velocity_W.z() * lag;
  predicted.velocity_W.head<2>() = full_turn * obs.velocity_W.head<2>();
  predicted.yaw_rad = obs.yaw_rad + turn;
  *yaw_hat = seen_yaw_rad + turn;
  return predicted;
}

SyntheticPilot::Risk SyntheticPilot::assessRisk(const VehicleObservation& predicted,
                                                double yaw_hat, const Tolerances& tol) const {
  Risk risk;
  const double speed = predicted.velocity_W.head<2>().norm();
  risk.motion_heading_rad =
      speed > 0.3 ? std::atan2(predicted.velocity_W.y(), predicted.velocity_W.x()) : yaw_hat;
  const double ttc =
      freeDistance(predicted.position_W, risk.motion_heading_rad, config_.vehicle_radius_m) /
      std::max(speed, 0.1);
  double clearance = std::numeric_limits<double>::infinity();
  double clearance_in_front = std::numeric_limits<double>::infinity();
  const double mx = std::cos(risk.motion_heading_rad), my = std::sin(risk.motion_heading_rad);
  const double half_fov = 0.5 * config_.camera_horizontal_fov_rad;
  for (std::size_t j = 0; j < perceived_.size(); ++j) {
    const PerceivedTree& tree = perceived_[j];
    const double rx = tree.x_m - predicted.position_W.x();
    const double ry = tree.y_m - predicted.position_W.y();
    const double along = rx * mx + ry * my;
    if (along > -0.3) {  // what is ahead or just beside
      const double c = std::hypot(rx, ry) - tree.radius_m - config_.vehicle_radius_m;
      clearance = std::min(clearance, c);
      const double off_axis = std::abs(std::atan2(ry * mx - rx * my, along));
      if (off_axis <= half_fov && c < clearance_in_front) {  // in front: in the middle of the view
        clearance_in_front = c;
        risk.nearest_in_front = static_cast<int>(j);
      }
    }
  }
  risk.now = clearance < tol.clearance_m || ttc < tol.time_to_contact_s;
  risk.gone = clearance > tol.clearance_m * config_.risk_release_factor &&
              ttc > tol.time_to_contact_s * config_.risk_release_factor;
  risk.imminent = clearance_in_front < 0.5 * tol.clearance_m;
  return risk;
}

void SyntheticPilot::startCommand(double e, const Tolerances& tol, Decision* d) const {
  d->desired.forward_mps = profile_.cruise_speed_mps;
  d->desired.yaw_rate_radps =
      std::abs(e) > tol.heading_rad
          ? signedClamp(profile_.turn_gain_per_s * e, config_.limits.max_yaw_rate_radps)
          : 0.0;
  d->reason = CorrectionReason::kStart;
}

void SyntheticPilot::headingCorrection(double e, const Tolerances& tol, Decision* d) const {
  // Hold a turn towards the intent until it is about to arrive (released turn_lead_s early);
  // otherwise re-deflect when the heading will be off by more than the tolerance.
  const double lead = profile_.turn_lead_s;
  const double omega = counter_.held().yaw_rate_radps;
  const bool turning_towards = omega * e > 0.0 && std::abs(omega) > profile_.dead_band.yaw_rate_radps;
  if (turning_towards) {
    if (std::abs(e) <= std::abs(omega) * lead) {
      d->desired.yaw_rate_radps = 0.0;
      d->reason = d->reason == CorrectionReason::kNone ? CorrectionReason::kHeading : d->reason;
    }
  } else if (std::abs(e - omega * lead) > tol.heading_rad) {
    d->desired.yaw_rate_radps =
        std::abs(e) > tol.heading_rad
            ? signedClamp(profile_.turn_gain_per_s * e, config_.limits.max_yaw_rate_radps)
            : 0.0;
    d->reason = d->reason == CorrectionReason::kNone ? CorrectionReason::kHeading : d->reason;
  }
}

void SyntheticPilot::stallCorrection(const VehicleObservation& predicted, double yaw_hat,
                                     Decision* d) {
  if (stalls_in_a_row_ >= 2) {
    blocked_heading_rad_ = yaw_hat;
    blocked_until_s_ = predicted.stamp_s + config_.blocked_memory_s;
  }
  chooseIntent(predicted, yaw_hat, true);
  const double e = turnError(yaw_hat);
  const double max_yaw = config_.limits.max_yaw_rate_radps;
  d->desired.forward_mps = profile_.cruise_speed_mps;
  double yaw = signedClamp(profile_.turn_gain_per_s * e, max_yaw);
  if (std::abs(yaw - counter_.held().yaw_rate_radps) <= profile_.dead_band.yaw_rate_radps) {
    // Same stick as before and still stuck: a novice tries a clear turn.
    yaw = std::copysign(0.5 * max_yaw, e);
  }
  d->desired.yaw_rate_radps = yaw;
  d->reason = CorrectionReason::kStall;
  d->risk_active = false;
  d->evading = false;
}

void SyntheticPilot::steerAwayFromTrunk(const VehicleObservation& predicted, double yaw_hat,
                                        const Tolerances& tol, const Risk& risk, Decision* d) {
  // The heading that passes the trunk at its clearance tolerance, on the side away from it.
  const PerceivedTree& tree = perceived_[static_cast<std::size_t>(risk.nearest_in_front)];
  const double dx = tree.x_m - predicted.position_W.x();
  const double dy = tree.y_m - predicted.position_W.y();
  const double range = std::max(std::hypot(dx, dy), 1e-6);
  const double bearing = std::atan2(dy, dx);
  const double pass = std::asin(
      std::min(1.0, (tree.radius_m + config_.vehicle_radius_m + tol.clearance_m) / range));
  const double side = wrapAngle(bearing - risk.motion_heading_rad) > 0.0 ? -1.0 : 1.0;
  intent_heading_rad_ = wrapAngle(bearing + side * pass);
  has_intent_ = true;
  const double e = turnError(yaw_hat);
  d->desired.forward_mps = profile_.cautious_speed_mps;
  d->desired.yaw_rate_radps =
      signedClamp(profile_.turn_gain_per_s * e, config_.limits.max_yaw_rate_radps);
  d->reason = CorrectionReason::kCollisionRisk;
  d->urgent = true;
  d->risk_active = true;
  d->evading = true;
  d->evading_tree = tree.index;
}

SyntheticPilot::Decision SyntheticPilot::decideGapChoosing(const VehicleObservation& predicted,
                                                           double yaw_hat, const Tolerances& tol,
                                                           const Risk& risk) {
  Decision d;
  d.desired = counter_.held();
  d.risk_active = risk_active_;
  double e = turnError(yaw_hat);
  if (!started_) {
    startCommand(e, tol, &d);
  } else if (risk.now && !risk_active_) {
    // Something is too close: slow down and aim for the best gap now.
    chooseIntent(predicted, yaw_hat, true);
    e = turnError(yaw_hat);
    d.desired.forward_mps = profile_.cautious_speed_mps;
    d.desired.yaw_rate_radps =
        signedClamp(profile_.turn_gain_per_s * e, config_.limits.max_yaw_rate_radps);
    d.reason = CorrectionReason::kCollisionRisk;
    d.urgent = true;
    d.risk_active = true;
  } else if (progressStalled(predicted, tol.scale)) {
    stallCorrection(predicted, yaw_hat, &d);
  } else {
    if (risk_active_ && risk.gone) {
      d.desired.forward_mps = profile_.cruise_speed_mps;
      d.reason = CorrectionReason::kRiskCleared;
      d.risk_active = false;
    }
    headingCorrection(e, tol, &d);
  }
  return d;
}

SyntheticPilot::Decision SyntheticPilot::decideAssistive(const VehicleObservation& predicted,
                                                         double yaw_hat, const Tolerances& tol,
                                                         const Risk& risk) {
  Decision d;
  d.desired = counter_.held();
  d.risk_active = risk_active_;
  d.evading = evading_;
  d.evading_tree = evading_tree_;
  // Contact looks imminent with a trunk it is not already steering away from.
  const bool new_imminent =
      risk.imminent &&
      (!evading_ ||
       perceived_[static_cast<std::size_t>(risk.nearest_in_front)].index != evading_tree_);
  if (!started_) {
    startCommand(turnError(yaw_hat), tol, &d);
  } else if ((risk.now && !risk_active_) || new_imminent) {
    // Danger: slow down; keep the heading unless contact looks imminent.
    if (risk.imminent) {
      steerAwayFromTrunk(predicted, yaw_hat, tol, risk, &d);
    } else {
      d.desired.forward_mps = profile_.cautious_speed_mps;
      d.reason = CorrectionReason::kCollisionRisk;
      d.urgent = true;
      d.risk_active = true;
      headingCorrection(turnError(yaw_hat), tol, &d);
    }
  } else if (progressStalled(predicted, tol.scale)) {
    stallCorrection(predicted, yaw_hat, &d);
    detour_until_s_ = predicted.stamp_s + profile_.stall_window_s * tol.scale;
  } else {
    if (risk_active_ && risk.gone) {
      d.desired.forward_mps = profile_.cruise_speed_mps;
      d.reason = CorrectionReason::kRiskCleared;
      d.risk_active = false;
      d.evading = false;
      if (predicted.stamp_s >= detour_until_s_) {
        intent_heading_rad_ = freeSpaceHeading(predicted.position_W);
      }
    }
    headingCorrection(turnError(yaw_hat), tol, &d);
  }
  return d;
}

void SyntheticPilot::holdAltitude(const VehicleObservation& predicted, const Tolerances& tol,
                                  Decision* d) const {
  // The same hold-and-release logic as the heading, on the vertical stick.
  const double ez = profile_.altitude_target_m - predicted.position_W.z();
  const double vz = counter_.held().vertical_mps;
  const bool towards = vz * ez > 0.0 && std::abs(vz) > profile_.dead_band.vertical_mps;
  double wanted = d->desired.vertical_mps;
  if (towards) {
    if (std::abs(ez) <= std::abs(vz) * profile_.turn_lead_s + 0.05) {
      wanted = 0.0;
    }
  } else if (std::abs(ez) > profile_.altitude_tolerance_m * tol.scale) {
    wanted = signedClamp(config_.vertical_gain_per_s * ez, config_.limits.max_vertical_mps);
  } else if (std::abs(vz) > profile_.dead_band.vertical_mps) {
    wanted = 0.0;  // climbing away from a good altitude
  }
  if (std::abs(wanted - d->desired.vertical_mps) > profile_.dead_band.vertical_mps) {
    d->desired.vertical_mps = wanted;
    d->reason = d->reason == CorrectionReason::kNone ? CorrectionReason::kAltitude : d->reason;
  }
}

StickCommand SyntheticPilot::act(double t_s, const Decision& d) {
  const StickCommand held = counter_.held();
  if (d.reason == CorrectionReason::kNone || !counter_.exceedsDeadBand(d.desired, held)) {
    risk_active_ = d.risk_active;  // nothing to change on the stick: it is satisfied
    evading_ = d.evading;
    evading_tree_ = d.evading_tree;
    started_ = true;
    return held;
  }
  // After an input the pilot waits to see its effect: its reaction time plus a settling pause,
  // or only the reaction time when it is frightened.
  const double pause = profile_.reaction_time_s + (d.urgent ? 0.0 : config_.settle_time_s);
  if (started_ && t_s - last_input_time_s_ < pause) {
    return held;
  }
  // A human deflection is imprecise; a released axis springs back to exactly zero.
  StickCommand deflection = held;
  if (d.desired.forward_mps != held.forward_mps) {
    deflection.forward_mps = noisy(d.desired.forward_mps);
  }
  if (d.desired.yaw_rate_radps != held.yaw_rate_radps) {
    deflection.yaw_rate_radps = noisy(d.desired.yaw_rate_radps);
  }
  if (d.desired.vertical_mps != held.vertical_mps) {
    deflection.vertical_mps = noisy(d.desired.vertical_mps);
  }
  StickCommand clean;
  sanitizeCommand(deflection, config_.limits, &clean);
  if (counter_.observe(clean)) {
    last_input_time_s_ = t_s;
    last_reason_ = d.reason;
  }
  risk_active_ = d.risk_active;
  evading_ = d.evading;
  evading_tree_ = d.evading_tree;
  started_ = true;
  return counter_.held();
}

StickCommand SyntheticPilot::update(double t_s, const VehicleObservation& observation) {
  if (!finite(observation) || !std::isfinite(t_s)) {
    ++dropped_;
    return counter_.held();
  }
  VehicleObservation obs;
  if (!takeDelayedObservation(t_s, observation, &obs)) {
    return counter_.held();
  }
  const double seen_yaw = obs.yaw_rad + profile_.heading_noise_rad * prng_.gaussian();
  perceive(obs, seen_yaw);
  updateOwnTrust(obs);

  double yaw_hat = 0.0;
  const VehicleObservation predicted = predictState(t_s, obs, seen_yaw, &yaw_hat);
  const bool assistive = config_.style == PilotStyle::kAssistive;
  if (!assistive) {
    chooseIntent(predicted, yaw_hat, false);  // its gap, with hysteresis
  } else if (!evading_ && predicted.stamp_s >= detour_until_s_) {
    intent_heading_rad_ = freeSpaceHeading(predicted.position_W);  // the goal direction
    has_intent_ = true;
  }
  // Tolerances tighten as the pilot's own trust falls (SPEC 4).
  const Tolerances tol = tolerances();
  const Risk risk = assessRisk(predicted, yaw_hat, tol);
  Decision d = assistive ? decideAssistive(predicted, yaw_hat, tol, risk)
                         : decideGapChoosing(predicted, yaw_hat, tol, risk);
  holdAltitude(predicted, tol, &d);
  return act(t_s, d);
}

OperatorInputSample SyntheticPilot::step(double t_s, const VehicleObservation& observation) {
  const std::uint64_t before = counter_.count();
  OperatorInputSample sample;
  sample.command = update(t_s, observation);
  sample.stamp_s = t_s;
  sample.sequence = ++sample_sequence_;
  sample.source = InputSource::kSynthetic;
  sample.input_count = counter_.count();
  sample.is_new_input = sample.input_count > before;
  return sample;
}

}  // namespace trustfly::op
