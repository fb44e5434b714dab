#include "trustfly/perception/global_map.hpp"

#include <octomap/OcTree.h>

namespace trustfly::perception {

GlobalMap::GlobalMap(double resolution_m)
    : resolution_m_(resolution_m), tree_(std::make_unique<octomap::OcTree>(resolution_m)) {}

GlobalMap::~GlobalMap() = default;

void GlobalMap::setOccupied(const Eigen::Vector3d& p_W, float log_odds) {
  tree_->setNodeValue(octomap::point3d(static_cast<float>(p_W.x()), static_cast<float>(p_W.y()),
                                       static_cast<float>(p_W.z())),
                      log_odds, /*lazy_eval=*/true);
}

void GlobalMap::setFree(const Eigen::Vector3d& p_W, float log_odds) {
  tree_->setNodeValue(octomap::point3d(static_cast<float>(p_W.x()), static_cast<float>(p_W.y()),
                                       static_cast<float>(p_W.z())),
                      log_odds, /*lazy_eval=*/true);
}

int GlobalMap::query(const Eigen::Vector3d& p_W) const {
  const octomap::OcTreeNode* node = tree_->search(
      static_cast<float>(p_W.x()), static_cast<float>(p_W.y()), static_cast<float>(p_W.z()));
  if (node == nullptr) {
    return -1;
  }
  return tree_->isNodeOccupied(node) ? 1 : 0;
}

void GlobalMap::finalize() { tree_->updateInnerOccupancy(); }

bool GlobalMap::save(const std::string& path, std::string* error) {
  finalize();
  if (!tree_->writeBinary(path)) {
    if (error != nullptr) {
      *error = "cannot write OctoMap to '" + path + "'";
    }
    return false;
  }
  return true;
}

std::size_t GlobalMap::numLeafNodes() const { return tree_->getNumLeafNodes(); }

std::size_t GlobalMap::numOccupiedLeaves() const {
  std::size_t count = 0;
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it) {
    if (tree_->isNodeOccupied(*it)) {
      ++count;
    }
  }
  return count;
}

}  // namespace trustfly::perception
