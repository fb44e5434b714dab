// Template bodies of the per-sample factors and of the forward prediction (included by
// trust_model.hpp; do not include directly). Kept in a header so a concrete `final` field type
// gets its queries inlined; trust_model.cpp instantiates them with DistanceField.
#pragma once

#include <algorithm>
#include <cmath>

namespace trustfly::trust {

template <class Field>
double visibilityFactorWith(const TrustConfig& config, const Eigen::Vector3d& position_W,
                            double yaw_rad, const Field& field, int* spheres_outside_field) {
  // SPEC 3.4: viewing target c = p + L (cos θ, sin θ, 0), so c - p = L (cos θ, sin θ, 0) and
  // |c - p| = L.
  const double range_m = config.visibility_range_m;
  const Eigen::Vector3d to_target(range_m * std::cos(yaw_rad), range_m * std::sin(yaw_rad), 0.0);
  const int n = config.visibility_spheres;
  const double inv_n = 1.0 / static_cast<double>(n);
  double occluded = 0.0;  // Σ max(0, r_i^2 - Ξ(c_i)^2)
  double total = 0.0;     // Σ r_i^2
  int outside = 0;
  for (int i = 1; i <= n; ++i) {
    const double psi = static_cast<double>(i) * inv_n;            // ψ_i = i/N
    const Eigen::Vector3d centre = position_W + psi * to_target;  // eq. (13)
    const double radius = config.visibility_rho * psi * range_m;  // eq. (13)
    const double radius_sq = radius * radius;
    total += radius_sq;
    // Written without branches on the data (occlusion flips unpredictably along a path).
    double xi = 0.0;
    const bool known = field.distance(centre, &xi);
    outside += known ? 0 : 1;  // unknown space is not an observed occluder: counted clear
    // Ξ is a distance: a centre inside an obstacle (negative signed distance) is fully occluded.
    xi = known ? std::max(xi, 0.0) : radius;
    occluded += std::max(0.0, radius_sq - xi * xi);  // eqs. (14)-(15)
  }
  if (spheres_outside_field != nullptr) {
    *spheres_outside_field = outside;
  }
  return total > 0.0 ? 1.0 - occluded / total : 1.0;  // eq. (15)
}

template <class Field>
std::optional<SampleFactors> sampleFactorsWith(const TrustConfig& config,
                                               const Eigen::Vector3d& position_W,
                                               const Eigen::Vector3d& velocity_W, double yaw_rad,
                                               const Field& field) {
  if (!position_W.allFinite() || !velocity_W.allFinite() || !std::isfinite(yaw_rad)) {
    return std::nullopt;
  }
  double clearance_m = 0.0;
  Eigen::Vector3d gradient_W = Eigen::Vector3d::Zero();
  if (!field.distanceAndGradient(position_W, &clearance_m, &gradient_W) ||
      !std::isfinite(clearance_m) || !gradient_W.allFinite()) {
    return std::nullopt;
  }
  SampleFactors factors;
  factors.clearance_m = clearance_m;
  factors.safety =
      safetyFactor(config, clearance_m, gradient_W, velocity_W, &factors.approach_speed_mps);
  factors.visibility =
      visibilityFactorWith(config, position_W, yaw_rad, field, &factors.spheres_outside_field);
  return factors;
}

template <class Field>
double predictAverageTrustWith(const TrustConfig& config, const TrustState& start,
                               const Eigen::Vector3d* positions_W,
                               const Eigen::Vector3d* velocities_W, const double* yaws_rad, int n,
                               const Field& field, TrustState* end_state) {
  if (n <= 0) {
    if (end_state != nullptr) {
      *end_state = start;
    }
    return start.trust;
  }
  TrustState state = start;  // fixed-size copy: no allocation
  double trust_sum = 0.0;
  for (int j = 0; j < n; ++j) {
    const std::optional<SampleFactors> factors =
        sampleFactorsWith(config, positions_W[j], velocities_W[j], yaws_rad[j], field);
    if (factors) {
      addTrustSample(config, &state, factors->safety, factors->visibility, 0.0);
    }
    trust_sum += state.trust;  // T(t_j): piecewise constant between updates, eq. (19)
  }
  if (end_state != nullptr) {
    *end_state = state;
  }
  return trust_sum / static_cast<double>(n);
}

template <class Field>
void predictTrustSegmentWith(const TrustConfig& config, const TrustState& start,
                             const Eigen::Vector3d* positions_W,
                             const Eigen::Vector3d* velocities_W, const double* yaws_rad, int n,
                             const Field& field, TrustPrediction* out) {
  out->end = start;
  out->trust_sum = 0.0;
  out->samples = n > 0 ? n : 0;
  for (int j = 0; j < n; ++j) {
    const std::optional<SampleFactors> factors =
        sampleFactorsWith(config, positions_W[j], velocities_W[j], yaws_rad[j], field);
    if (factors) {
      addTrustSample(config, &out->end, factors->safety, factors->visibility, 0.0);
    }
    out->trust_sum += out->end.trust;
  }
}

}  // namespace trustfly::trust
