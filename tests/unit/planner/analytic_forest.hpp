// Analytic forest distance field for the planner's tests and benchmark: vertical cylinders
// (taller than the volume) on a ground plane z = 0. Exact signed distance and gradient, truncated
// at cap_m like a real ESDF; a 2-D bucket grid keeps queries O(1). Deliberately independent of
// the simulator's forest generator (written concurrently).
#pragma once

#include <trustfly/common/distance_field.hpp>
#include <trustfly/common/forest.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace trustfly::planner::testing {

class AnalyticForestField : public DistanceField {
 public:
  // Domain: x in [x_min, x_max], y in [y_min, y_max], z in [z_min, z_max].
  AnalyticForestField(std::vector<Tree> trees, double cap_m = 3.0,
                      Eigen::Vector3d lower = {-10.0, -15.0, -0.5},
                      Eigen::Vector3d upper = {80.0, 15.0, 3.5}, double cell_m = 1.0)
      : trees_(std::move(trees)), cap_m_(cap_m), lower_(lower), upper_(upper), cell_m_(cell_m) {
    nx_ = static_cast<int>(std::ceil((upper_.x() - lower_.x()) / cell_m_));
    ny_ = static_cast<int>(std::ceil((upper_.y() - lower_.y()) / cell_m_));
    cells_.assign(static_cast<size_t>(nx_ * ny_), {});
    for (int ix = 0; ix < nx_; ++ix) {
      for (int iy = 0; iy < ny_; ++iy) {
        const double x0 = lower_.x() + ix * cell_m_;
        const double y0 = lower_.y() + iy * cell_m_;
        for (int t = 0; t < static_cast<int>(trees_.size()); ++t) {
          const Tree& tree = trees_[static_cast<size_t>(t)];
          const double dx = std::max({x0 - tree.x_m, 0.0, tree.x_m - (x0 + cell_m_)});
          const double dy = std::max({y0 - tree.y_m, 0.0, tree.y_m - (y0 + cell_m_)});
          if (std::hypot(dx, dy) <= tree.radius_m + cap_m_) {
            cells_[static_cast<size_t>(ix * ny_ + iy)].push_back(t);
          }
        }
      }
    }
  }

  bool distance(const Eigen::Vector3d& p_W, double* distance_m) const override {
    Eigen::Vector3d g;
    return distanceAndGradient(p_W, distance_m, &g);
  }

  bool distanceAndGradient(const Eigen::Vector3d& p_W, double* distance_m,
                           Eigen::Vector3d* gradient_W) const override {
    if (!p_W.allFinite() || (p_W.array() < lower_.array()).any() ||
        (p_W.array() > upper_.array()).any()) {
      return false;
    }
    const int ix = std::min(nx_ - 1, static_cast<int>((p_W.x() - lower_.x()) / cell_m_));
    const int iy = std::min(ny_ - 1, static_cast<int>((p_W.y() - lower_.y()) / cell_m_));
    double best = cap_m_;
    Eigen::Vector3d grad = Eigen::Vector3d::Zero();
    for (const int t : cells_[static_cast<size_t>(ix * ny_ + iy)]) {
      const Tree& tree = trees_[static_cast<size_t>(t)];
      const double dx = p_W.x() - tree.x_m;
      const double dy = p_W.y() - tree.y_m;
      const double rho = std::sqrt(dx * dx + dy * dy);
      const double d = rho - tree.radius_m;
      if (d < best) {
        best = d;
        grad = rho > 1e-12 ? Eigen::Vector3d(dx / rho, dy / rho, 0.0) : Eigen::Vector3d::UnitX();
      }
    }
    if (p_W.z() < best) {  // ground plane
      best = p_W.z();
      grad = Eigen::Vector3d::UnitZ();
    }
    *distance_m = best;
    *gradient_W = grad;
    return true;
  }

  const std::vector<Tree>& trees() const { return trees_; }

 private:
  std::vector<Tree> trees_;
  double cap_m_;
  Eigen::Vector3d lower_;
  Eigen::Vector3d upper_;
  double cell_m_;
  int nx_{0};
  int ny_{0};
  std::vector<std::vector<int>> cells_;
};

// The service's view: the local ESDF window (12.8 x 12.8 x 3.2 m) centred on the vehicle; points
// outside have no answer.
class WindowedField : public DistanceField {
 public:
  explicit WindowedField(const DistanceField& inner, double half_xy_m = 6.4, double z_min_m = -0.1,
                         double z_max_m = 3.1)
      : inner_(inner), half_xy_m_(half_xy_m), z_min_m_(z_min_m), z_max_m_(z_max_m) {}
  void setCenter(const Eigen::Vector3d& c) { center_ = c; }
  bool inside(const Eigen::Vector3d& p) const {
    return std::abs(p.x() - center_.x()) <= half_xy_m_ &&
           std::abs(p.y() - center_.y()) <= half_xy_m_ && p.z() >= z_min_m_ && p.z() <= z_max_m_;
  }
  bool distance(const Eigen::Vector3d& p, double* d) const override {
    return inside(p) && inner_.distance(p, d);
  }
  bool distanceAndGradient(const Eigen::Vector3d& p, double* d, Eigen::Vector3d* g) const override {
    return inside(p) && inner_.distanceAndGradient(p, d, g);
  }

 private:
  const DistanceField& inner_;
  double half_xy_m_;
  double z_min_m_;
  double z_max_m_;
  Eigen::Vector3d center_{Eigen::Vector3d::Zero()};
};

// Seeded random forest in the 70 x 20 m volume (SPEC 3.1): radius U[0.15, 0.35] m, trunks in
// x in [3, 67] m, y in [-10, 10] m.
inline std::vector<Tree> randomForest(int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(3.35, 66.65), uy(-10.0, 10.0), ur(0.15, 0.35),
      uh(3.0, 6.0);
  std::vector<Tree> trees;
  for (int i = 0; i < count; ++i) {
    Tree t;
    t.x_m = ux(rng);
    t.y_m = uy(rng);
    t.radius_m = ur(rng);
    t.height_m = uh(rng);
    trees.push_back(t);
  }
  return trees;
}

}  // namespace trustfly::planner::testing
