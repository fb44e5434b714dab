#include "forest_sensor.hpp"

#include <cmath>
#include <random>

namespace trustfly::bench {

ForestWorld denseForest(unsigned seed, int num_trees) {
  ForestWorld w;
  w.seed = seed;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(w.start_zone_x_m, w.goal_zone_x_m);
  std::uniform_real_distribution<double> uy(-w.width_m / 2, w.width_m / 2);
  std::uniform_real_distribution<double> ur(0.15, 0.35), uh(3.0, 6.0);
  for (int i = 0; i < num_trees; ++i) {
    w.trees.push_back({ux(rng), uy(rng), ur(rng), uh(rng)});
  }
  return w;
}

void renderCloud(const ForestWorld& world, const DepthSensor& s, const Eigen::Vector3d& o,
                 double yaw, std::vector<float>* xyz) {
  xyz->clear();
  // Only trunks that can be within range matter.
  std::vector<const Tree*> near;
  for (const Tree& t : world.trees) {
    if (std::hypot(t.x_m - o.x(), t.y_m - o.y()) < s.max_range_m + t.radius_m) {
      near.push_back(&t);
    }
  }
  for (int r = 0; r < s.height; ++r) {
    const double el = s.fov_v_rad * (0.5 - (r + 0.5) / s.height);
    for (int c = 0; c < s.width; ++c) {
      const double az = yaw + s.fov_h_rad * (0.5 - (c + 0.5) / s.width);
      const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                              std::sin(el));
      double best = s.max_range_m;
      bool hit = false;
      if (d.z() < 0.0) {
        const double t = -o.z() / d.z();
        if (t < best) {
          best = t;
          hit = true;
        }
      }
      // Ray vs vertical cylinder in the xy plane (a = |d_xy|^2).
      const double a = d.x() * d.x() + d.y() * d.y();
      for (const Tree* tree : near) {
        const double fx = o.x() - tree->x_m;
        const double fy = o.y() - tree->y_m;
        const double b = fx * d.x() + fy * d.y();
        const double cc = fx * fx + fy * fy - tree->radius_m * tree->radius_m;
        const double disc = b * b - a * cc;
        if (disc < 0.0 || a < 1e-12) continue;
        const double t = (-b - std::sqrt(disc)) / a;
        if (t > 0.0 && t < best && o.z() + t * d.z() <= tree->height_m) {
          best = t;
          hit = true;
        }
      }
      if (!hit && !s.far_plane_points) continue;
      const double range = hit ? best : s.no_return_range_m;
      const Eigen::Vector3d p = o + range * d;
      xyz->push_back(static_cast<float>(p.x()));
      xyz->push_back(static_cast<float>(p.y()));
      xyz->push_back(static_cast<float>(p.z()));
    }
  }
}

}  // namespace trustfly::bench
