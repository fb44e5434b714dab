// Motion primitives (paper eqs. 20-21): all nine boundary conditions per axis, the unicycle end
// velocity, and the tree's structure (Algorithm 1, SPEC 3.5).
#include <trustfly/planner/primitive.hpp>
#include <trustfly/planner/primitive_tree.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analytic_forest.hpp"

namespace trustfly::planner {
namespace {

FlatOutput randomState(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  FlatOutput s;
  s.position_W = {u(rng) * 10, u(rng) * 5, 1.0 + 0.5 * u(rng)};
  s.velocity_W = {u(rng), u(rng), 0.3 * u(rng)};
  s.acceleration_W = {u(rng), u(rng), u(rng)};
  s.jerk_W = {3 * u(rng), 3 * u(rng), 3 * u(rng)};
  s.snap_W = {10 * u(rng), 10 * u(rng), 10 * u(rng)};
  return s;
}

TEST(Primitive, AllNineBoundaryConditionsHoldPerAxis) {
  // GIVEN random start states (position..snap), commands, headings and durations
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), uT(0.3, 2.0);
  for (int trial = 0; trial < 200; ++trial) {
    const FlatOutput start = randomState(rng);
    const UnicycleCommand cmd{2.0 * std::abs(u(rng)), 0.75 * u(rng), 0.75 * u(rng)};
    const double yaw = 3.0 * u(rng);
    const double T = uT(rng);
    // WHEN the primitive of eq. (21) is built
    const PieceCoeffs c = makePrimitive(start, yaw, cmd, T);
    const Eigen::Vector3d v_end = unicycleEndVelocity(cmd, yaw, T);
    // THEN position..snap at 0 equal the start state, and at T the velocity is the rotated
    // unicycle velocity with zero acceleration, jerk and snap: nine conditions on each axis.
    const Eigen::Vector3d at0[5] = {start.position_W, start.velocity_W, start.acceleration_W,
                                    start.jerk_W, start.snap_W};
    for (int d = 0; d <= 4; ++d) {
      const Eigen::Vector3d value = evaluatePiece(c, 0.0, d);
      for (int axis = 0; axis < 3; ++axis) {
        EXPECT_NEAR(value(axis), at0[d](axis), 1e-9) << "d=" << d << " axis=" << axis;
      }
    }
    for (int d = 1; d <= 4; ++d) {
      const Eigen::Vector3d value = evaluatePiece(c, T, d);
      const Eigen::Vector3d target = d == 1 ? v_end : Eigen::Vector3d::Zero();
      for (int axis = 0; axis < 3; ++axis) {
        EXPECT_NEAR(value(axis), target(axis), 1e-9) << "T d=" << d << " axis=" << axis;
      }
    }
  }
}

TEST(Primitive, EndVelocityIsUnicycleVelocityRotatedIntoWorld) {
  // GIVEN heading pi/2 (level-frame x = world y), v_x = 2, omega = 0.5, T = 1
  const UnicycleCommand cmd{2.0, 0.5, -0.3};
  const Eigen::Vector3d v = unicycleEndVelocity(cmd, M_PI / 2, 1.0);
  // THEN level-frame velocity (2 cos 0.5, 2 sin 0.5, v_z) rotated by +90 deg about z
  EXPECT_NEAR(v.x(), -2.0 * std::sin(0.5), 1e-12);
  EXPECT_NEAR(v.y(), 2.0 * std::cos(0.5), 1e-12);
  EXPECT_NEAR(v.z(), -0.3, 1e-12);
  EXPECT_NEAR(unicycleEndYaw(cmd, M_PI / 2, 1.0), M_PI / 2 + 0.5, 1e-12);
}

TEST(Primitive, TreeChildrenAreSafeAndChainsAreContinuous) {
  // GIVEN an open field and a hover start with a straight-ahead command
  testing::AnalyticForestField field({});
  TreeConfig config;
  SafetyConfig safety;
  safety.check_dynamics = false;  // every action of the grid is then admissible
  SafetyChecker checker(safety);
  PrimitiveTree tree(config, safety);
  FlatOutput start;
  start.position_W = {10.0, 0.0, 1.5};
  start.velocity_W = {1.5, 0.0, 0.0};
  checker.setLocalMapCenter(start.position_W);
  const UnicycleCommand cmd{2.0, 0.0, 0.0};
  // WHEN the tree is built
  tree.build(start, 0.0, cmd, Eigen::Vector3d::UnitX(), field, checker);
  const auto& nodes = tree.nodes();
  // THEN the root is expanded into the full 15 x 3 x 5 action grid (all safe in open space),
  // the budget bounds the size, and every node continues its parent's end position and velocity
  ASSERT_GT(nodes.size(), 225u);
  EXPECT_LE(static_cast<int>(nodes.size()), config.max_nodes);
  int root_children = 0;
  for (size_t n = 1; n < nodes.size(); ++n) {
    const TreeNode& node = nodes[n];
    const TreeNode& parent = nodes[static_cast<size_t>(node.parent)];
    root_children += node.parent == 0 ? 1 : 0;
    EXPECT_LT(node.parent, static_cast<int>(n));
    EXPECT_LT((evaluatePiece(node.coeffs_W, 0.0, 0) - parent.end_position_W).norm(), 1e-9);
    EXPECT_LT((evaluatePiece(node.coeffs_W, 0.0, 1) - parent.end_velocity_W).norm(), 1e-9);
    EXPECT_EQ(checker.checkPiece(field, node.coeffs_W, node.duration_s, node.parent == 0),
              SafetyViolation::kNone);
    EXPECT_GE(node.direction_cost, -1e-12);
    EXPECT_LE(node.direction_cost, 2.0 + 1e-12);
  }
  EXPECT_EQ(root_children, 225);
  // AND with k = 1 exactly one child per expanded node is expanded: each depth's nodes share
  // one parent
  for (int depth = 2; depth <= config.max_depth; ++depth) {
    int parent = -1;
    for (const TreeNode& node : nodes) {
      if (node.depth != depth) continue;
      if (parent < 0) parent = node.parent;
      EXPECT_EQ(node.parent, parent) << "depth " << depth;
    }
  }
  // AND the expanded child has the lowest f_c among its siblings (eq. 22)
  for (const TreeNode& node : nodes) {
    if (node.depth < 2) continue;
    const int expanded = node.parent;
    const int grand = nodes[static_cast<size_t>(expanded)].parent;
    for (const TreeNode& sibling : nodes) {
      if (sibling.parent == grand) {
        EXPECT_LE(nodes[static_cast<size_t>(expanded)].direction_cost,
                  sibling.direction_cost + 1e-12);
      }
    }
    break;
  }
}

TEST(Primitive, TreeRejectsPrimitivesThroughObstacles) {
  // GIVEN a wall of trees 2 m ahead
  std::vector<Tree> wall;
  for (double y = -6.0; y <= 6.0; y += 0.4) wall.push_back(Tree{12.0, y, 0.25, 4.0});
  testing::AnalyticForestField field(wall);
  TreeConfig config;
  SafetyConfig safety;
  SafetyChecker checker(safety);
  PrimitiveTree tree(config, safety);
  FlatOutput start;
  start.position_W = {10.0, 0.0, 1.5};
  checker.setLocalMapCenter(start.position_W);
  tree.build(start, 0.0, UnicycleCommand{2.0, 0.0, 0.0}, Eigen::Vector3d::UnitX(), field, checker);
  // THEN no node crosses the wall and every node keeps the required clearance
  EXPECT_GT(tree.stats().primitives_unsafe, 0);
  for (const TreeNode& node : tree.nodes()) {
    EXPECT_LT(node.end_position_W.x(), 12.0);
    double d = 0.0;
    ASSERT_TRUE(field.distance(node.end_position_W, &d));
    EXPECT_GE(d, checker.requiredClearance() - 1e-12);
  }
}

}  // namespace
}  // namespace trustfly::planner
