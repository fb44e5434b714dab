// Vehicle-versus-forest collision checking with FCL (SPEC 3.2): the body is a sphere of
// body_radius_m, every tree an FCL cylinder standing on z = 0, all trees in one dynamic AABB tree
// (broad phase). The FCL types stay in the .cpp (pimpl) so users do not compile FCL's headers.
#pragma once

#include "trustfly/common/forest.hpp"

#include <Eigen/Core>

#include <memory>

namespace trustfly::simulator {

struct CollisionEvent {
  double time_s{0.0};
  Eigen::Vector3d position_W{Eigen::Vector3d::Zero()};  // vehicle centre at contact
  int tree_index{-1};  // index into ForestWorld::trees; -1 = the ground
};

class CollisionChecker {
 public:
  CollisionChecker(const ForestWorld& world, double body_radius_m);
  ~CollisionChecker();
  CollisionChecker(const CollisionChecker&) = delete;
  CollisionChecker& operator=(const CollisionChecker&) = delete;

  // Index of a tree the body at position_W touches or penetrates, or -1 if none (lowest index
  // when several). The ground is not a tree: see touchesGround().
  int firstContact(const Eigen::Vector3d& position_W) const;
  bool touchesGround(const Eigen::Vector3d& position_W) const {
    return position_W.z() <= body_radius_m_;
  }

  // Distance [m] from the body surface to the nearest tree surface (FCL, broad phase), or
  // +infinity without trees; *tree_index (optional) receives that tree. 0 when in contact
  // (penetration depth is not estimated).
  double clearance(const Eigen::Vector3d& position_W, int* tree_index = nullptr) const;

  double bodyRadius() const { return body_radius_m_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double body_radius_m_;
};

// Exact signed distance from a point to a finite solid vertical cylinder (z in [0, h]).
double pointCylinderDistance(const Eigen::Vector3d& p_W, const Tree& tree);

}  // namespace trustfly::simulator
