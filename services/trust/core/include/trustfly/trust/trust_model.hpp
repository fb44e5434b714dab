// MPD (machine-performance-dependent) human trust model for assistive aerial teleoperation.
// Zhuang et al., "Enhancing Human-Machine Collaboration: A Trust-Aware Trajectory Planning
// Framework for Assistive Aerial Teleoperation", Machines 2025, 13, 876; eqs. (4)-(19), with
// the resolutions of SPEC section 3.4.
//
// Two layers, same code:
//   * sampleFactors(): the per-sample safety S (10)-(12) and visibility F (13)-(15) from the
//     vehicle state and a DistanceField (the ESDF).
//   * addSample() / TrustFilter: the sliding-window EWMA (16), performance (17), capability (18)
//     and trust (19) with (6)-(8), updated once every N_w samples (Δk = N_w Δt).
// predictAverageTrust() runs both forward along a candidate path for the planner, starting from
// a given TrustState, without allocating.
//
// Nothing here throws or allocates after construction; only the config loaders throw
// (ConfigError, start-up only). No DDS.
#pragma once

#include <Eigen/Core>

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "trustfly/common/config.hpp"
#include "trustfly/common/distance_field.hpp"
#include "trustfly/common/esdf_view.hpp"

namespace trustfly::trust {

// Compile-time capacities so TrustState is a fixed-size value type (copyable, no heap).
inline constexpr int kMaxWindowSamples = 64;
inline constexpr int kMaxVisibilitySpheres = 64;

// How the velocity component towards the nearest obstacle enters (11)-(12).
enum class ApproachMode {
  kApproachOnly,  // SPEC 3.4 resolution: v_d <- max(v_d, 0); receding never lowers S.
  kLiteral,       // the paper literally: v_d squared, so receding lowers S as much as approach.
};

// How the planner's forward prediction (predictAverageTrust / predictTrustSegment on an
// EsdfView) evaluates the visibility spheres. The online filter (sampleFactors, the trust
// service and mission::TrustEstimator) is always exact.
enum class PredictionMode {
  kExact,  // the model's own arithmetic: bit-identical to sampleFactors() sample by sample.
  // AVX-512F CPUs only (elsewhere = kExact): trilinear sphere reads in float, 16 samples per
  // vector, and polynomial sin/cos/exp (double). Same equations; the measured error of the
  // predicted average trust is bounded in tests/unit/trust (test_trust_fast_prediction.cpp).
  // Deterministic: same inputs give the same bits; chained tree segments equal whole paths.
  kFast,
};

// Every parameter of the model. Defaults = the paper's Table 2 and sec. 6.1 values, and the
// SPEC 3.4 resolutions. YAML keys (under `trust:`) are given beside each field.
struct TrustConfig {
  // --- Sampling and window (sec. 4.1.2, SPEC 3.4) -----------------------------------------
  double sample_period_s = 0.05;  // Δt             sampling.sample_period_s   (0, 10]
  int window_samples = 20;        // N (N_w)        sampling.window_samples    [1, 64]
  double ewma_decay = 0.8;        // α of eq. (16)  sampling.ewma_decay        (0, 1]

  // --- Performance (17) ------------------------------------------------------------------
  double weight_safety = 0.5;      // ω_S            performance.weight_safety      [0, 1]
  double weight_visibility = 0.5;  // ω_F            performance.weight_visibility  [0, 1]
                                   // ω_S + ω_F = 1 is checked on load (|sum - 1| <= 1e-9).

  // --- Safety (10)-(12) ------------------------------------------------------------------
  // γ_s multiplies v_d^2/(2Δd) [m/s^2], so its unit is s^2/m.
  double safety_gamma_s2pm = 2.0;       // γ_s    safety.gamma_s2pm        [0, inf)
  double safety_min_distance_m = 0.01;  // ε      safety.min_distance_m    (0, 10]
  // safety.approach_mode: "approach_only" | "literal"
  ApproachMode approach_mode = ApproachMode::kApproachOnly;
  // In contact (ESDF distance <= 0) S = 0 regardless of velocity: the vehicle has hit
  // something, which no pilot would rate as safe. false = floor at ε and apply (12).
  bool safety_zero_in_collision = true;  // safety.zero_in_collision

  // --- Visibility (13)-(15) --------------------------------------------------------------
  int visibility_spheres = 20;      // N       visibility.spheres         [1, 64]
  double visibility_rho = 0.8;      // ρ       visibility.rho             (0, 10]
  double visibility_range_m = 3.0;  // L       visibility.range_m         (0, 100]
                                    // target c = p + L (cos θ, sin θ, 0), θ = camera yaw.

  // --- Capability (18) -------------------------------------------------------------------
  double capability_initial = 0.85;  // C_m^m = C(0)   capability.initial   (0, 10]
  double capability_rate = 0.02;     // α_m            capability.rate      [0, 1]

  // --- Trust (19) with (5)-(8), Table 2 ------------------------------------------------
  double trust_initial = 0.5;        // α_h^C = T(0)  human.trust_initial        [0, 10]
  double performance_factor = 0.92;  // α_h^P         human.performance_factor   [0, 10]
  double rate_increase = 0.09;       // α_h^+         human.rate_increase        [0, 1]
  double rate_decrease = 0.42;       // α_h^-         human.rate_decrease        [0, 1]
  // |Δ*P| <= dead_band counts as Δ*P = 0 in eq. (7) (α* = 0, T unchanged). 0 = literal.
  double dead_band = 1e-3;  // δ             human.dead_band            [0, 1]

  // --- Forward prediction (planner only) -------------------------------------------------
  PredictionMode prediction = PredictionMode::kFast;  // prediction.mode: "fast" | "exact"
};

// Reads a `trust:` section (the reader is positioned *at* that section; nested sections
// sampling/performance/safety/visibility/capability/human). Calls reader.finish() on every
// section it reads. Throws ConfigError naming the key on unknown, ill-typed or out-of-range keys.
TrustConfig loadTrustConfig(ConfigReader& reader);
// Reads the `trust:` section of a YAML file (other top-level sections are ignored so the same
// file can configure the service node). `overrides` are "dotted.key=value" strings relative to
// `trust:` (e.g. "human.rate_decrease=0.3"), applied before validation.
TrustConfig loadTrustConfigFile(const std::string& path);
TrustConfig loadTrustConfigFile(const std::string& path, const std::vector<std::string>& overrides);
// Defaults + overrides, without a file.
TrustConfig trustConfigWithOverrides(const std::vector<std::string>& overrides);
// Throws ConfigError if a programmatically built config is outside the ranges above.
void validateTrustConfig(const TrustConfig& config);

// One sample's factors and what they were computed from (for logging / the status topic).
struct SampleFactors {
  double safety = 1.0;              // S(k) in [0, 1], eq. (12)
  double visibility = 1.0;          // F(k) in [0, 1], eq. (15)
  double clearance_m = 0.0;         // Δd as queried (signed, before flooring), eq. (10)
  double approach_speed_mps = 0.0;  // v_d as used in (12) (after max(.,0) in approach-only mode)
  int spheres_outside_field = 0;    // spheres whose centre was outside the field: counted clear
};

// Full filter state: a fixed-size value type. Copy it to run "what if" predictions.
struct TrustState {
  int k = 0;                 // number of trust updates so far (eq. (19) index)
  double trust = 0.5;        // T(k) (= T(t) for t in [t_k, t_{k+1}))
  double capability = 0.85;  // C(k), eq. (18)
  // Values of the last update (NaN before the first update).
  double performance = std::numeric_limits<double>::quiet_NaN();             // P(Δk) (17)
  double performance_safety = std::numeric_limits<double>::quiet_NaN();      // P_S (16)
  double performance_visibility = std::numeric_limits<double>::quiet_NaN();  // P_F (16)
  double delta_star_performance = 0.0;                                       // Δ*P(k), eq. (8)
  double alpha_star = 0.0;                                                   // α*(k), eq. (7)
  // Sliding window of the most recent samples (ring buffer, newest at window_head - 1).
  int samples_since_update = 0;  // 0..N_w-1; an update fires when it reaches N_w
  int window_head = 0;           // next write index
  int window_count = 0;          // valid entries (<= N_w)
  std::array<double, kMaxWindowSamples> window_safety{};
  std::array<double, kMaxWindowSamples> window_visibility{};
  long long samples_total = 0;     // accepted samples since start
  long long samples_rejected = 0;  // addSample() inputs dropped (non-finite / outside [0,1])
  double last_sample_time_s = std::numeric_limits<double>::quiet_NaN();
};

// Result of one addSample().
struct TrustUpdate {
  bool accepted = false;  // false: the input was non-finite or outside [0,1]; state unchanged
                          // except samples_rejected
  bool updated = false;   // true: this sample closed a window and a trust update k happened
  int k = 0;
  double performance_safety = 0.0;      // P_S (16)  (current values; NaN before first update)
  double performance_visibility = 0.0;  // P_F (16)
  double performance = 0.0;             // P (17)
  double capability = 0.0;              // C(k) (18)
  double trust = 0.0;                   // T(k) (19)
  double alpha_star = 0.0;              // α*(k) (7)
};

// T(0) = α_h^C, C(0) = C_m^m, empty window.
TrustState initialTrustState(const TrustConfig& config);

// Rebuilds a TrustState from what a published trust message carries, for a consumer (planner,
// operator) that did not run the filter itself: the update count k, T(k), C(k) and the samples
// received since that update (oldest first, count < N_w; surplus oldest samples are dropped).
// Predictions from the result equal those from the publisher's own state (tested). With
// count = 0 the window is empty and the next update needs N_w new samples.
TrustState makeTrustState(const TrustConfig& config, int k, double trust, double capability,
                          const double* safety_since_update, const double* visibility_since_update,
                          int count);

// EWMA of eq. (16) over the window in `state` (newest sample weight α^0, the i-th newest
// α^{i-1}). Returns NaN when the window is empty. Exposed for tests and diagnostics.
double ewmaSafety(const TrustConfig& config, const TrustState& state);
double ewmaVisibility(const TrustConfig& config, const TrustState& state);

// Feeds one sample (S, F at time t_s) into the filter. Every N_w accepted samples the update of
// eqs. (16)-(19) runs on the last N_w samples, in this order (all with k-1 values on the right):
//   P_S, P_F (16); P = ω_S P_S + ω_F P_F (17);
//   Δ*P = α_h^P P - T(k-1) C(k-1) (8);  α* = α_h^+ / 0 / α_h^- for Δ*P >, within dead band, < 0
//   (7); ∂P = P / C(k-1) (6);  T(k) = (1 - α*) T(k-1) + α* α_h^P ∂P (19); C(k) = (1 - α_m) C(k-1) +
//   α_m P (18).
// Never throws, never allocates. t_s is only recorded (updates are counted in samples).
TrustUpdate addTrustSample(const TrustConfig& config, TrustState* state, double safety,
                           double visibility, double t_s);

// Safety factor (10)-(12) from a clearance and the field gradient at the vehicle.
// d = -Δd ĝ (ĝ = gradient / |gradient|) is the vector to the nearest obstacle, so
// v_d = v·d/Δd = -v·ĝ. A degenerate gradient (|g| < 1e-9) assumes the worst: v_d = |v|.
// Δd is floored at ε; distance <= 0 gives S = 0 when safety_zero_in_collision. Out-param
// approach_speed_mps (may be null) receives the v_d used.
double safetyFactor(const TrustConfig& config, double clearance_m,
                    const Eigen::Vector3d& gradient_W, const Eigen::Vector3d& velocity_W,
                    double* approach_speed_mps = nullptr);

// Visibility factor (13)-(15): spheres i = 1..N with ψ_i = i/N, centre c_i = p + ψ_i (c - p),
// radius r_i = ρ ψ_i |c - p|, c = p + L (cos θ, sin θ, 0);
// F = 1 - Σ max(0, r_i^2 - Ξ(c_i)^2) / Σ r_i^2, with Ξ = max(ESDF distance, 0) (a centre
// inside an obstacle is fully occluded). A centre outside the field's domain counts as clear
// (unknown space is not an observed occluder) and is counted in *spheres_outside_field.
double visibilityFactor(const TrustConfig& config, const Eigen::Vector3d& position_W,
                        double yaw_rad, const DistanceField& field,
                        int* spheres_outside_field = nullptr);

// Per-sample factors at the vehicle: std::nullopt when the vehicle position is outside the
// field's domain or any input is non-finite (the caller skips and counts the sample).
std::optional<SampleFactors> sampleFactors(const TrustConfig& config,
                                           const Eigen::Vector3d& position_W,
                                           const Eigen::Vector3d& velocity_W, double yaw_rad,
                                           const DistanceField& field);

// Forward prediction for the planner (eq. (25)'s T(ξ)).
// "Average trust of a candidate" := the arithmetic mean over the n samples j = 0..n-1 of
// T(t_j), where T(t_j) is the filter's trust *after* sample j has been processed, exactly as the
// online filter would hold it: sample j's S, F come from sampleFactors(positions[j],
// velocities[j], yaws[j]); T changes only at update instants (every N_w samples counted
// from `start`, so a partially filled window in `start` is continued), and is otherwise
// constant, eq. (19) second line. Samples whose factors fail (outside the field) are not fed
// to the filter but still count T at their instant. Samples must be Δt apart (not checked).
// n <= 0 returns start.trust. `end_state` (optional) receives the state after the last sample.
// No allocation, no throw. Cost: n (1 + N) field queries.
// config.prediction: kExact gives bit for bit the S, F of sampleFactors() (the online filter);
// kFast (the default) on an EsdfView with AVX-512F uses the fast kernel (see PredictionMode):
// the same samples are taken, |ΔS| <= 1e-14, |ΔF| <= 1e-6, |Δ average trust| <= 2e-7 (measured
// 1e-16, 2e-7, 3e-8; tests/unit/trust/test_trust_fast_prediction.cpp). Other fields: exact.
double predictAverageTrust(const TrustConfig& config, const TrustState& start,
                           const Eigen::Vector3d* positions_W, const Eigen::Vector3d* velocities_W,
                           const double* yaws_rad, int n, const DistanceField& field,
                           TrustState* end_state = nullptr);
// Same, from precomputed factors (S[j], F[j]).
double predictAverageTrust(const TrustConfig& config, const TrustState& start, const double* safety,
                           const double* visibility, int n, TrustState* end_state = nullptr);

// Segment form of the forward prediction, for tree-structured candidates (root-to-node paths
// of the planner share their prefixes): each tree edge is run once, continuing its parent's
// prediction, so every node holds the prediction of its whole root-to-node path. The sum is
// continued in sample order, hence for a path made of segments s_1..s_m
//   chained.trust_sum / chained.samples == predictAverageTrust(concatenated samples)
// bit for bit, and chained.end equals the whole-path end state (tested), in both prediction
// modes (every sample's factors depend on that sample only).
struct TrustPrediction {
  double trust_sum = 0.0;  // Σ_j T(t_j) over all samples from the start state
  int samples = 0;         // their number
  TrustState end;          // state after the last sample (the start state if none)
  // T(ξ) of eq. (25): the average trust over the samples; end.trust when there are none.
  double averageTrust() const {
    return samples > 0 ? trust_sum / static_cast<double>(samples) : end.trust;
  }
};
// The empty prediction at `start` (the root of a tree).
inline TrustPrediction startPrediction(const TrustState& start) {
  TrustPrediction p;
  p.end = start;
  return p;
}
// Continues `parent` with n more samples into *out (out may alias parent). No allocation.
void predictTrustSegment(const TrustConfig& config, const TrustPrediction& parent,
                         const Eigen::Vector3d* positions_W, const Eigen::Vector3d* velocities_W,
                         const double* yaws_rad, int n, const DistanceField& field,
                         TrustPrediction* out);
// Same from a bare state (= startPrediction(start)).
void predictTrustSegment(const TrustConfig& config, const TrustState& start,
                         const Eigen::Vector3d* positions_W, const Eigen::Vector3d* velocities_W,
                         const double* yaws_rad, int n, const DistanceField& field,
                         TrustPrediction* out);

// Inlined variants of visibilityFactor / sampleFactors / predictAverageTrust for a concrete
// field type (defined in trust_model_impl.hpp, included below). Same results as the
// DistanceField versions (which are these, instantiated with DistanceField); with a `final`
// Field class the compiler devirtualises and inlines the 1 + N queries per sample. For
// EsdfView (the published local ESDF) the visibility runs a dense-grid kernel with bit-identical
// results (see trust_model_impl.hpp); the DistanceField entry points above detect an EsdfView
// at run time (one dynamic_cast per call) and take that path too.
template <class Field>
double visibilityFactorWith(const TrustConfig& config, const Eigen::Vector3d& position_W,
                            double yaw_rad, const Field& field,
                            int* spheres_outside_field = nullptr);
template <class Field>
std::optional<SampleFactors> sampleFactorsWith(const TrustConfig& config,
                                               const Eigen::Vector3d& position_W,
                                               const Eigen::Vector3d& velocity_W, double yaw_rad,
                                               const Field& field);
template <class Field>
void predictTrustSegmentWith(const TrustConfig& config, const TrustPrediction& parent,
                             const Eigen::Vector3d* positions_W,
                             const Eigen::Vector3d* velocities_W, const double* yaws_rad, int n,
                             const Field& field, TrustPrediction* out);
template <class Field>
double predictAverageTrustWith(const TrustConfig& config, const TrustState& start,
                               const Eigen::Vector3d* positions_W,
                               const Eigen::Vector3d* velocities_W, const double* yaws_rad, int n,
                               const Field& field, TrustState* end_state = nullptr);

// Convenience wrapper owning a config and a state (online use, replay).
class TrustFilter {
 public:
  explicit TrustFilter(const TrustConfig& config);  // validates; throws ConfigError
  TrustFilter(const TrustConfig& config, const TrustState& start);

  TrustUpdate addSample(double safety, double visibility, double t_s) {
    return addTrustSample(config_, &state_, safety, visibility, t_s);
  }
  const TrustState& state() const { return state_; }
  const TrustConfig& config() const { return config_; }
  void reset() { state_ = initialTrustState(config_); }

 private:
  TrustConfig config_;
  TrustState state_;
};

// Object form of the free functions above, for callers that keep one validated config.
class TrustModel {
 public:
  explicit TrustModel(const TrustConfig& config);  // validates; throws ConfigError
  const TrustConfig& config() const { return config_; }
  TrustState initialState() const { return initialTrustState(config_); }

  std::optional<SampleFactors> sampleFactors(const Eigen::Vector3d& position_W,
                                             const Eigen::Vector3d& velocity_W, double yaw_rad,
                                             const DistanceField& field) const {
    return trust::sampleFactors(config_, position_W, velocity_W, yaw_rad, field);
  }
  TrustUpdate addSample(TrustState* state, double safety, double visibility, double t_s) const {
    return addTrustSample(config_, state, safety, visibility, t_s);
  }
  double predictAverageTrust(const TrustState& start, const Eigen::Vector3d* positions_W,
                             const Eigen::Vector3d* velocities_W, const double* yaws_rad, int n,
                             const DistanceField& field, TrustState* end_state = nullptr) const {
    return trust::predictAverageTrust(config_, start, positions_W, velocities_W, yaws_rad, n, field,
                                      end_state);
  }

 private:
  TrustConfig config_;
};

}  // namespace trustfly::trust

#include "trustfly/trust/trust_model_impl.hpp"  // IWYU pragma: export
