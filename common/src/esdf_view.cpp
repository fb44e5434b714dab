#include "trustfly/common/esdf_view.hpp"

namespace trustfly {

EsdfView::EsdfView(const float* distance_m, const Eigen::Vector3i& size,
                   const Eigen::Vector3d& origin_W, double resolution_m) {
  reset(distance_m, size, origin_W, resolution_m);
}

bool EsdfView::reset(const float* distance_m, const Eigen::Vector3i& size,
                     const Eigen::Vector3d& origin_W, double resolution_m) {
  const bool ok = distance_m != nullptr && (size.array() >= 2).all() && origin_W.allFinite() &&
                  std::isfinite(resolution_m) && resolution_m > 0.0;
  if (!ok) {
    data_ = nullptr;
    size_.setZero();
    return false;
  }
  data_ = distance_m;
  size_ = size;
  origin_W_ = origin_W;
  resolution_m_ = resolution_m;
  inv_resolution_ = 1.0 / resolution_m;
  return true;
}

bool EsdfView::voxelIndex(const Eigen::Vector3d& p_W, Eigen::Vector3i* index) const {
  if (!valid() || !p_W.allFinite()) {
    return false;
  }
  Eigen::Vector3i k;
  for (int a = 0; a < 3; ++a) {
    const double u = std::floor((p_W[a] - origin_W_[a]) * inv_resolution_ + 0.5);
    if (u < 0.0 || u > size_[a] - 1) {
      return false;
    }
    k[a] = static_cast<int>(u);
  }
  *index = k;
  return true;
}

}  // namespace trustfly
