// Forward depth sensor (SPEC 3.2): a pinhole camera whose rays are cast analytically against
// the tree cylinders (finite height, top cap included) and the ground plane z = 0.
//
// Camera frame C is FLU like the body (x forward along the optical axis, y left, z up). By
// default the camera is stabilised: it takes the vehicle's yaw only (follow_body_tilt = false);
// with follow_body_tilt it takes the full body attitude. Pixel (u, v), u = 0 the leftmost
// column and v = 0 the top row, looks along normalise(1, -(u + 0.5 - W/2) / f_x,
// -(v + 0.5 - H/2) / f_y) with f_x = (W/2) / tan(hfov/2), f_y = (H/2) / tan(vfov/2).
// Range is the Euclidean length along the ray; only hits with range <= max_range_m (after
// noise) are returned, as float points in the world frame.
//
// Cost: with the level camera, all pixels of one column share one azimuth, so each tree is
// binned once per frame into the columns its angular extent can reach (conservatively, one
// column of margin) and a ray tests only its column's trees. With follow_body_tilt a column's
// rays still share one plane through the camera centre; a tree joins the column when that plane
// passes within its radius of the trunk axis (and the trunk is not behind the camera).
#pragma once

#include "trustfly/common/forest.hpp"
#include "trustfly/common/prng.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace trustfly::simulator {

struct DepthSensorConfig {
  double horizontal_fov_deg{90.0};
  double vertical_fov_deg{60.0};
  int width_px{160};
  int height_px{96};
  double max_range_m{10.0};
  double rate_hz{15.0};  // used by the node's scheduler only
  double noise_stddev_m{0.01};
  std::uint64_t noise_seed{1};
  Eigen::Vector3d offset_B{0.10, 0.0, 0.0};  // camera centre in the body frame
  bool follow_body_tilt{false};
};

struct DepthFrame {
  double time_s{0.0};
  Eigen::Vector3d position_W{Eigen::Vector3d::Zero()};                // camera centre
  Eigen::Quaterniond orientation_WC{Eigen::Quaterniond::Identity()};  // camera -> world
  std::vector<Eigen::Vector3f> points_W;                              // hits only, world frame [m]
  int rays_cast{0};
};

// Result of one analytic ray cast.
struct RayHit {
  double range_m{0.0};
  int tree_index{-1};  // -1: ground
};

// Nearest intersection of the ray origin + t * direction (direction unit) with one tree
// cylinder (side for z in [0, h], and the top cap), t in (0, max_t]. Returns false if none or if
// the origin is inside the trunk.
bool intersectTree(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& direction_W,
                   const Tree& tree, double max_t, double* t);
// Intersection with the ground plane z = 0.
bool intersectGround(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& direction_W,
                     double max_t, double* t);

class DepthSensor {
 public:
  // Throws std::invalid_argument on a non-positive resolution, FOV outside (0, 180) deg or
  // non-positive range.
  explicit DepthSensor(const DepthSensorConfig& config);

  const DepthSensorConfig& config() const { return config_; }
  int rayCount() const { return config_.width_px * config_.height_px; }
  // Unit ray direction of pixel (u, v) in the camera frame.
  const Eigen::Vector3d& rayDirection_C(int u, int v) const {
    return directions_C_[static_cast<size_t>(v * config_.width_px + u)];
  }

  // Camera pose for a vehicle pose.
  void cameraPose(const Eigen::Vector3d& position_W, const Eigen::Quaterniond& attitude_WB,
                  Eigen::Vector3d* camera_position_W, Eigen::Quaterniond* orientation_WC) const;

  // Casts every ray for the vehicle pose and fills *frame (reusing its capacity: no allocation
  // once warmed up). Never throws.
  void capture(const ForestWorld& world, const Eigen::Vector3d& position_W,
               const Eigen::Quaterniond& attitude_WB, double time_s, DepthFrame* frame);

  // Brute force reference: nearest hit of one world ray against every tree and the ground.
  static bool castBruteForce(const ForestWorld& world, const Eigen::Vector3d& origin_W,
                             const Eigen::Vector3d& direction_W, double max_range_m, RayHit* hit);

 private:
  DepthSensorConfig config_;
  double fx_{1.0};
  double fy_{1.0};
  std::vector<Eigen::Vector3d> directions_C_;
  // Per-frame culling scratch (capacity kept across frames).
  std::vector<int> candidates_;
  std::vector<int> column_begin_;
  std::vector<int> column_trees_;
  std::vector<int> column_fill_;
  std::vector<std::pair<int, int>> tree_columns_;  // per candidate: [first, last] column
  Prng noise_;
};

}  // namespace trustfly::simulator
