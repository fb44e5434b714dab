// Benchmark-only synthetic scene: a seeded dense forest (SPEC 3.1: 200 vertical cylinders in
// 70 x 20 m, radius 0.15..0.35 m) and a forward depth sensor (90 x 60 deg, 160 x 96 rays, 10 m)
// ray-cast analytically against the trunks and the ground. Rays without a return give a point
// just beyond max range (a depth image's far plane), so every frame has 15360 points.
// (The simulator's real sensor lives in simulator/; this stays self-contained on purpose.)
#pragma once

#include <Eigen/Core>

#include <vector>

#include "trustfly/common/forest.hpp"

namespace trustfly::bench {

ForestWorld denseForest(unsigned seed, int num_trees = 200);

struct DepthSensor {
  int width{160};
  int height{96};
  double fov_h_rad{1.5707963267948966};
  double fov_v_rad{1.0471975511965976};
  double max_range_m{10.0};
  double no_return_range_m{10.5};
  // false: hits only, like simulator/depth_sensor (fewer, shorter rays).
  bool far_plane_points{true};
};

// Fills *xyz (interleaved float, world frame) from a sensor at origin_W looking along yaw_rad.
void renderCloud(const ForestWorld& world, const DepthSensor& sensor,
                 const Eigen::Vector3d& origin_W, double yaw_rad, std::vector<float>* xyz);

}  // namespace trustfly::bench
