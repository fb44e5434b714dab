// Analytic test worlds (capped vertical cylinders and z-rotated boxes) with exact signed
// distances, shared by the perception tests.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <vector>

namespace trustfly::perception::testing {

struct Cylinder {
  Eigen::Vector2d centre;
  double radius;
  double z_lo, z_hi;
  double sd(const Eigen::Vector3d& p) const {
    const double dr = (p.head<2>() - centre).norm() - radius;
    const double dz = std::max(z_lo - p.z(), p.z() - z_hi);
    return std::min(std::max(dr, dz), 0.0) +
           Eigen::Vector2d(std::max(dr, 0.0), std::max(dz, 0.0)).norm();
  }
};

struct Box {
  Eigen::Vector3d centre;
  Eigen::Vector3d half;
  double yaw;
  double sd(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - centre;
    const double c = std::cos(yaw), s = std::sin(yaw);
    const Eigen::Vector3d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
    const Eigen::Vector3d q = local.cwiseAbs() - half;
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
  }
};

struct World {
  std::vector<Cylinder> cylinders;
  std::vector<Box> boxes;
  // Exact outside the union; correct sign inside.
  double sd(const Eigen::Vector3d& p) const {
    double d = std::numeric_limits<double>::infinity();
    for (const auto& c : cylinders) d = std::min(d, c.sd(p));
    for (const auto& b : boxes) d = std::min(d, b.sd(p));
    return d;
  }
  // First hit of the ray origin + t * dir (|dir| = 1), t in (0, max_t], by sphere tracing.
  std::optional<double> raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                double max_t) const {
    double t = 0.0;
    for (int k = 0; k < 400 && t <= max_t; ++k) {
      const double d = sd(origin + t * dir);
      if (d < 1e-4) return t;
      t += d;
    }
    return std::nullopt;
  }
};

// Random world of cylinders and boxes inside [lo, hi] (kept a margin away from the faces).
inline World randomWorld(unsigned seed, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                         int num_cylinders, int num_boxes) {
  std::mt19937 rng(seed);
  auto u = [&rng](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  World w;
  for (int i = 0; i < num_cylinders; ++i) {
    const double r = u(0.15, 0.6);
    w.cylinders.push_back({Eigen::Vector2d(u(lo.x() + r + 0.3, hi.x() - r - 0.3),
                                           u(lo.y() + r + 0.3, hi.y() - r - 0.3)),
                           r, u(lo.z() + 0.2, lo.z() + 1.0), u(hi.z() - 1.0, hi.z() - 0.2)});
  }
  for (int i = 0; i < num_boxes; ++i) {
    const Eigen::Vector3d half(u(0.2, 0.7), u(0.2, 0.7), u(0.2, 0.8));
    const double m = half.head<2>().norm() + 0.3;
    w.boxes.push_back({Eigen::Vector3d(u(lo.x() + m, hi.x() - m), u(lo.y() + m, hi.y() - m),
                                       u(lo.z() + half.z() + 0.2, hi.z() - half.z() - 0.2)),
                       half, u(0.0, M_PI)});
  }
  return w;
}

}  // namespace trustfly::perception::testing
