// Perception core (SPEC 3.3): integrates world-frame point clouds into
//  (a) a robot-centric occupancy window (log-odds, ray-cast free space, hits occupied) that
//      scrolls with the vehicle by whole voxels and keeps the overlap,
//  (b) an exact signed ESDF over that window (SignedEdt, three separable linear passes), written
//      straight into a caller-given buffer in the LocalEsdf wire layout (x fastest, origin = centre
//      of voxel (0,0,0)), and
//  (c) the persistent global OctoMap, fed incrementally with bounded work per cloud.
// No DDS here; the node calls recenter + integrate + computeEsdf once per cloud.
//
// Voxel lattice: voxel g (integer, per axis) spans [g * res, (g + 1) * res) in the world frame,
// centre (g + 0.5) * res; the same lattice as OctoMap at this resolution.
//
// Ground: the plane z = ground_z_m is known analytically (the vehicle flies at 0.3..2.7 m and
// the sensor sees the ground). Sensor returns within ground_hit_tolerance_m of the plane are
// never integrated as hits (their rays still clear space), so the ESDF measures the obstacles
// that occlude and threaten (the trees as perceived), which is what the trust model's S and F
// (eqs. 10-15) need; the planner keeps the ground and the altitude band as its own constraints.
// With ground_as_obstacle the ESDF is min(EDT of the sensed voxels, z - ground_z_m) instead,
// exact for the plane and negative below it.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "trustfly/perception/global_map.hpp"
#include "trustfly/perception/signed_edt.hpp"

namespace trustfly::perception {

// Floats in one LocalEsdf sample (128 x 128 x 32, 2 MiB): the largest window the wire carries.
constexpr std::size_t kLocalEsdfCapacityFloats = 128u * 128u * 32u;

// One point cloud in the WORLD frame (the sensor pose already applied). Points are interleaved
// float x, y, z [m] (point_stride_floats >= 3 allows padded layouts such as PointCloud2), read in
// place without copying.
struct PointCloudInput {
  double stamp_s{0.0};  // sim time of the capture
  Eigen::Vector3d sensor_origin_W{Eigen::Vector3d::Zero()};
  const float* points_xyz{nullptr};
  std::size_t num_points{0};
  std::size_t point_stride_floats{3};
};

// Counters since construction; the node publishes them on its status.
struct MapperStats {
  std::uint64_t clouds_integrated{0};
  std::uint64_t clouds_dropped_out_of_order{0};  // stamp older than the last integrated one
  std::uint64_t clouds_rejected_malformed{0};    // non-finite points/origin/stamp, null data
  std::uint64_t clouds_rejected_oversize{0};     // num_points > max_points
  std::uint64_t points_non_finite_skipped{0};    // with non_finite_points: skip
  std::uint64_t points_integrated{0};
  std::uint64_t rays_cast{0};
  std::uint64_t rays_deduplicated{0};  // ended in a voxel another ray of the cloud started from
  std::uint64_t rays_bundled{0};       // stopped at a checkpoint voxel another ray continued from
  std::uint64_t voxel_visits{0};
  std::uint64_t window_shifts{0};
  std::uint64_t esdf_computations{0};
  std::uint64_t shadow_voxels_last{0};  // unknown voxels taken as occupied by the last ESDF
  std::uint64_t octomap_writes{0};
  double last_stamp_s{-1e300};
};

class LocalMapper {
 public:
  struct Config {
    // Window (LocalEsdf capacity is 128 x 128 x 32 floats).
    int size_x_voxels{128};
    int size_y_voxels{128};
    int size_z_voxels{32};
    double resolution_m{0.1};
    // World z of the bottom face of layer 0 when the window does not follow z: the default
    // [-0.1, 3.1] m covers the 0.3..2.7 m flight band with 0.4 m margin above and the ground
    // plane plus one layer below it (so interpolation at z = 0 stays inside the window).
    double z_min_m{-0.1};
    bool follow_z{false};
    // Ray casting.
    double max_range_m{10.0};  // longer returns clear space up to this range, no hit
    double min_range_m{0.05};  // shorter returns (sensor body) are ignored
    // Rays are cast from their end towards the sensor; once a ray has crossed this many consecutive
    // voxels that another ray of the same cloud already cleared, it stops: rays converge at the
    // sensor, so the rest is almost all shared (voxblox's "fast" integrator idea). Approximate:
    // a diverging ray leaves the voxels between it and its neighbours unobserved (unknown, never
    // wrongly free or occupied). Measured in the dense-forest bench: 1 halves the voxel visits but
    // leaves ~half the ray samples unknown, so the default is 0 = exact ray casting.
    int ray_early_stop_voxels{0};
    // Cast one ray per voxel of (window-clipped) ray ends: rays ending in the same voxel cross
    // nearly the same voxels; likewise near the sensor, where rays crossing the same voxel on a
    // checkpoint shell (64, 32, 16, 8 voxels out) continue as one (ray bundling). false = cast
    // every ray exactly.
    bool dedupe_rays{true};
    // Log-odds occupancy (OctoMap p_hit 0.7 / p_miss 0.4; clamped so obstacles appear in one
    // cloud).
    double log_odds_hit{0.85};
    double log_odds_miss{-0.4};
    double log_odds_min{-0.8};  // > -log_odds_hit: one hit flips a free voxel
    double log_odds_max{2.0};   // a vanished obstacle clears after 6 misses
    double occupied_threshold_log_odds{0.0};
    // Unknown (never observed) voxels in the ESDF: "free" or "occupied".
    std::string unknown_as{"free"};
    // With unknown_as "free": unknown voxels within this distance [m] of an occupied voxel count
    // as occupied in the ESDF (not in the map). An obstacle seen from one side goes on behind
    // what the sensor saw: a trunk's far side, or its lower part while the vehicle descends past
    // it, is unknown, and taking it as free let the vehicle graze trunks it flew around (the
    // forward camera sees 90 degrees; a trunk beside the vehicle is out of view). 0 = off.
    double unknown_near_obstacle_m{0.3};
    // Ground plane in the ESDF as an analytic obstacle (its returns are never hits either way).
    bool ground_as_obstacle{false};
    double ground_z_m{0.0};
    double ground_hit_tolerance_m{0.05};
    // ESDF values are clamped to [-max_distance_m, max_distance_m].
    double max_distance_m{10.0};
    // Input validation.
    int max_points{65536};
    std::string non_finite_points{"reject"};  // "reject" the cloud or "skip" the point
    GlobalMap::Config global_map;
  };

  explicit LocalMapper(const Config& config);
  ~LocalMapper();

  const Config& config() const { return config_; }
  const MapperStats& stats() const { return stats_; }

  // Integrates one cloud. Returns false (counted in stats, *error set, map untouched) for a
  // malformed or oversize cloud or one older than the last integrated one. Never throws.
  bool integrate(const PointCloudInput& cloud, std::string* error);

  // Moves the window so that vehicle_W sits at its centre (x, y; z too with follow_z), by whole
  // voxels; voxels in the overlap keep their state, new ones start unknown. Non-finite input is
  // ignored. Returns true when the window moved.
  bool recenter(const Eigen::Vector3d& vehicle_W);

  // Window layout (what LocalEsdf carries).
  Eigen::Vector3i size() const { return size_; }
  std::size_t numVoxels() const { return n_; }
  double resolution() const { return config_.resolution_m; }
  // World position of the centre of voxel (0, 0, 0).
  Eigen::Vector3d origin() const;
  // Integer lattice index of voxel (0, 0, 0) of the window.
  const Eigen::Vector3i& windowOffset() const { return offset_; }

  // Signed ESDF of the current window into out_m (capacity floats, wire layout). False when
  // capacity < numVoxels(). Never allocates, never throws.
  bool computeEsdf(float* out_m, std::size_t capacity);

  // Centres of the occupied voxels of the window (world frame), for display. Clears *out first;
  // reuses its capacity.
  void occupiedVoxels(std::vector<Eigen::Vector3f>* out) const;

  // Occupancy of window voxel (x, y, z): 1 occupied, 0 free, -1 unknown or outside.
  int voxelState(int x, int y, int z) const;
  // As voxelState() for the voxel holding p_W.
  int stateAt(const Eigen::Vector3d& p_W) const;

  // Commits every pending change to the global map and writes it as .bt.
  bool saveOctomap(const std::string& path, std::string* error);
  GlobalMap& globalMap() { return global_; }

 private:
  std::size_t index(int x, int y, int z) const {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(size_.x()) *
               (static_cast<std::size_t>(y) + static_cast<std::size_t>(size_.y()) * z);
  }
  bool occupiedForEsdf(std::size_t i) const;
  void castRay(const Eigen::Vector3f& from_g, const Eigen::Vector3f& to_g);
  // Global-map commit of voxel i (window index) if its state changed; returns writes done.
  int commitVoxel(std::size_t i);
  void syncGlobal(int max_writes, int max_voxels);
  // scratch_occ_ = occupied_ plus the unknown voxels within unknown_near_obstacle_m of an
  // occupied one; returns how many were added.
  std::uint64_t markUnknownNearObstacles();
  Eigen::Vector3d voxelCenter(std::size_t i) const;

  Config config_;
  Eigen::Vector3i size_;
  std::size_t n_{0};
  Eigen::Vector3i offset_{Eigen::Vector3i::Zero()};
  float hit_;
  float miss_;
  float lo_min_;
  float lo_max_;
  float threshold_;
  bool unknown_occupied_;
  bool skip_non_finite_;

  std::vector<float> log_odds_;          // kUnknown when never observed
  std::vector<std::uint8_t> ray_start_;  // frame of the last ray cast from this voxel
  bool dedupe_rays_{true};
  std::vector<std::uint8_t> stamp_;      // 2 * frame (+1 for a hit): one update per voxel per cloud
  std::vector<std::uint8_t> committed_;  // state last written to the global map
  std::vector<float> scratch_f_;
  std::vector<std::uint8_t> scratch_u8_;
  std::vector<std::uint8_t> occupied_;  // occupancy for the ESDF (unknown_as applied), live
  std::vector<std::uint8_t> scratch_occ_;
  std::vector<float> layer_bound_m_;
  // Ball of radius unknown_near_obstacle_m in voxels as x spans [-half_width, half_width] of
  // the rows (dy, dz); empty when off.
  struct NearSpan {
    int dy;
    int dz;
    int half_width;
  };
  std::vector<NearSpan> near_spans_;
  int near_max_half_width_{0};
  std::vector<std::uint8_t> near_dilated_;  // one row dilated along x by 0..max half width
  std::vector<Eigen::Vector3f> ray_end_g_;  // per point: ray start in grid units
  std::vector<std::uint8_t> ray_flags_;     // per point: 1 cast (hit), 2 cast (no hit), 0 skip
  std::uint32_t frame_{0};
  std::size_t sweep_cursor_{0};
  SignedEdt edt_;
  GlobalMap global_;
  MapperStats stats_;
};

}  // namespace trustfly::perception
