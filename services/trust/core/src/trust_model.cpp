// MPD trust model, eqs. (10)-(19) of Zhuang et al. 2025; see trust_model.hpp for the contract.
#include "trustfly/trust/trust_model.hpp"

#include <algorithm>
#include <cmath>

namespace trustfly::trust {

namespace {

bool isUnit(double x) { return std::isfinite(x) && x >= 0.0 && x <= 1.0; }

// Weighted mean of eq. (16) over the ring buffer, newest first with weights α^{i-1}.
// Written as x_newest + Σ w (x_i - x_newest) / Σ w: mathematically the same, but a constant
// window returns exactly that constant (no rounding in Σ w x / Σ w).
double ewma(const TrustConfig& config, const TrustState& state,
            const std::array<double, kMaxWindowSamples>& window) {
  const int n_w = config.window_samples;
  if (state.window_count <= 0) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  int index = (state.window_head - 1 + n_w) % n_w;
  const double newest = window[static_cast<size_t>(index)];
  double weight = 1.0;  // α^{i-1}, i = 1 for the newest sample
  double weight_sum = 0.0;
  double deviation_sum = 0.0;
  for (int i = 0; i < state.window_count; ++i) {
    deviation_sum += weight * (window[static_cast<size_t>(index)] - newest);
    weight_sum += weight;
    weight *= config.ewma_decay;
    index = (index - 1 + n_w) % n_w;
  }
  return newest + deviation_sum / weight_sum;
}

}  // namespace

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
  return ewma(config, state, state.window_safety);
}

double ewmaVisibility(const TrustConfig& config, const TrustState& state) {
  return ewma(config, state, state.window_visibility);
}

TrustUpdate addTrustSample(const TrustConfig& config, TrustState* state, double safety,
                           double visibility, double t_s) {
  TrustUpdate out;
  if (!isUnit(safety) || !isUnit(visibility)) {
    ++state->samples_rejected;  // dropped and counted, never propagated (STYLE)
  } else {
    out.accepted = true;
    const int n_w = config.window_samples;
    const auto head = static_cast<size_t>(state->window_head);
    state->window_safety[head] = safety;
    state->window_visibility[head] = visibility;
    state->window_head = (state->window_head + 1) % n_w;
    state->window_count = std::min(state->window_count + 1, n_w);
    ++state->samples_total;
    state->last_sample_time_s = t_s;

    if (++state->samples_since_update >= n_w) {
      // A trust update k: the window [t_{k-1}, t_k] of N_w samples is complete.
      state->samples_since_update = 0;
      const double c_prev = state->capability;  // C(k-1)
      const double t_prev = state->trust;       // T(k-1)

      const double p_s = ewmaSafety(config, *state);                                 // eq. (16)
      const double p_f = ewmaVisibility(config, *state);                             // eq. (16)
      const double p = config.weight_safety * p_s + config.weight_visibility * p_f;  // eq. (17)

      // eq. (8): Δ*P(k) = α_h^P P(Δk) - T(k-1) C(k-1).
      const double delta_star = config.performance_factor * p - t_prev * c_prev;
      // eq. (7), with a dead band standing for "= 0" (exact zero never happens in floats).
      double alpha_star = 0.0;
      if (delta_star > config.dead_band) {
        alpha_star = config.rate_increase;
      } else if (delta_star < -config.dead_band) {
        alpha_star = config.rate_decrease;
      }
      // eq. (6): ∂P_k = P(Δk) / C(k-1). C stays > 0: it is a convex combination of C(0) > 0
      // and P >= 0, and P = 0 with α_m = 1 is the only way to reach 0; guard it anyway.
      const double partial_p = c_prev > 1e-12 ? p / c_prev : 0.0;
      // eq. (19): T(k) = (1 - α*) T(k-1) + α* α_h^P ∂P_k.
      state->trust =
          (1.0 - alpha_star) * t_prev + alpha_star * config.performance_factor * partial_p;
      // eq. (18): C(k) = (1 - α_m) C(k-1) + α_m P(Δk).
      state->capability = (1.0 - config.capability_rate) * c_prev + config.capability_rate * p;

      state->performance_safety = p_s;
      state->performance_visibility = p_f;
      state->performance = p;
      state->delta_star_performance = delta_star;
      state->alpha_star = alpha_star;
      ++state->k;
      out.updated = true;
    }
  }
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
  // eq. (11): v_d = v·d/Δd with d = -Δd ĝ the vector to the nearest obstacle, i.e. v_d = -v·ĝ.
  const double gradient_norm = gradient_W.norm();
  double v_d = gradient_norm > 1e-9 ? -velocity_W.dot(gradient_W) / gradient_norm
                                    : velocity_W.norm();  // no direction known: worst case
  if (config.approach_mode == ApproachMode::kApproachOnly) {
    v_d = std::max(v_d, 0.0);  // SPEC 3.4: only approach counts
  }
  if (approach_speed_mps != nullptr) {
    *approach_speed_mps = v_d;
  }
  if (clearance_m <= 0.0 && config.safety_zero_in_collision) {
    return 0.0;
  }
  // eq. (10) with Δd floored at ε, then eq. (12): S = exp(-γ_s v_d^2 / (2 Δd)).
  const double delta_d = std::max(clearance_m, config.safety_min_distance_m);
  return std::exp(-config.safety_gamma_s2pm * v_d * v_d / (2.0 * delta_d));
}

double visibilityFactor(const TrustConfig& config, const Eigen::Vector3d& position_W,
                        double yaw_rad, const DistanceField& field, int* spheres_outside_field) {
  return visibilityFactorWith(config, position_W, yaw_rad, field, spheres_outside_field);
}

std::optional<SampleFactors> sampleFactors(const TrustConfig& config,
                                           const Eigen::Vector3d& position_W,
                                           const Eigen::Vector3d& velocity_W, double yaw_rad,
                                           const DistanceField& field) {
  return sampleFactorsWith(config, position_W, velocity_W, yaw_rad, field);
}

double predictAverageTrust(const TrustConfig& config, const TrustState& start,
                           const Eigen::Vector3d* positions_W, const Eigen::Vector3d* velocities_W,
                           const double* yaws_rad, int n, const DistanceField& field,
                           TrustState* end_state) {
  return predictAverageTrustWith(config, start, positions_W, velocities_W, yaws_rad, n, field,
                                 end_state);
}

void predictTrustSegment(const TrustConfig& config, const TrustState& start,
                         const Eigen::Vector3d* positions_W, const Eigen::Vector3d* velocities_W,
                         const double* yaws_rad, int n, const DistanceField& field,
                         TrustPrediction* out) {
  predictTrustSegmentWith(config, start, positions_W, velocities_W, yaws_rad, n, field, out);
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
    addTrustSample(config, &state, safety[j], visibility[j], 0.0);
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
