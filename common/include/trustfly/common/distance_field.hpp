// Signed distance field interface shared by the trust model, the planner and the perception
// service. Implementations: EsdfView (reads a published LocalEsdf sample in place) and analytic
// fields used by tests.
#pragma once

#include <Eigen/Core>

namespace trustfly {

class DistanceField {
 public:
  virtual ~DistanceField() = default;

  // Signed distance [m] from p_W (world frame) to the nearest obstacle surface; negative inside
  // obstacles. Returns false (out-value untouched) when p_W lies outside the field's domain.
  virtual bool distance(const Eigen::Vector3d& p_W, double* distance_m) const = 0;

  // As distance(), plus the spatial gradient of the distance (world frame, unitless, points away
  // from the nearest obstacle).
  virtual bool distanceAndGradient(const Eigen::Vector3d& p_W, double* distance_m,
                                   Eigen::Vector3d* gradient_W) const = 0;
};

}  // namespace trustfly
