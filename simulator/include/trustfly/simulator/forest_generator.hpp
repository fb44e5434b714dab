// Seeded forest generator (SPEC 3.1, paper sec. 6.1): a 70 x 20 x 3 m volume with 50 / 100 / 200
// vertical cylinders, radius U[0.15, 0.35] m, height U[3, 6] m, none in the start zone (x < 3 m)
// or the goal zone (x > 67 m).
//
// Placement rules (beyond the SPEC): a trunk lies entirely inside the zone it may occupy,
// i.e. x - r >= start_zone_x_m, x + r <= goal_zone_x_m and |y| + r <= width_m / 2; and trunks never
// overlap or touch: the surface-to-surface gap between any two trees is at least
// min_tree_gap_m (default 0.0 m, i.e. disjoint), so the forest always has gaps to fly through
// where the random draw leaves room. Trees are drawn by rejection sampling with a portable PRNG
// (prng.hpp), so a seed gives a bit-identical forest on every machine.
#pragma once

#include "trustfly/common/forest.hpp"

#include <cstdint>
#include <string>

namespace trustfly::simulator {

enum class ForestDensity { kSparse, kMedium, kDense };

// 50 / 100 / 200 trees.
int treeCount(ForestDensity density);

// "sparse" | "medium" | "dense" (exact, lower case). Throws std::invalid_argument naming the
// accepted values otherwise.
ForestDensity parseDensity(const std::string& name);
const char* densityName(ForestDensity density);

struct ForestGeneratorConfig {
  double min_radius_m{0.15};
  double max_radius_m{0.35};
  double min_height_m{3.0};
  double max_height_m{6.0};
  double min_tree_gap_m{0.0};        // surface-to-surface, between any two trees
  int max_attempts_per_tree{10000};  // rejection sampling budget
};

// Generates the forest of `tree_count` trees for `seed`. Throws std::runtime_error if the
// rejection budget is exhausted (cannot happen for the SPEC densities with the defaults).
ForestWorld generateForest(int tree_count, std::uint64_t seed,
                           const ForestGeneratorConfig& config = ForestGeneratorConfig{});
ForestWorld generateForest(ForestDensity density, std::uint64_t seed,
                           const ForestGeneratorConfig& config = ForestGeneratorConfig{});

}  // namespace trustfly::simulator
