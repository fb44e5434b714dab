#include "trustfly/simulator/collision_checker.hpp"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace trustfly::simulator {

struct CollisionChecker::Impl {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> trees;
  std::vector<int> indices;  // user data targets (tree index per object)
  fcl::DynamicAABBTreeCollisionManagerd manager;
  std::unique_ptr<fcl::CollisionObjectd> body;
};

namespace {

struct ContactData {
  int lowest{-1};
};

bool contactCallback(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto* contact = static_cast<ContactData*>(data);
  fcl::CollisionObjectd* tree = a->getUserData() != nullptr ? a : b;
  const int index = *static_cast<const int*>(tree->getUserData());
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  if (fcl::collide(a, b, request, result) > 0) {
    contact->lowest = contact->lowest < 0 ? index : std::min(contact->lowest, index);
  }
  return false;  // keep going: report the lowest index deterministically
}

struct DistanceData {
  double min_distance{std::numeric_limits<double>::infinity()};
  int index{-1};
};

bool distanceCallback(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data,
                      double& dist) {
  auto* d = static_cast<DistanceData*>(data);
  fcl::CollisionObjectd* tree = a->getUserData() != nullptr ? a : b;
  // Unsigned: FCL 0.7 routes signed queries through generic GJK/EPA (~1e-3 m error), the
  // unsigned sphere-cylinder query is its exact closed form.
  fcl::DistanceRequestd request;
  fcl::DistanceResultd result;
  fcl::distance(a, b, request, result);
  const double distance = std::max(0.0, result.min_distance);
  if (distance < d->min_distance) {
    d->min_distance = distance;
    d->index = *static_cast<const int*>(tree->getUserData());
  }
  dist = d->min_distance;
  return dist <= 0.0;  // stop early once in contact
}

}  // namespace

CollisionChecker::CollisionChecker(const ForestWorld& world, double body_radius_m)
    : impl_(std::make_unique<Impl>()), body_radius_m_(body_radius_m) {
  impl_->indices.resize(world.trees.size());
  std::vector<fcl::CollisionObjectd*> objects;
  for (size_t i = 0; i < world.trees.size(); ++i) {
    const Tree& t = world.trees[i];
    auto shape = std::make_shared<fcl::Cylinderd>(t.radius_m, t.height_m);
    fcl::Transform3d pose = fcl::Transform3d::Identity();
    pose.translation() << t.x_m, t.y_m, 0.5 * t.height_m;  // FCL cylinders are centred
    impl_->trees.push_back(std::make_unique<fcl::CollisionObjectd>(shape, pose));
    impl_->indices[i] = static_cast<int>(i);
    impl_->trees.back()->setUserData(&impl_->indices[i]);
    impl_->trees.back()->computeAABB();
    objects.push_back(impl_->trees.back().get());
  }
  impl_->manager.registerObjects(objects);
  impl_->manager.setup();
  impl_->body = std::make_unique<fcl::CollisionObjectd>(
      std::make_shared<fcl::Sphered>(body_radius_m), fcl::Transform3d::Identity());
  impl_->body->setUserData(nullptr);
}

CollisionChecker::~CollisionChecker() = default;

int CollisionChecker::firstContact(const Eigen::Vector3d& position_W) const {
  if (impl_->trees.empty() || !position_W.allFinite()) return -1;
  fcl::Transform3d pose = fcl::Transform3d::Identity();
  pose.translation() = position_W;
  impl_->body->setTransform(pose);
  impl_->body->computeAABB();
  ContactData data;
  impl_->manager.collide(impl_->body.get(), &data, contactCallback);
  return data.lowest;
}

double CollisionChecker::clearance(const Eigen::Vector3d& position_W, int* tree_index) const {
  if (impl_->trees.empty() || !position_W.allFinite()) {
    if (tree_index != nullptr) *tree_index = -1;
    return std::numeric_limits<double>::infinity();
  }
  fcl::Transform3d pose = fcl::Transform3d::Identity();
  pose.translation() = position_W;
  impl_->body->setTransform(pose);
  impl_->body->computeAABB();
  DistanceData data;
  impl_->manager.distance(impl_->body.get(), &data, distanceCallback);
  if (tree_index != nullptr) *tree_index = data.index;
  return data.min_distance;
}

double pointCylinderDistance(const Eigen::Vector3d& p, const Tree& tree) {
  const double radial = std::hypot(p.x() - tree.x_m, p.y() - tree.y_m) - tree.radius_m;
  const double axial = std::max(-p.z(), p.z() - tree.height_m);
  if (radial <= 0.0 && axial <= 0.0) return std::max(radial, axial);
  return std::hypot(std::max(radial, 0.0), std::max(axial, 0.0));
}

}  // namespace trustfly::simulator
