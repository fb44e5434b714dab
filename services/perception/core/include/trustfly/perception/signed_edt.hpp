// Exact signed Euclidean distance transform of a binary voxel grid in linear time:
// Felzenszwalb & Huttenlocher, "Distance Transforms of Sampled Functions" (ToC 2012), applied as
// three separable passes (z: two linear sweeps of the binary columns, done slice-wise; x and y:
// lower envelope of parabolas). Two transforms: to the nearest occupied voxel (for free voxels)
// and to the nearest free voxel (for occupied voxels). The second one is only run when some
// occupied voxel has no free face neighbour (otherwise every occupied voxel is at distance 1 from
// free space, exactly), and then only over the lines holding an occupied voxel.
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
  // plane, see LocalMapper). signed_inside false: occupied voxels read 0 instead (no inside
  // transform; the outside values are the same).
  void compute(const std::uint8_t* occupied, double resolution_m, float max_distance_m,
               const float* layer_bound_m, float* out_m, bool signed_inside = true);

  // Squared distances in voxel units from the last compute() (for tests): to the nearest occupied
  // voxel and (after a compute() with signed_inside) to the nearest free voxel; kInfinity when
  // none exists. The distance to occupied voxels is exact where it lies below its layer's clamp
  // (out_m clamps it) and 0 on occupied voxels; elsewhere it may read any value at or above the
  // clamp (sites that cannot matter are skipped).
  const std::vector<float>& squaredDistanceToOccupied() const { return out_sq_; }
  const std::vector<float>& squaredDistanceToFree() const;
  // Whether the last compute() needed the inside transform (an occupied voxel without a free
  // face neighbour in the window); false means every occupied voxel was at distance 1.
  bool lastComputeRanInside() const { return inside_ran_; }
  static constexpr float kInfinity = 1e20f;

  // One parabola of a lower envelope: apex v, f[v] + v^2 and f[v] (exact integers).
  struct Parabola {
    std::int32_t v;
    std::int32_t h;
    std::int32_t g;
  };

 private:
  // Outside transform. z: the 1-D distance per column as small integers (ColumnT: uint8_t when the
  // column is shorter than 255 voxels), 255 / max = no occupied voxel in the column.
  template <typename ColumnT>
  void passZColumns(const std::uint8_t* occupied);
  template <typename ColumnT>
  const ColumnT* columnDistances() const;
  // y: per line, the envelope over the columns that hold an occupied voxel (the only finite
  // sites), written along the strided line.
  template <typename ColumnT>
  void passYSites();
  // x: dense envelope along the contiguous rows, in place.
  void passXDense();
  // Inside transform (only when needed).
  bool hasInteriorVoxel(const std::uint8_t* occupied) const;
  void passZInside(const std::uint8_t* occupied);
  void passContiguousInside();
  void passStridedInside();
  // envelope1d restricted to the runs of non-zero entries (inside transform); in place.
  void envelopeRuns(float* f, int n);

  Eigen::Vector3i size_{1, 1, 1};
  std::size_t n_{1};
  std::vector<float> out_sq_;
  mutable std::vector<float> in_sq_;
  bool inside_ran_{true};
  mutable bool in_sq_valid_{true};
  std::vector<std::uint8_t> column_u8_;    // z-pass distance per voxel (columns < 255 voxels)
  std::vector<std::uint32_t> column_u32_;  // the same for taller columns
  std::vector<std::int32_t> sites_;        // per x: y of the columns holding an occupied voxel
  std::vector<std::int32_t> site_begin_;   // per x: offset into sites_ (size_x + 1 entries)
  std::vector<std::int32_t> x_sites_;      // the x with at least one such column
  std::int32_t x_site_count_{0};
  std::vector<std::uint8_t> row_occupied_;     // per x row (y, z): any occupied voxel
  std::vector<std::uint8_t> column_occupied_;  // per (x, z): any occupied voxel along y
  std::vector<float> block_;
  std::vector<Parabola> hull_;
  std::vector<std::int32_t> layer_keep_;  // per z: squared distance from which values clamp
};

}  // namespace trustfly::perception
