#include "trustfly/simulator/forest_generator.hpp"
#include "trustfly/common/prng.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace trustfly::simulator {
namespace {

TEST(SimForestGenerator, SameSeedGivesBitIdenticalForests) {
  // GIVEN two generations with one seed, and one with another seed
  const ForestWorld a = generateForest(ForestDensity::kDense, 42);
  const ForestWorld b = generateForest(ForestDensity::kDense, 42);
  const ForestWorld c = generateForest(ForestDensity::kDense, 43);
  // THEN the first two agree bit for bit and the third differs
  ASSERT_EQ(a.trees.size(), b.trees.size());
  for (size_t i = 0; i < a.trees.size(); ++i) {
    EXPECT_EQ(a.trees[i].x_m, b.trees[i].x_m);
    EXPECT_EQ(a.trees[i].y_m, b.trees[i].y_m);
    EXPECT_EQ(a.trees[i].radius_m, b.trees[i].radius_m);
    EXPECT_EQ(a.trees[i].height_m, b.trees[i].height_m);
  }
  EXPECT_NE(a.trees[0].x_m, c.trees[0].x_m);
  EXPECT_EQ(a.seed, 42u);
}

TEST(SimForestGenerator, PrngMatchesPublishedReferenceAndPinnedSeedOne) {
  // GIVEN splitmix64 from state 0: its first output is the published reference value
  std::uint64_t state = 0;
  EXPECT_EQ(splitMix64(&state), 0xE220A8397B1DCDAFULL);
  // AND the first trees of seed 1 are pinned, so any change of the PRNG or of the draw order
  // (which would silently change every experiment's forest) fails here.
  const ForestWorld w = generateForest(ForestDensity::kSparse, 1);
  ASSERT_EQ(w.trees.size(), 50u);
  // {x_m, y_m, radius_m, height_m}
  const double expected[3][4] = {
      {39.699696885454166, -2.1102715404686263, 0.29058436663177012, 4.5613098598165713},
      {7.7952034704235, -2.3075321444672587, 0.28943568331199232, 3.4307161102333086},
      {62.404822052724441, 8.848606739824934, 0.32343049695372006, 4.6551295902317555}};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(w.trees[static_cast<size_t>(i)].x_m, expected[i][0], 1e-12) << i;
    EXPECT_NEAR(w.trees[static_cast<size_t>(i)].y_m, expected[i][1], 1e-12) << i;
    EXPECT_NEAR(w.trees[static_cast<size_t>(i)].radius_m, expected[i][2], 1e-12) << i;
    EXPECT_NEAR(w.trees[static_cast<size_t>(i)].height_m, expected[i][3], 1e-12) << i;
  }
}

TEST(SimForestGenerator, CountsRangesZonesAndNoOverlapForEveryDensity) {
  for (const auto density :
       {ForestDensity::kSparse, ForestDensity::kMedium, ForestDensity::kDense}) {
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      // GIVEN a generated forest
      const ForestWorld w = generateForest(density, seed);
      // THEN it has exactly 50 / 100 / 200 trees, each inside the SPEC ranges and zones
      EXPECT_EQ(static_cast<int>(w.trees.size()), treeCount(density));
      EXPECT_EQ(w.length_m, 70.0);
      EXPECT_EQ(w.width_m, 20.0);
      for (size_t i = 0; i < w.trees.size(); ++i) {
        const Tree& t = w.trees[i];
        EXPECT_GE(t.radius_m, 0.15);
        EXPECT_LE(t.radius_m, 0.35);
        EXPECT_GE(t.height_m, 3.0);
        EXPECT_LE(t.height_m, 6.0);
        EXPECT_GE(t.x_m - t.radius_m, 3.0) << "start zone";
        EXPECT_LE(t.x_m + t.radius_m, 67.0) << "goal zone";
        EXPECT_LE(std::abs(t.y_m) + t.radius_m, 10.0);
        // AND no two trunks touch, so gaps exist between neighbours
        for (size_t j = 0; j < i; ++j) {
          const Tree& o = w.trees[j];
          EXPECT_GT(std::hypot(t.x_m - o.x_m, t.y_m - o.y_m), t.radius_m + o.radius_m);
        }
      }
    }
  }
}

TEST(SimForestGenerator, RadiiAndHeightsSpanTheirRanges) {
  // GIVEN many trees, THEN the uniform draws fill their ranges (mean near the centre)
  const ForestWorld w = generateForest(1000, 7);
  double mean_r = 0.0, mean_h = 0.0, mean_y = 0.0;
  for (const Tree& t : w.trees) {
    mean_r += t.radius_m;
    mean_h += t.height_m;
    mean_y += t.y_m;
  }
  mean_r /= 1000.0;
  mean_h /= 1000.0;
  mean_y /= 1000.0;
  EXPECT_NEAR(mean_r, 0.25, 0.01);
  EXPECT_NEAR(mean_h, 4.5, 0.1);
  EXPECT_NEAR(mean_y, 0.0, 0.7);
}

TEST(SimForestGenerator, ParseDensity) {
  EXPECT_EQ(parseDensity("sparse"), ForestDensity::kSparse);
  EXPECT_EQ(parseDensity("medium"), ForestDensity::kMedium);
  EXPECT_EQ(parseDensity("dense"), ForestDensity::kDense);
  try {
    parseDensity("Dense!");
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Dense!"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("sparse, medium, dense"), std::string::npos);
  }
}

TEST(SimForestGenerator, ImpossiblePackingThrowsInsteadOfLooping) {
  ForestGeneratorConfig config;
  config.max_attempts_per_tree = 50;
  EXPECT_THROW(generateForest(100000, 1, config), std::runtime_error);
}

}  // namespace
}  // namespace trustfly::simulator
