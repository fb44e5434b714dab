// SignedEdt: exactness against brute force, and accuracy against analytic geometry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "analytic_world.hpp"
#include "trustfly/common/esdf_view.hpp"
#include "trustfly/perception/signed_edt.hpp"

namespace trustfly::perception {
namespace {

TEST(SignedEdt, GivenRandomGridWhenTransformedThenSquaredDistancesEqualBruteForce) {
  const Eigen::Vector3i size(13, 11, 9);
  const int n = size.prod();
  for (unsigned seed : {1u, 2u, 3u}) {
    // GIVEN a random binary grid
    std::mt19937 rng(seed);
    std::bernoulli_distribution occ(seed == 3 ? 0.7 : 0.08);
    std::vector<std::uint8_t> grid(n);
    for (auto& g : grid) g = occ(rng);
    SignedEdt edt(size);
    std::vector<float> out(n);
    // WHEN transformed
    edt.compute(grid.data(), 0.1, 100.0f, nullptr, out.data());
    // THEN every squared distance equals the brute-force minimum over all voxels of the other kind
    auto at = [&](int x, int y, int z) { return x + size.x() * (y + size.y() * z); };
    for (int z = 0; z < size.z(); ++z)
      for (int y = 0; y < size.y(); ++y)
        for (int x = 0; x < size.x(); ++x) {
          float best_occ = SignedEdt::kInfinity, best_free = SignedEdt::kInfinity;
          for (int c = 0; c < size.z(); ++c)
            for (int b = 0; b < size.y(); ++b)
              for (int a = 0; a < size.x(); ++a) {
                const float d2 = float((a - x) * (a - x) + (b - y) * (b - y) + (c - z) * (c - z));
                (grid[at(a, b, c)] ? best_occ : best_free) =
                    std::min(grid[at(a, b, c)] ? best_occ : best_free, d2);
              }
          const int i = at(x, y, z);
          ASSERT_EQ(edt.squaredDistanceToOccupied()[i], best_occ) << x << "," << y << "," << z;
          if (grid[i]) {
            ASSERT_EQ(edt.squaredDistanceToFree()[i], best_free);
            ASSERT_NEAR(out[i], -(std::sqrt(best_free) - 1.0) * 0.1, 1e-6);
          } else {
            ASSERT_NEAR(out[i], std::sqrt(best_occ) * 0.1, 1e-6);
          }
        }
  }
}

TEST(SignedEdt, GivenSparseLongGridsInSequenceWhenTransformedThenSquaredDistancesEqualBruteForce) {
  // GIVEN one transform object fed three different grids in a row: long lines (squared
  // distances up to ~40^2, the integer envelope), few occupied voxels (the skipped inside lines
  // and blocks) and a solid block (deep inside distances)
  const Eigen::Vector3i size(40, 24, 6);
  const int n = size.prod();
  SignedEdt edt(size);
  auto at = [&](int x, int y, int z) { return x + size.x() * (y + size.y() * z); };
  for (unsigned seed : {4u, 5u, 6u}) {
    std::mt19937 rng(seed);
    std::bernoulli_distribution occ(0.004);
    std::vector<std::uint8_t> grid(n);
    for (auto& g : grid) g = occ(rng);
    if (seed != 5u) {
      for (int z = 1; z < 6; ++z)
        for (int y = 3; y < 12; ++y)
          for (int x = 20 + int(seed); x < 33; ++x) grid[at(x, y, z)] = 255;  // any non-zero
    }
    std::vector<float> out(n);
    // WHEN transformed
    edt.compute(grid.data(), 0.1, 100.0f, nullptr, out.data());
    // THEN every squared distance equals the brute-force minimum (no state leaks between calls)
    std::vector<int> occupied, free;
    for (int i = 0; i < n; ++i) (grid[i] ? occupied : free).push_back(i);
    auto best = [&](int i, const std::vector<int>& set) {
      const int x = i % size.x(), y = (i / size.x()) % size.y(), z = i / (size.x() * size.y());
      float b = SignedEdt::kInfinity;
      for (int j : set) {
        const int a = j % size.x() - x, c = (j / size.x()) % size.y() - y,
                  e = j / (size.x() * size.y()) - z;
        b = std::min(b, float(a * a + c * c + e * e));
      }
      return b;
    };
    for (int i = 0; i < n; ++i) {
      ASSERT_EQ(edt.squaredDistanceToOccupied()[i], best(i, occupied)) << seed << " " << i;
      ASSERT_EQ(edt.squaredDistanceToFree()[i], grid[i] ? best(i, free) : 0.0f) << seed << " " << i;
    }
  }
}

TEST(SignedEdt, GivenEmptyOrFullGridWhenTransformedThenValuesClampToMaxDistance) {
  const Eigen::Vector3i size(5, 4, 3);
  SignedEdt edt(size);
  std::vector<std::uint8_t> grid(60, 0);
  std::vector<float> out(60);
  edt.compute(grid.data(), 0.1, 7.5f, nullptr, out.data());
  for (float v : out) EXPECT_EQ(v, 7.5f);
  std::fill(grid.begin(), grid.end(), 1);
  edt.compute(grid.data(), 0.1, 7.5f, nullptr, out.data());
  for (float v : out) EXPECT_EQ(v, -7.5f);
  // A per-layer bound (the analytic ground) caps every value of its layer.
  std::fill(grid.begin(), grid.end(), 0);
  const float bound[3] = {-0.05f, 0.05f, 0.15f};
  edt.compute(grid.data(), 0.1, 7.5f, bound, out.data());
  for (int i = 0; i < 60; ++i) EXPECT_EQ(out[i], bound[i / 20]);
  // ...and an occupied voxel still reads distance 0 to the occupied set in every layer, also
  // where the clamp leaves the layer's sites out (bound <= 0) and the inside is derived from it
  grid[7] = 1;       // layer 0 (bound -0.05 m)
  grid[20 + 3] = 1;  // layer 1
  edt.compute(grid.data(), 0.1, 7.5f, bound, out.data());
  EXPECT_EQ(edt.squaredDistanceToOccupied()[7], 0.0f);
  EXPECT_EQ(edt.squaredDistanceToOccupied()[23], 0.0f);
  EXPECT_EQ(edt.squaredDistanceToFree()[7], 1.0f);
  EXPECT_EQ(edt.squaredDistanceToFree()[23], 1.0f);
  EXPECT_EQ(edt.squaredDistanceToFree()[8], 0.0f);
}

// Brute-force squared distances (voxel units) to the nearest occupied and the nearest free voxel.
void bruteForce(const std::vector<std::uint8_t>& grid, const Eigen::Vector3i& size,
                std::vector<float>* to_occ, std::vector<float>* to_free) {
  const int n = size.prod();
  std::vector<int> occupied, free;
  for (int i = 0; i < n; ++i) (grid[i] ? occupied : free).push_back(i);
  to_occ->assign(n, SignedEdt::kInfinity);
  to_free->assign(n, SignedEdt::kInfinity);
  const int sx = size.x(), sxy = size.x() * size.y();
  for (int i = 0; i < n; ++i) {
    const int x = i % sx, y = (i / sx) % size.y(), z = i / sxy;
    for (int j : grid[i] ? free : occupied) {
      const int a = j % sx - x, b = (j / sx) % size.y() - y, c = j / sxy - z;
      float& best = grid[i] ? (*to_free)[i] : (*to_occ)[i];
      best = std::min(best, float(a * a + b * b + c * c));
    }
    if (grid[i])
      (*to_occ)[i] = 0.0f;
    else
      (*to_free)[i] = 0.0f;
  }
}

void expectExact(SignedEdt* edt, const std::vector<std::uint8_t>& grid, const Eigen::Vector3i& size,
                 const char* what) {
  std::vector<float> out(size.prod()), to_occ, to_free;
  edt->compute(grid.data(), 0.1, 1000.0f, nullptr, out.data());
  bruteForce(grid, size, &to_occ, &to_free);
  for (int i = 0; i < size.prod(); ++i) {
    ASSERT_EQ(edt->squaredDistanceToOccupied()[i], to_occ[i]) << what << " voxel " << i;
    ASSERT_EQ(edt->squaredDistanceToFree()[i], to_free[i]) << what << " voxel " << i;
    const float expected =
        grid[i] ? -(std::sqrt(to_free[i]) - 1.0f) * 0.1f : std::sqrt(to_occ[i]) * 0.1f;
    ASSERT_NEAR(out[i], std::clamp(expected, -1000.0f, 1000.0f), 1e-5f) << what << " voxel " << i;
  }
}

TEST(SignedEdt, GivenOnlyBoundaryOccupiedVoxelsWhenTransformedThenInsideIsSkippedAndExact) {
  // GIVEN thin vertical "trunk" columns (partly observed) and scattered voxels: every occupied
  // voxel has a free face neighbour
  const Eigen::Vector3i size(24, 20, 12);
  auto at = [&](int x, int y, int z) { return x + size.x() * (y + size.y() * z); };
  std::vector<std::uint8_t> grid(size.prod(), 0);
  for (int z = 2; z < 12; ++z) grid[at(5, 7, z)] = 1;  // full-height trunk column
  for (int z = 2; z < 12; ++z) grid[at(6, 7, z)] = 1;  // its neighbour column (a 2-voxel wall)
  for (int z = 4; z < 9; ++z) grid[at(17, 3, z)] = 1;  // partly observed trunk
  grid[at(0, 0, 0)] = 1;                               // window corner
  grid[at(23, 19, 11)] = 1;
  SignedEdt edt(size);
  // WHEN transformed THEN the inside transform is skipped and distances equal brute force
  expectExact(&edt, grid, size, "boundary only");
  EXPECT_FALSE(edt.lastComputeRanInside());
}

TEST(SignedEdt, GivenInteriorVoxelAtTheWindowBorderWhenTransformedThenInsideRunsAndIsExact) {
  // GIVEN a 2 x 2 x 2 block in a window corner: voxel (0,0,0) has only occupied neighbours inside
  // the window (the ones beyond it do not exist, so they are not free), its distance to free
  // space is 2, not 1
  const Eigen::Vector3i size(9, 8, 7);
  auto at = [&](int x, int y, int z) { return x + size.x() * (y + size.y() * z); };
  std::vector<std::uint8_t> grid(size.prod(), 0);
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 2; ++x) grid[at(x, y, z)] = 1;
  SignedEdt edt(size);
  expectExact(&edt, grid, size, "corner block");
  EXPECT_TRUE(edt.lastComputeRanInside());
  EXPECT_EQ(edt.squaredDistanceToFree()[at(0, 0, 0)], 4.0f);
  // WHEN the same object then gets a grid without interior voxels THEN no state leaks
  grid.assign(size.prod(), 0);
  grid[at(4, 4, 3)] = 1;
  expectExact(&edt, grid, size, "single voxel");
  EXPECT_FALSE(edt.lastComputeRanInside());
  // ...and a full grid (no free voxel at all: every inside distance is infinite)
  grid.assign(size.prod(), 1);
  expectExact(&edt, grid, size, "full grid");
  EXPECT_TRUE(edt.lastComputeRanInside());
}

TEST(SignedEdt, GivenRandomSequenceOfGridsWhenTransformedByOneObjectThenEachEqualsBruteForce) {
  // GIVEN one object fed random grids of varying density and vertical structure in sequence
  // (both inside paths, copied and transformed rows, empty grids)
  const Eigen::Vector3i size(21, 17, 10);
  SignedEdt edt(size);
  std::mt19937 rng(99);
  for (int k = 0; k < 12; ++k) {
    std::vector<std::uint8_t> grid(size.prod(), 0);
    const double p = k % 4 == 0 ? 0.0 : (k % 4 == 1 ? 0.01 : (k % 4 == 2 ? 0.05 : 0.4));
    std::bernoulli_distribution occ(p), column(0.03);
    for (auto& g : grid) g = occ(rng);
    for (int y = 0; y < size.y(); ++y)
      for (int x = 0; x < size.x(); ++x)
        if (column(rng)) {
          const int z0 = int(rng() % 5), z1 = z0 + 3 + int(rng() % 6);
          for (int z = z0; z < std::min(z1, size.z()); ++z)
            grid[x + size.x() * (y + size.y() * z)] = 1;
        }
    expectExact(&edt, grid, size, ("sequence " + std::to_string(k)).c_str());
  }
}

TEST(SignedEdt, GivenColumnsOf255OrMoreVoxelsWhenTransformedThenWideColumnPathIsExact) {
  // GIVEN a window taller than the one-byte column distances allow
  const Eigen::Vector3i size(3, 4, 300);
  std::vector<std::uint8_t> grid(size.prod(), 0);
  grid[1 + 3 * (2 + 4 * 3)] = 1;  // z = 3: the farthest voxel is 296 layers up
  grid[0 + 3 * (0 + 4 * 290)] = 1;
  SignedEdt edt(size);
  expectExact(&edt, grid, size, "tall");
}

struct ErrorStats {
  double rmse_voxels{0.0};
  double max_voxels{0.0};
  int inside_checked{0};
};

// Voxelises `world` the way the sensor path does (a voxel is occupied when it contains obstacle
// matter: the surface passes within half a voxel of its centre), transforms it and measures the
// error against the exact distance outside obstacles, at voxel centres and at random points
// through EsdfView; asserts the sign deep inside. "Outside" means beyond the surface voxel layer
// (true distance >= res/2): inside that layer the grid cannot tell obstacle from gap (two trunks
// closer than a voxel merge), which is the resolution limit, not an EDT error.
ErrorStats measure(const testing::World& world, unsigned seed) {
  const double res = 0.1;
  const Eigen::Vector3i size(64, 64, 32);
  const Eigen::Vector3d origin(0.05, 0.05, 0.05);  // centre of voxel (0,0,0)
  const Eigen::Vector3d hi = origin + (size.cast<double>().array() - 1).matrix() * res;
  const int n = size.prod();
  SignedEdt edt(size);
  std::vector<std::uint8_t> grid(n);
  std::vector<float> out(n);
  std::vector<double> truth(n);
  for (int z = 0; z < size.z(); ++z)
    for (int y = 0; y < size.y(); ++y)
      for (int x = 0; x < size.x(); ++x) {
        const int i = x + size.x() * (y + size.y() * z);
        truth[i] = world.sd(origin + Eigen::Vector3d(x, y, z) * res);
        grid[i] = truth[i] < 0.5 * res;
      }
  edt.compute(grid.data(), res, 100.0f, nullptr, out.data());
  ErrorStats stats;
  double sq = 0.0;
  int count = 0;
  for (int i = 0; i < n; ++i) {
    if (truth[i] >= 0.5 * res) {
      const double e = (out[i] - truth[i]) / res;
      sq += e * e;
      stats.max_voxels = std::max(stats.max_voxels, std::abs(e));
      ++count;
    } else if (truth[i] < -0.5 * res) {
      EXPECT_LT(out[i], 0.0f) << "voxel " << i;
    }
  }
  const EsdfView view(out.data(), size, origin, res);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(origin.x(), hi.x()), uy(origin.y(), hi.y()),
      uz(origin.z(), hi.z());
  for (int k = 0; k < 20000; ++k) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    const double t = world.sd(p);
    double d = 0.0;
    EXPECT_TRUE(view.distance(p, &d));
    if (t >= 0.5 * res) {
      const double e = (d - t) / res;
      sq += e * e;
      stats.max_voxels = std::max(stats.max_voxels, std::abs(e));
      ++count;
    } else if (t < -1.4 * res) {  // all 8 interpolation corners are strictly inside
      EXPECT_LT(d, 0.0) << "inside point with non-negative distance";
      ++stats.inside_checked;
    }
  }
  stats.rmse_voxels = std::sqrt(sq / count);
  std::printf("seed %u: rmse %.3f max %.3f voxels\n", seed, stats.rmse_voxels, stats.max_voxels);
  return stats;
}

TEST(SignedEdt, GivenRandomCylinderAndBoxWorldsWhenTransformedThenErrorIsBelowHalfVoxelRms) {
  const Eigen::Vector3d lo(0.05, 0.05, 0.05), hi(6.35, 6.35, 3.15);
  for (unsigned seed = 11; seed < 15; ++seed) {
    // GIVEN capped vertical cylinders and z-rotated boxes
    const ErrorStats s = measure(testing::randomWorld(seed, lo, hi, 5, 3), seed);
    // THEN RMSE < 1/2 voxel and max < 1 voxel outside; negative inside (checked in measure)
    EXPECT_LT(s.rmse_voxels, 0.5) << "seed " << seed;
    EXPECT_LT(s.max_voxels, 1.0) << "seed " << seed;
    EXPECT_GT(s.inside_checked, 50);
  }
}

TEST(SignedEdt, GivenAxisAlignedBoxCornersWhenTransformedThenErrorStaysBelowOneVoxel) {
  // GIVEN the worst case of a binary grid: box corners at every sub-voxel phase
  for (unsigned seed = 21; seed < 24; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    testing::World world;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d half(0.2 + 0.5 * u(rng), 0.2 + 0.5 * u(rng), 0.2 + 0.4 * u(rng));
      world.boxes.push_back(
          {Eigen::Vector3d(1.0 + 1.4 * k + 0.1 * u(rng), 1.0 + 4.3 * u(rng), 1.0 + 1.0 * u(rng)),
           half, 0.0});
    }
    const ErrorStats s = measure(world, seed);
    EXPECT_LT(s.rmse_voxels, 0.5) << "seed " << seed;
    EXPECT_LT(s.max_voxels, 1.0) << "seed " << seed;
  }
}

}  // namespace
}  // namespace trustfly::perception
