// Persistent global map of the whole flight: an octomap::OcTree (Hornung et al. 2013) at the local
// grid's resolution and on the same voxel lattice, fed incrementally by LocalMapper (only the
// voxels whose state changed), so it never costs a full insertPointCloud per frame.
// OctoMap headers stay out of this interface (pimpl).
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <memory>
#include <string>

namespace octomap {
class OcTree;
}

namespace trustfly::perception {

class GlobalMap {
 public:
  struct Config {
    bool enabled{true};
    // Log-odds written for voxels the local grid reports occupied / free.
    double occupied_log_odds{2.0};
    double free_log_odds{-2.0};
    // Also store free space (costs one OctoMap write per newly observed free voxel); occupied
    // voxels are always stored and cleared again when later observed free.
    bool store_free_space{false};
    // Upper bound of OctoMap writes per integrated cloud (bounds the time spent here).
    int max_writes_per_cloud{4096};
    // Local-grid voxels examined per integrated cloud by the incremental sweep.
    int sweep_voxels_per_cloud{131072};
  };

  explicit GlobalMap(double resolution_m);
  ~GlobalMap();
  GlobalMap(const GlobalMap&) = delete;
  GlobalMap& operator=(const GlobalMap&) = delete;

  // Writes the voxel containing p_W (lazy: inner nodes are refreshed by finalize()).
  void setOccupied(const Eigen::Vector3d& p_W, float log_odds);
  void setFree(const Eigen::Vector3d& p_W, float log_odds);
  // Occupancy of the voxel containing p_W: 1 occupied, 0 free, -1 unknown.
  int query(const Eigen::Vector3d& p_W) const;
  // Refreshes inner nodes after lazy writes (call before reading or saving).
  void finalize();
  // Writes a binary .bt file (octovis-viewable); false and *error on I/O failure.
  bool save(const std::string& path, std::string* error);
  std::size_t numLeafNodes() const;
  std::size_t numOccupiedLeaves() const;
  double resolution() const { return resolution_m_; }

 private:
  double resolution_m_;
  std::unique_ptr<octomap::OcTree> tree_;
};

}  // namespace trustfly::perception
