#include "trustfly/simulator/forest_generator.hpp"

#include "trustfly/common/prng.hpp"

#include <stdexcept>

namespace trustfly::simulator {

int treeCount(ForestDensity density) {
  switch (density) {
    case ForestDensity::kSparse:
      return 50;
    case ForestDensity::kMedium:
      return 100;
    case ForestDensity::kDense:
      return 200;
  }
  return 0;
}

const char* densityName(ForestDensity density) {
  switch (density) {
    case ForestDensity::kSparse:
      return "sparse";
    case ForestDensity::kMedium:
      return "medium";
    case ForestDensity::kDense:
      return "dense";
  }
  return "?";
}

ForestDensity parseDensity(const std::string& name) {
  if (name == "sparse") return ForestDensity::kSparse;
  if (name == "medium") return ForestDensity::kMedium;
  if (name == "dense") return ForestDensity::kDense;
  throw std::invalid_argument("forest density '" + name +
                              "' is not one of {sparse, medium, dense}");
}

ForestWorld generateForest(int tree_count, std::uint64_t seed,
                           const ForestGeneratorConfig& config) {
  if (tree_count < 0) {
    throw std::invalid_argument("generateForest: tree_count must be >= 0");
  }
  ForestWorld world;
  world.seed = seed;
  world.trees.reserve(static_cast<size_t>(tree_count));
  Prng rng(seed);
  const double half_width_m = 0.5 * world.width_m;
  for (int i = 0; i < tree_count; ++i) {
    bool placed = false;
    for (int attempt = 0; attempt < config.max_attempts_per_tree && !placed; ++attempt) {
      // Fixed draw order (radius, height, x, y) so the sequence is part of the contract.
      Tree tree;
      tree.radius_m = rng.uniform(config.min_radius_m, config.max_radius_m);
      tree.height_m = rng.uniform(config.min_height_m, config.max_height_m);
      tree.x_m =
          rng.uniform(world.start_zone_x_m + tree.radius_m, world.goal_zone_x_m - tree.radius_m);
      tree.y_m = rng.uniform(-half_width_m + tree.radius_m, half_width_m - tree.radius_m);
      placed = true;
      for (const Tree& other : world.trees) {
        const double dx = tree.x_m - other.x_m;
        const double dy = tree.y_m - other.y_m;
        const double min_centre_m = tree.radius_m + other.radius_m + config.min_tree_gap_m;
        // Strict: touching trunks count as overlapping.
        if (dx * dx + dy * dy <= min_centre_m * min_centre_m) {
          placed = false;
          break;
        }
      }
      if (placed) {
        world.trees.push_back(tree);
      }
    }
    if (!placed) {
      throw std::runtime_error("generateForest: could not place tree " + std::to_string(i) +
                               " without overlap (seed " + std::to_string(seed) + ")");
    }
  }
  return world;
}

ForestWorld generateForest(ForestDensity density, std::uint64_t seed,
                           const ForestGeneratorConfig& config) {
  return generateForest(treeCount(density), seed, config);
}

}  // namespace trustfly::simulator
