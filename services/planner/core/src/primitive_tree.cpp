#include <trustfly/planner/primitive_tree.hpp>

#include <algorithm>
#include <cmath>

namespace trustfly::planner {

std::vector<double> linearGrid(double min, double max, int count) {
  std::vector<double> grid;
  if (count <= 1) {
    grid.push_back(0.5 * (min + max));
    return grid;
  }
  for (int i = 0; i < count; ++i) {
    grid.push_back(min + (max - min) * static_cast<double>(i) / static_cast<double>(count - 1));
  }
  return grid;
}

PrimitiveTree::PrimitiveTree(const TreeConfig& config, const SafetyConfig& safety)
    : config_(config),
      yaw_rates_(
          linearGrid(config.yaw_rate_min_radps, config.yaw_rate_max_radps, config.yaw_rate_count)),
      vertical_velocities_(linearGrid(config.vertical_velocity_min_mps,
                                      config.vertical_velocity_max_mps,
                                      config.vertical_velocity_count)) {
  for (double T : linearGrid(config.duration_min_s, config.duration_max_s, config.duration_count)) {
    DurationTable table{PrimitiveSolver(T), {}};
    const int steps = std::max(1, static_cast<int>(std::ceil(T / safety.check_dt_s - 1e-9)));
    for (int i = 0; i <= steps; ++i) {
      table.sample_bases.push_back(
          kinematicBasis(T * static_cast<double>(i) / static_cast<double>(steps)));
    }
    durations_.push_back(std::move(table));
  }
  nodes_.reserve(static_cast<size_t>(std::max(config.max_nodes, 1)));
  frontier_.reserve(nodes_.capacity());
  next_frontier_.reserve(nodes_.capacity());
  best_children_.reserve(static_cast<size_t>(std::max(config.expansion_children, 1)) + 1);
}

bool PrimitiveTree::isSafe(const DurationTable& table, const PieceCoeffs& coeffs, bool from_root,
                           const DistanceField& field, const SafetyChecker& checker) const {
  // A child's first sample is its parent's end, already checked; the root's is the start state.
  const size_t first = from_root ? 0 : 1;
  for (size_t i = first; i < table.sample_bases.size(); ++i) {
    const Eigen::Matrix<double, 3, 4> k = coeffs * table.sample_bases[i];
    if (checker.checkSample(field, k.col(0), k.col(1), k.col(2), k.col(3), i == 0) !=
        SafetyViolation::kNone) {
      return false;
    }
  }
  return true;
}

void PrimitiveTree::build(const FlatOutput& start, double start_yaw_rad,
                          const UnicycleCommand& human, const Eigen::Vector3d& human_direction_W,
                          const DistanceField& field, const SafetyChecker& checker) {
  nodes_.clear();
  frontier_.clear();
  stats_ = TreeStats{};
  const size_t budget = static_cast<size_t>(std::max(config_.max_nodes, 1));

  TreeNode root;
  root.start_yaw_rad = start_yaw_rad;
  root.end_yaw_rad = start_yaw_rad;
  root.end_position_W = start.position_W;
  root.end_velocity_W = start.velocity_W;
  nodes_.push_back(root);
  frontier_.push_back(0);

  const size_t k_best = static_cast<size_t>(std::max(config_.expansion_children, 1));
  const double range2 = config_.expansion_range_m * config_.expansion_range_m;
  FlatOutput node_start;  // children start at rest in acceleration, jerk and snap (eq. 21)

  while (!frontier_.empty() && !stats_.budget_reached) {
    next_frontier_.clear();
    for (const int n : frontier_) {
      if (stats_.budget_reached) {
        break;
      }
      // Copy: nodes_ may not reallocate (reserved), but the reference would still alias pushes.
      const TreeNode parent = nodes_[static_cast<size_t>(n)];
      const bool from_root = n == 0;
      const FlatOutput& s = from_root ? start : node_start;
      if (!from_root) {
        node_start.position_W = parent.end_position_W;
        node_start.velocity_W = parent.end_velocity_W;
      }
      ++stats_.expansions;
      best_children_.clear();
      for (const DurationTable& table : durations_) {
        const double T = table.solver.duration();
        for (const double omega : yaw_rates_) {
          for (const double vz : vertical_velocities_) {
            if (nodes_.size() >= budget) {
              stats_.budget_reached = true;
              break;
            }
            const UnicycleCommand u{human.forward_velocity_mps, omega, vz};
            ++stats_.primitives_generated;
            const PieceCoeffs coeffs =
                table.solver.solve(s, unicycleEndVelocity(u, parent.end_yaw_rad, T));
            if (!isSafe(table, coeffs, from_root, field, checker)) {
              ++stats_.primitives_unsafe;
              continue;
            }
            TreeNode child;
            child.parent = n;
            child.depth = parent.depth + 1;
            child.duration_s = T;
            child.start_yaw_rad = parent.end_yaw_rad;
            child.end_yaw_rad = unicycleEndYaw(u, parent.end_yaw_rad, T);
            child.coeffs_W = coeffs;
            child.end_position_W = positionAt(coeffs, T, &child.end_velocity_W);
            // eq. (22): f_c = 1 - d_n . d_h with d_n the unit displacement of the primitive.
            const Eigen::Vector3d displacement = child.end_position_W - parent.end_position_W;
            const double length = displacement.norm();
            child.direction_cost =
                length > 1e-9 ? 1.0 - displacement.dot(human_direction_W) / length : 1.0;
            const int index = static_cast<int>(nodes_.size());
            nodes_.push_back(child);
            // Keep the k lowest f_c (insertion into a tiny sorted array).
            best_children_.emplace_back(child.direction_cost, index);
            std::sort(best_children_.begin(), best_children_.end());
            if (best_children_.size() > k_best) {
              best_children_.pop_back();
            }
          }
          if (stats_.budget_reached) break;
        }
        if (stats_.budget_reached) break;
      }
      for (const auto& [cost, index] : best_children_) {
        (void)cost;
        const TreeNode& child = nodes_[static_cast<size_t>(index)];
        if (child.depth < config_.max_depth &&
            (child.end_position_W - start.position_W).squaredNorm() <= range2) {
          next_frontier_.push_back(index);
        }
      }
    }
    std::swap(frontier_, next_frontier_);
  }
}

void PrimitiveTree::chainTo(int node, std::vector<int>* chain) const {
  chain->clear();
  for (int n = node; n > 0; n = nodes_[static_cast<size_t>(n)].parent) {
    chain->push_back(n);
  }
  std::reverse(chain->begin(), chain->end());
}

}  // namespace trustfly::planner
