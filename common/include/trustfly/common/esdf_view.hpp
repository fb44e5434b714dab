// Zero-copy read access to a published local ESDF (the LocalEsdf wire layout, SPEC 3.3):
// a dense float32 grid distance_m[size_x * size_y * size_z], index i = x + size_x * (y + size_y *
// z) (x fastest), origin_W = world position of the CENTRE of voxel (0, 0, 0), cubic voxels of edge
// resolution_m. Distances are signed: positive outside obstacles, negative inside.
//
// The view never copies or owns the buffer: the caller keeps the sample (e.g. a loaned DDS sample)
// alive while the view is used. Queries interpolate trilinearly between the 8 surrounding voxel
// centres; the gradient is the analytic gradient of that same interpolant, so it agrees with
// finite differences of distance() (it is discontinuous across voxel faces, the distance is not).
// The query domain is the box spanned by the voxel centres, [origin_W, origin_W + (size-1) * res]
// (with a 1e-9 voxel tolerance);
// outside it every query returns false and leaves its out-values untouched.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstddef>

#include "trustfly/common/distance_field.hpp"

namespace trustfly {

class EsdfView final : public DistanceField {
 public:
  EsdfView() = default;
  // An invalid layout (null data, any size < 2, non-finite origin, resolution <= 0) yields a view
  // with valid() == false on which every query returns false.
  EsdfView(const float* distance_m, const Eigen::Vector3i& size, const Eigen::Vector3d& origin_W,
           double resolution_m);

  // Rebinds the view to another buffer/layout (no allocation); returns valid().
  bool reset(const float* distance_m, const Eigen::Vector3i& size, const Eigen::Vector3d& origin_W,
             double resolution_m);

  bool valid() const { return data_ != nullptr; }
  const float* data() const { return data_; }
  const Eigen::Vector3i& size() const { return size_; }
  std::size_t numVoxels() const {
    return static_cast<std::size_t>(size_.x()) * size_.y() * size_.z();
  }
  const Eigen::Vector3d& origin() const { return origin_W_; }
  double resolution() const { return resolution_m_; }

  // True when p_W lies in the interpolation domain (the box of voxel centres); NaN -> false.
  bool contains(const Eigen::Vector3d& p_W) const {
    if (!valid()) {
      return false;
    }
    // A tolerance of 1e-9 voxel keeps the exact corners inside despite rounding of p_W.
    constexpr double kEps = 1e-9;
    const Eigen::Vector3d u = (p_W - origin_W_) * inv_resolution_;
    return u.x() >= -kEps && u.y() >= -kEps && u.z() >= -kEps && u.x() <= size_.x() - 1 + kEps &&
           u.y() <= size_.y() - 1 + kEps && u.z() <= size_.z() - 1 + kEps;
  }

  // Index of the voxel whose centre is nearest to p_W; false outside the grid.
  bool voxelIndex(const Eigen::Vector3d& p_W, Eigen::Vector3i* index) const;
  // World position of a voxel centre (no bounds check).
  Eigen::Vector3d voxelCenter(const Eigen::Vector3i& index) const {
    return origin_W_ + index.cast<double>() * resolution_m_;
  }
  // Raw stored value of voxel `index` [m]; false when the index is outside the grid.
  bool voxelValue(const Eigen::Vector3i& index, float* distance_m) const {
    if (!valid() || (index.array() < 0).any() || (index.array() >= size_.array()).any()) {
      return false;
    }
    *distance_m = at(index.x(), index.y(), index.z());
    return true;
  }
  // Raw value without checks: the caller guarantees 0 <= index < size.
  float voxelValueUnchecked(int x, int y, int z) const { return at(x, y, z); }

  bool distance(const Eigen::Vector3d& p_W, double* distance_m) const override {
    int i[3];
    double t[3];
    if (!cell(p_W, i, t)) {
      return false;
    }
    double c[8];
    corners(i, c);
    // Interpolate along x, then y, then z.
    const double c00 = c[0] + t[0] * (c[1] - c[0]);
    const double c10 = c[2] + t[0] * (c[3] - c[2]);
    const double c01 = c[4] + t[0] * (c[5] - c[4]);
    const double c11 = c[6] + t[0] * (c[7] - c[6]);
    const double c0 = c00 + t[1] * (c10 - c00);
    const double c1 = c01 + t[1] * (c11 - c01);
    *distance_m = c0 + t[2] * (c1 - c0);
    return true;
  }

  bool distanceAndGradient(const Eigen::Vector3d& p_W, double* distance_m,
                           Eigen::Vector3d* gradient_W) const override {
    int i[3];
    double t[3];
    if (!cell(p_W, i, t)) {
      return false;
    }
    double c[8];
    corners(i, c);
    const double c00 = c[0] + t[0] * (c[1] - c[0]);
    const double c10 = c[2] + t[0] * (c[3] - c[2]);
    const double c01 = c[4] + t[0] * (c[5] - c[4]);
    const double c11 = c[6] + t[0] * (c[7] - c[6]);
    const double c0 = c00 + t[1] * (c10 - c00);
    const double c1 = c01 + t[1] * (c11 - c01);
    *distance_m = c0 + t[2] * (c1 - c0);
    // d/dt of the same interpolant, scaled to metres by 1/resolution.
    const double dx00 = c[1] - c[0];
    const double dx10 = c[3] - c[2];
    const double dx01 = c[5] - c[4];
    const double dx11 = c[7] - c[6];
    const double dx0 = dx00 + t[1] * (dx10 - dx00);
    const double dx1 = dx01 + t[1] * (dx11 - dx01);
    const double dy0 = c10 - c00;
    const double dy1 = c11 - c01;
    gradient_W->x() = (dx0 + t[2] * (dx1 - dx0)) * inv_resolution_;
    gradient_W->y() = (dy0 + t[2] * (dy1 - dy0)) * inv_resolution_;
    gradient_W->z() = (c1 - c0) * inv_resolution_;
    return true;
  }

 private:
  float at(int x, int y, int z) const {
    return data_[static_cast<std::size_t>(x) +
                 static_cast<std::size_t>(size_.x()) *
                     (static_cast<std::size_t>(y) + static_cast<std::size_t>(size_.y()) * z)];
  }

  // Lower corner index and local coordinates in [0, 1] of the interpolation cell holding p_W.
  bool cell(const Eigen::Vector3d& p_W, int* i, double* t) const {
    if (!contains(p_W)) {
      return false;
    }
    for (int a = 0; a < 3; ++a) {
      const double u = (p_W[a] - origin_W_[a]) * inv_resolution_;
      int k = static_cast<int>(u);  // u > -1, so truncation gives k >= 0
      if (k > size_[a] - 2) {
        k = size_[a] - 2;  // the upper face belongs to the last cell (t = 1)
      }
      i[a] = k;
      t[a] = u - k;
    }
    return true;
  }

  // c[bx + 2 by + 4 bz] = value at (i + (bx, by, bz)).
  void corners(const int* i, double* c) const {
    const std::size_t sx = static_cast<std::size_t>(size_.x());
    const std::size_t sxy = sx * static_cast<std::size_t>(size_.y());
    const float* p = data_ + static_cast<std::size_t>(i[0]) + sx * static_cast<std::size_t>(i[1]) +
                     sxy * static_cast<std::size_t>(i[2]);
    c[0] = p[0];
    c[1] = p[1];
    c[2] = p[sx];
    c[3] = p[sx + 1];
    c[4] = p[sxy];
    c[5] = p[sxy + 1];
    c[6] = p[sxy + sx];
    c[7] = p[sxy + sx + 1];
  }

  const float* data_{nullptr};
  Eigen::Vector3i size_{0, 0, 0};
  Eigen::Vector3d origin_W_{Eigen::Vector3d::Zero()};
  double resolution_m_{1.0};
  double inv_resolution_{1.0};
};

}  // namespace trustfly
