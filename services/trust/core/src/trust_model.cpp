// MPD trust model, eqs. (10)-(19) of Zhuang et al. 2025; see trust_model.hpp for the contract.
#include "trustfly/trust/trust_model.hpp"

#include <algorithm>
#include <cmath>

namespace trustfly::trust {

TrustState initialTrustState(const TrustConfig& config) {
  TrustState state;
  state.trust = config.trust_initial;            // eq. (19): T(0) = α_h^C
  state.capability = config.capability_initial;  // eq. (18): C(0) = C_m^m
  return state;
}

TrustState makeTrustState(const TrustConfig& config, int k, double trust, double capability,
                          const double* safety_since_update, const double* visibility_since_update,
                          int count) {
  TrustState state = initialTrustState(config);
  state.k = k;
  state.trust = trust;
  state.capability = capability;
  const int keep = std::clamp(count, 0, config.window_samples - 1);
  for (int i = count - keep; i < count; ++i) {
    const auto head = static_cast<size_t>(state.window_head);
    state.window_safety[head] = safety_since_update[i];
    state.window_visibility[head] = visibility_since_update[i];
    state.window_head = (state.window_head + 1) % config.window_samples;
    ++state.window_count;
    ++state.samples_since_update;
    ++state.samples_total;
  }
  return state;
}

double ewmaSafety(const TrustConfig& config, const TrustState& state) {
  return detail::ewma(config, state, state.window_safety);
}

double ewmaVisibility(const TrustConfig& config, const TrustState& state) {
  return detail::ewma(config, state, state.window_visibility);
}

TrustUpdate addTrustSample(const TrustConfig& config, TrustState* state, double safety,
                           double visibility, double t_s) {
  TrustUpdate out;
  out.accepted = detail::addSample(config, state, safety, visibility, t_s, &out.updated);
  out.k = state->k;
  out.performance_safety = state->performance_safety;
  out.performance_visibility = state->performance_visibility;
  out.performance = state->performance;
  out.capability = state->capability;
  out.trust = state->trust;
  out.alpha_star = state->alpha_star;
  return out;
}

double safetyFactor(const TrustConfig& config, double clearance_m,
                    const Eigen::Vector3d& gradient_W, const Eigen::Vector3d& velocity_W,
                    double* approach_speed_mps) {
  double v_d = 0.0;
  const double s = detail::safety(config, clearance_m, gradient_W, velocity_W, &v_d);
  if (approach_speed_mps != nullptr) {
    *approach_speed_mps = v_d;
  }
  return s;
}

// The DistanceField entry points: an EsdfView (what the services pass) takes the dense-grid
// kernel, anything else one virtual query per sphere. Both give the same numbers (tested).
double visibilityFactor(const TrustConfig& config, const Eigen::Vector3d& position_W,
                        double yaw_rad, const DistanceField& field, int* spheres_outside_field) {
  if (const auto* grid = dynamic_cast<const EsdfView*>(&field)) {
    return visibilityFactorWith(config, position_W, yaw_rad, *grid, spheres_outside_field);
  }
  return visibilityFactorWith(config, position_W, yaw_rad, field, spheres_outside_field);
}

std::optional<SampleFactors> sampleFactors(const TrustConfig& config,
                                           const Eigen::Vector3d& position_W,
                                           const Eigen::Vector3d& velocity_W, double yaw_rad,
                                           const DistanceField& field) {
  if (const auto* grid = dynamic_cast<const EsdfView*>(&field)) {
    return sampleFactorsWith(config, position_W, velocity_W, yaw_rad, *grid);
  }
  return sampleFactorsWith(config, position_W, velocity_W, yaw_rad, field);
}

double predictAverageTrust(const TrustConfig& config, const TrustState& start,
                           const Eigen::Vector3d* positions_W, const Eigen::Vector3d* velocities_W,
                           const double* yaws_rad, int n, const DistanceField& field,
                           TrustState* end_state) {
  if (const auto* grid = dynamic_cast<const EsdfView*>(&field)) {
    return predictAverageTrustWith(config, start, positions_W, velocities_W, yaws_rad, n, *grid,
                                   end_state);
  }
  return predictAverageTrustWith(config, start, positions_W, velocities_W, yaws_rad, n, field,
                                 end_state);
}

void predictTrustSegment(const TrustConfig& config, const TrustPrediction& parent,
                         const Eigen::Vector3d* positions_W, const Eigen::Vector3d* velocities_W,
                         const double* yaws_rad, int n, const DistanceField& field,
                         TrustPrediction* out) {
  if (const auto* grid = dynamic_cast<const EsdfView*>(&field)) {
    predictTrustSegmentWith(config, parent, positions_W, velocities_W, yaws_rad, n, *grid, out);
    return;
  }
  predictTrustSegmentWith(config, parent, positions_W, velocities_W, yaws_rad, n, field, out);
}

void predictTrustSegment(const TrustConfig& config, const TrustState& start,
                         const Eigen::Vector3d* positions_W, const Eigen::Vector3d* velocities_W,
                         const double* yaws_rad, int n, const DistanceField& field,
                         TrustPrediction* out) {
  predictTrustSegment(config, startPrediction(start), positions_W, velocities_W, yaws_rad, n,
                      field, out);
}

double predictAverageTrust(const TrustConfig& config, const TrustState& start, const double* safety,
                           const double* visibility, int n, TrustState* end_state) {
  if (n <= 0) {
    if (end_state != nullptr) {
      *end_state = start;
    }
    return start.trust;
  }
  TrustState state = start;
  double trust_sum = 0.0;
  for (int j = 0; j < n; ++j) {
    bool updated = false;
    detail::addSample(config, &state, safety[j], visibility[j], 0.0, &updated);
    trust_sum += state.trust;
  }
  if (end_state != nullptr) {
    *end_state = state;
  }
  return trust_sum / static_cast<double>(n);
}

TrustFilter::TrustFilter(const TrustConfig& config)
    : config_(config), state_(initialTrustState(config)) {
  validateTrustConfig(config_);
}

TrustFilter::TrustFilter(const TrustConfig& config, const TrustState& start)
    : config_(config), state_(start) {
  validateTrustConfig(config_);
}

TrustModel::TrustModel(const TrustConfig& config) : config_(config) {
  validateTrustConfig(config_);
}

}  // namespace trustfly::trust
