// Motion primitive tree (paper Algorithm 1 lines 1-13, Table 1, eq. 22), with the SPEC 3.5
// resolution: every safe child of an expanded node joins the tree; the k lowest-f_c children join
// the expansion set. A branch stops expanding when its node leaves the expansion range around the
// start (the paper's "range of the local perception") or the node budget is reached. Every node
// except the root ends one candidate path (root-to-node).
//
// All storage is reserved at construction: build() does not allocate once the node budget is
// reserved.
#pragma once

#include <trustfly/common/distance_field.hpp>
#include <trustfly/common/trajectory.hpp>
#include <trustfly/planner/primitive.hpp>
#include <trustfly/planner/safety_check.hpp>

#include <Eigen/Core>

#include <vector>

namespace trustfly::planner {

struct TreeConfig {
  // Table 1 action grid (v_x is fixed to the operator's).
  double yaw_rate_min_radps{-0.75};
  double yaw_rate_max_radps{0.75};
  int yaw_rate_count{15};
  double vertical_velocity_min_mps{-0.75};
  double vertical_velocity_max_mps{0.75};
  int vertical_velocity_count{3};
  double duration_min_s{0.3};
  double duration_max_s{1.5};
  int duration_count{5};
  int expansion_children{1};      // k lowest-f_c children expanded per node (SPEC 3.5)
  int max_nodes{1000};            // node budget, root included
  int max_depth{4};               // primitives per candidate path
  double expansion_range_m{5.0};  // ||x_n - x_c|| beyond which a node is not expanded
};

struct TreeNode {
  int parent{-1};
  int depth{0};
  double duration_s{0.0};     // of the primitive ending at this node (0 for the root)
  double start_yaw_rad{0.0};  // heading of the level frame the primitive was built in
  double end_yaw_rad{0.0};
  double direction_cost{0.0};                 // f_c, eq. (22)
  PieceCoeffs coeffs_W{PieceCoeffs::Zero()};  // primitive from the parent's end to this node
  Eigen::Vector3d end_position_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3d end_velocity_W{Eigen::Vector3d::Zero()};
};

struct TreeStats {
  int primitives_generated{0};
  int primitives_unsafe{0};
  int expansions{0};
  bool budget_reached{false};
};

class PrimitiveTree {
 public:
  PrimitiveTree(const TreeConfig& config, const SafetyConfig& safety);

  // Builds the tree from `start` (position..snap, heading `start_yaw_rad`) for the operator
  // forward speed of `human`, guided by the direction d_h of eq. (22) (unit vector, or zero when
  // the human primitive does not move: then f_c = 1 for every child). `checker` must be centred
  // on the start. Never throws.
  void build(const FlatOutput& start, double start_yaw_rad, const UnicycleCommand& human,
             const Eigen::Vector3d& human_direction_W, const DistanceField& field,
             const SafetyChecker& checker);

  const std::vector<TreeNode>& nodes() const { return nodes_; }
  const TreeStats& stats() const { return stats_; }
  const TreeConfig& config() const { return config_; }

  // Indices from the root's first child down to `node` (root excluded), written into *chain.
  void chainTo(int node, std::vector<int>* chain) const;

 private:
  struct DurationTable {
    PrimitiveSolver solver;
    std::vector<KinematicBasis> sample_bases;  // sample times 0..T every <= check_dt_s
  };
  bool isSafe(const DurationTable& table, const PieceCoeffs& coeffs, bool from_root,
              const DistanceField& field, const SafetyChecker& checker) const;

  TreeConfig config_;
  std::vector<double> yaw_rates_;
  std::vector<double> vertical_velocities_;
  std::vector<DurationTable> durations_;
  std::vector<TreeNode> nodes_;
  std::vector<int> frontier_;
  std::vector<int> next_frontier_;
  std::vector<std::pair<double, int>> best_children_;
  TreeStats stats_;
};

// Evenly spaced grid of `count` values in [min, max] (the single value (min+max)/2 for count 1).
std::vector<double> linearGrid(double min, double max, int count);

}  // namespace trustfly::planner
