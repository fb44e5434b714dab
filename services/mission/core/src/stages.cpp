#include "trustfly/mission/stages.hpp"

#include <algorithm>
#include <cmath>

namespace trustfly::mission {

// ---- perception -------------------------------------------------------------------------------
PerceptionStage::PerceptionStage(const perception::LocalMapper::Config& config) : mapper_(config) {}

bool PerceptionStage::integrate(double stamp_s, const Eigen::Vector3d& sensor_origin_W,
                                const float* points_xyz, std::size_t num_points,
                                const Eigen::Vector3d& vehicle_W, std::string* error) {
  mapper_.recenter(vehicle_W);
  perception::PointCloudInput cloud;
  cloud.stamp_s = stamp_s;
  cloud.sensor_origin_W = sensor_origin_W;
  cloud.points_xyz = points_xyz;
  cloud.num_points = num_points;
  return mapper_.integrate(cloud, error);
}

bool PerceptionStage::computeEsdf(double stamp_s, std::uint64_t sequence, float* out,
                                  std::size_t capacity, EsdfMeta* meta) {
  if (!mapper_.computeEsdf(out, capacity)) {
    return false;
  }
  meta->stamp_s = stamp_s;
  meta->sequence = sequence;
  meta->origin_W = mapper_.origin();
  meta->size = mapper_.size();
  meta->resolution_m = mapper_.resolution();
  meta->unknown_as_occupied = mapper_.config().unknown_as == "occupied";
  return true;
}

// ---- trust --------------------------------------------------------------------------------------
TrustEstimator::TrustEstimator(const trust::TrustConfig& config)
    : config_(config), state_(trust::initialTrustState(config)) {
  snapshot_.trust = state_.trust;
  snapshot_.capability = state_.capability;
}

const TrustSnapshot& TrustEstimator::sample(double t_s, std::uint64_t sequence,
                                            const VehicleStateSample& state,
                                            const DistanceField* field) {
  snapshot_.stamp_s = t_s;
  snapshot_.sequence = sequence;
  snapshot_.is_update = false;
  std::optional<trust::SampleFactors> f;
  if (field != nullptr) {
    f = trust::sampleFactors(config_, state.position_W, state.velocity_W, state.yaw_rad, *field);
  }
  if (!f) {
    ++snapshot_.skipped_samples;  // no, stale or out-of-window field: trust holds its value
    return snapshot_;
  }
  const trust::TrustUpdate u = trust::addTrustSample(config_, &state_, f->safety, f->visibility, t_s);
  if (!u.accepted) {
    ++snapshot_.skipped_samples;  // non-finite or out-of-range factors never reach the filter
    return snapshot_;
  }
  snapshot_.has_sample = true;
  snapshot_.safety = f->safety;
  snapshot_.visibility = f->visibility;
  snapshot_.is_update = u.updated;
  snapshot_.k = state_.k;
  snapshot_.trust = state_.trust;
  snapshot_.capability = state_.capability;
  snapshot_.alpha_star = state_.alpha_star;
  if (std::isfinite(state_.performance)) {
    snapshot_.performance = state_.performance;
    snapshot_.performance_safety = state_.performance_safety;
    snapshot_.performance_visibility = state_.performance_visibility;
  }
  // The samples since update k, oldest first: the last samples_since_update ring entries.
  const int n_w = config_.window_samples;
  const int count = state_.samples_since_update;
  snapshot_.since_update_count = count;
  for (int j = 0; j < count; ++j) {
    const int index = ((state_.window_head - count + j) % n_w + n_w) % n_w;
    snapshot_.safety_since_update[static_cast<size_t>(j)] = state_.window_safety[static_cast<size_t>(index)];
    snapshot_.visibility_since_update[static_cast<size_t>(j)] =
        state_.window_visibility[static_cast<size_t>(index)];
  }
  return snapshot_;
}

trust::TrustState trustStateFrom(const trust::TrustConfig& config, const TrustSnapshot& s) {
  trust::TrustState state =
      trust::makeTrustState(config, s.k, s.trust, s.capability, s.safety_since_update.data(),
                            s.visibility_since_update.data(), s.since_update_count);
  if (s.k > 0) {
    // Delta*P (eq. 8) compares the next window's P with the last one.
    state.performance = s.performance;
    state.performance_safety = s.performance_safety;
    state.performance_visibility = s.performance_visibility;
  }
  return state;
}

// ---- planner ------------------------------------------------------------------------------------
double TrustModelPredictor::predictAverageTrust(const planner::CandidateSamples& samples) const {
  if (field_ == nullptr || samples.size() == 0) {
    return start_.trust;
  }
  return trust::predictAverageTrust(config_, start_, samples.position_W.data(),
                                    samples.velocity_W.data(), samples.yaw_rad.data(),
                                    samples.size(), *field_);
}

bool TrustModelPredictor::beginTree(int nodes) const {
  if (field_ == nullptr || nodes < 1) {
    return false;
  }
  if (nodes_.size() < static_cast<size_t>(nodes)) {
    nodes_.resize(static_cast<size_t>(nodes));  // once: the node budget is fixed
  }
  nodes_[0] = trust::startPrediction(start_);
  return true;
}

double TrustModelPredictor::predictNode(int node, int parent,
                                        const planner::CandidateSamples& node_samples) const {
  trust::TrustPrediction& out = nodes_[static_cast<size_t>(node)];
  trust::predictTrustSegment(config_, nodes_[static_cast<size_t>(parent)],
                             node_samples.position_W.data(), node_samples.velocity_W.data(),
                             node_samples.yaw_rad.data(), node_samples.size(), *field_, &out);
  return out.averageTrust();
}

CycleDiagnostics cycleDiagnostics(const TrustSnapshot& trust, const CycleOutput& out,
                                  double clearance_m) {
  CycleDiagnostics d;
  if (trust.has_sample) {
    d.safety = trust.safety;
    d.visibility = trust.visibility;
  }
  if (trust.k > 0) {
    d.performance = trust.performance;
    d.capability = trust.capability;
  }
  d.clearance_m = clearance_m;
  const planner::PlannerStatus& s = out.status;
  d.planned = out.result != CycleResult::kStaleEsdf && s.error != planner::PlanError::kInvalidInput &&
              s.error != planner::PlanError::kNoField;
  if (!d.planned) {
    return d;
  }
  d.lambda_t = s.lambda_time;
  d.lambda_o = s.lambda_obstacle;
  d.safety_distance_m = s.safety_distance_m;
  d.trust_spread = s.trust_spread;
  d.selected = s.selected_node > 0;
  d.trust_decided = s.trust_decided;
  d.intent_distance_m = s.frechet_human_m;
  if (s.optimized) {
    d.optimizer_samples = s.optimizer_terms.samples;
    d.obstacle_active_samples = s.optimizer_terms.obstacle_active_samples;
  }
  return d;
}

PlannerStage::PlannerStage(const planner::PlannerConfig& planner, const PlannerStageConfig& stage,
                           const trust::TrustConfig& trust)
    : planner_(planner), stage_(stage), trust_config_(trust), predictor_(trust) {}

const CycleOutput& PlannerStage::cycle(double t_s, const VehicleStateSample& state,
                                       const DistanceField* field, double esdf_stamp_s,
                                       const planner::UnicycleCommand& command,
                                       const TrustSnapshot& trust) {
  out_.has_trajectory = false;
  out_.status = planner::PlannerStatus{};
  if (field == nullptr || !(t_s - esdf_stamp_s <= stage_.max_esdf_age_s)) {
    // Never plan into the unknown: the vehicle keeps its current plan, then brakes (fail-safe).
    ++stale_;
    out_.result = CycleResult::kStaleEsdf;
    out_.stale_esdf_count = stale_;
    out_.status.message = field == nullptr ? "no ESDF received yet" : "ESDF is stale";
    return out_;
  }
  FlatOutput measured;
  measured.position_W = state.position_W;
  measured.velocity_W = state.velocity_W;
  measured.acceleration_W = state.acceleration_W;
  planner::PlannerInput input;
  input.start = planner::replanStartState(current_, t_s, stage_.replan_latency_s, measured,
                                          state.yaw_rad);
  input.command = command;
  input.current = &current_;
  input.trust = trust.trust;
  input.field = field;
  predictor_.reset(trustStateFrom(trust_config_, trust), field);
  input.trust_predictor = &predictor_;
  planner::PlanResult r = planner_.plan(input);
  out_.status = r.status;
  out_.stale_esdf_count = stale_;
  if (r.has_trajectory) {
    current_ = r.trajectory;
    out_.trajectory = std::move(r.trajectory);
    out_.has_trajectory = true;
    switch (r.status.fallback) {
      case planner::Fallback::kNone: out_.result = CycleResult::kOk; break;
      case planner::Fallback::kPrimitivePath: out_.result = CycleResult::kFallbackPrimitive; break;
      case planner::Fallback::kBrake: out_.result = CycleResult::kFallbackBrake; break;
    }
  } else {
    out_.result = CycleResult::kNoTrajectory;
  }
  return out_;
}

}  // namespace trustfly::mission
