// Analytic distance fields for the trust tests: exact distances and gradients.
#pragma once

#include <Eigen/Core>

#include <cmath>

#include "trustfly/common/distance_field.hpp"

namespace trustfly::trust::test {

// No obstacle within `clearance_m` of anywhere.
class EmptyField final : public DistanceField {
 public:
  explicit EmptyField(double clearance_m = 100.0) : clearance_m_(clearance_m) {}
  bool distance(const Eigen::Vector3d&, double* d) const override {
    *d = clearance_m_;
    return true;
  }
  bool distanceAndGradient(const Eigen::Vector3d&, double* d, Eigen::Vector3d* g) const override {
    *d = clearance_m_;
    *g = Eigen::Vector3d::UnitX();
    return true;
  }

 private:
  double clearance_m_;
};

// Obstacle = half-space {x : n·x >= offset}, unit normal n pointing into the obstacle:
// d(p) = offset - n·p, ∇d = -n.
class HalfSpaceField final : public DistanceField {
 public:
  HalfSpaceField(const Eigen::Vector3d& normal, double offset)
      : normal_(normal.normalized()), offset_(offset) {}
  bool distance(const Eigen::Vector3d& p, double* d) const override {
    *d = offset_ - normal_.dot(p);
    return true;
  }
  bool distanceAndGradient(const Eigen::Vector3d& p, double* d, Eigen::Vector3d* g) const override {
    *d = offset_ - normal_.dot(p);
    *g = -normal_;
    return true;
  }

 private:
  Eigen::Vector3d normal_;
  double offset_;
};

// Infinite vertical cylinder (a tree): d = |p_xy - c_xy| - R, ∇d = radial unit vector.
class CylinderField final : public DistanceField {
 public:
  CylinderField(double x_m, double y_m, double radius_m) : x_(x_m), y_(y_m), r_(radius_m) {}
  bool distance(const Eigen::Vector3d& p, double* d) const override {
    *d = std::hypot(p.x() - x_, p.y() - y_) - r_;
    return true;
  }
  bool distanceAndGradient(const Eigen::Vector3d& p, double* d, Eigen::Vector3d* g) const override {
    const double dx = p.x() - x_, dy = p.y() - y_;
    const double rho = std::hypot(dx, dy);
    *d = rho - r_;
    *g = rho > 0 ? Eigen::Vector3d(dx / rho, dy / rho, 0.0) : Eigen::Vector3d::Zero();
    return true;
  }

 private:
  double x_, y_, r_;
};

// Wraps a field and restricts its domain to x <= x_max (queries beyond return false).
class ClippedField final : public DistanceField {
 public:
  ClippedField(const DistanceField& inner, double x_max) : inner_(inner), x_max_(x_max) {}
  bool distance(const Eigen::Vector3d& p, double* d) const override {
    return p.x() <= x_max_ && inner_.distance(p, d);
  }
  bool distanceAndGradient(const Eigen::Vector3d& p, double* d, Eigen::Vector3d* g) const override {
    return p.x() <= x_max_ && inner_.distanceAndGradient(p, d, g);
  }

 private:
  const DistanceField& inner_;
  double x_max_;
};

}  // namespace trustfly::trust::test
