// Exact signed Euclidean distance transform of a binary voxel grid in linear time:
// Felzenszwalb & Huttenlocher, "Distance Transforms of Sampled Functions" (ToC 2012), applied as
// three separable passes (z: two linear sweeps of the binary columns, done slice-wise; x and y:
// lower envelope of parabolas). Two transforms run side by side: to the nearest occupied voxel (for
// free voxels) and to the nearest free voxel (for occupied voxels); the inside one skips every line
// without an occupied voxel, so its cost follows the obstacle volume.
//
// Voxel convention (documented in services/perception/README.md): an occupied voxel is one that
// contains obstacle matter (a sensor return fell inside it), so the surface passes within half a
// voxel of its centre. The boundary layer of occupied voxels is therefore the zero level set:
//   free voxel:      +d_occ * res           (d_occ: centre distance to the nearest occupied voxel)
//   occupied voxel:  -(d_free - 1) * res    (0 on the boundary layer, negative deeper inside)
// which is continuous across the boundary (..., +2, +1, 0, -1, ... voxels) and unbiased against
// the true surface (the surface lies uniformly within +-res/2 of the boundary centres).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace trustfly::perception {

class SignedEdt {
 public:
  // Allocates every buffer once; compute() never allocates.
  explicit SignedEdt(const Eigen::Vector3i& size = Eigen::Vector3i(1, 1, 1));
  void resize(const Eigen::Vector3i& size);
  const Eigen::Vector3i& size() const { return size_; }
  std::size_t numVoxels() const { return n_; }

  // occupied[i] != 0 marks an obstacle voxel (index x fastest). Writes out_m[i] (capacity
  // numVoxels()): +d_occ * res for free voxels, -(d_free - 1) * res for occupied ones, with d_*
  // the centre-to-centre distance in voxels (see the convention above); clamped to
  // [-max_distance_m, max_distance_m] (also the value when no voxel of the other kind exists). If
  // layer_bound_m is not null, out_m = min(out_m, layer_bound_m[z]) per z layer (analytic ground
  // plane, see LocalMapper).
  void compute(const std::uint8_t* occupied, double resolution_m, float max_distance_m,
               const float* layer_bound_m, float* out_m);

  // Squared distances in voxel units from the last compute() (for tests): to the nearest occupied
  // voxel and to the nearest free voxel; kInfinity when none exists.
  const std::vector<float>& squaredDistanceToOccupied() const { return out_sq_; }
  const std::vector<float>& squaredDistanceToFree() const { return in_sq_; }
  static constexpr float kInfinity = 1e20f;

 private:
  void passZBinary(const std::uint8_t* occupied);
  void passContiguous(std::vector<float>* grid, bool inside);
  // FH along the axis with the given stride over every line; `inside` selects the run-limited
  // envelope of the inside transform.
  void passStrided(std::vector<float>* grid, int length, std::size_t stride, int outer_count,
                   std::size_t outer_stride, int inner_count, bool inside);
  static constexpr int kBlock = 16;  // neighbouring lines gathered together (one cache line)
  // 1-D lower envelope of parabolas (exact integer arithmetic); d may alias f.
  void envelope1d(const float* f, int n, float* d);
  // envelope1d restricted to the runs of non-zero entries (inside transform).
  void envelopeRuns(const float* f, int n, float* d);

  Eigen::Vector3i size_{1, 1, 1};
  std::size_t n_{1};
  std::vector<float> out_sq_;
  std::vector<float> in_sq_;
  std::vector<std::uint8_t> row_occupied_;     // per x row (y, z): any occupied voxel
  std::vector<std::uint8_t> column_occupied_;  // per (x, z): any occupied voxel along y
  std::vector<float> block_;
  std::vector<std::int64_t> hull_v_;  // apex
  std::vector<std::int64_t> hull_h_;  // f[apex] + apex^2
  std::vector<std::int64_t> hull_g_;  // f[apex]
};

}  // namespace trustfly::perception
