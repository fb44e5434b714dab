// The dense-grid path of the trust model (EsdfView: the published local ESDF) gives the same bits
// as the generic per-query path (one EsdfView::distance() per sphere, distanceAndGradient() at the
// vehicle), at every SIMD level the CPU has (scalar, AVX2, AVX-512), including windows the sphere
// line leaves, vehicles outside the window and odd sphere counts; and the tree form of the
// prediction equals whole paths on the grid.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <random>
#include <vector>

#include "trustfly/common/esdf_view.hpp"
#include "trustfly/trust/trust_model.hpp"

namespace trustfly::trust {
namespace {

// Same field, but not an EsdfView: the model queries it once per sphere (the reference path).
class PerQuery final : public DistanceField {
 public:
  explicit PerQuery(const EsdfView& grid) : grid_(grid) {}
  bool distance(const Eigen::Vector3d& p, double* d) const override { return grid_.distance(p, d); }
  bool distanceAndGradient(const Eigen::Vector3d& p, double* d, Eigen::Vector3d* g) const override {
    return grid_.distanceAndGradient(p, d, g);
  }

 private:
  const EsdfView& grid_;
};

// A 6.4 x 5.0 x 2.0 m window at 0.1 m (deliberately not square) with 12 trees and a ceiling.
struct Forest {
  static constexpr int kX = 64, kY = 50, kZ = 20;
  Eigen::Vector3d origin{-1.05, -2.45, 0.25};
  std::vector<float> voxels = std::vector<float>(static_cast<size_t>(kX) * kY * kZ);
  EsdfView grid;
  Forest() {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> ux(-1.0, 5.3), uy(-2.4, 2.5), ur(0.15, 0.35);
    std::vector<Eigen::Vector3d> trees;
    for (int i = 0; i < 12; ++i) trees.emplace_back(ux(rng), uy(rng), ur(rng));
    for (int z = 0; z < kZ; ++z) {
      for (int y = 0; y < kY; ++y) {
        for (int x = 0; x < kX; ++x) {
          const Eigen::Vector3d c = origin + 0.1 * Eigen::Vector3d(x, y, z);
          double d = 2.1 - c.z();  // ceiling at 2.1 m (a negative distance above it)
          for (const auto& t : trees) {
            d = std::min(d, std::hypot(c.x() - t.x(), c.y() - t.y()) - t.z());
          }
          voxels[static_cast<size_t>(x) + kX * (static_cast<size_t>(y) + kY * z)] =
              static_cast<float>(d);
        }
      }
    }
    grid.reset(voxels.data(), Eigen::Vector3i(kX, kY, kZ), origin, 0.1);
  }
};

// Every level the CPU supports, best first, restoring the level afterwards.
std::vector<detail::GridSimd> levels() {
  std::vector<detail::GridSimd> out;
  for (int l = static_cast<int>(detail::gridSimdSupported()); l >= 0; --l) {
    out.push_back(static_cast<detail::GridSimd>(l));
  }
  return out;
}

class GridKernel : public ::testing::Test {
 protected:
  void TearDown() override { detail::setGridSimd(detail::gridSimdSupported()); }
  Forest forest;
};

TEST_F(GridKernel, SampleFactorsEqualPerQueryPathBitForBit) {
  // GIVEN random vehicle states inside, near and outside the window (lines leaving the window)
  const PerQuery reference(forest.grid);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(-2.0, 6.5), uy(-3.5, 3.5), uz(0.0, 2.5),
      uv(-2.0, 2.0), uyaw(-4.0, 4.0);
  for (const int spheres : {20, 7, 1, 64}) {
    TrustConfig config;
    config.visibility_spheres = spheres;
    for (const detail::GridSimd level : levels()) {
      ASSERT_EQ(detail::setGridSimd(level), level);
      int compared = 0, partial_lines = 0;
      for (int k = 0; k < 4000; ++k) {
        const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng)), v(uv(rng), uv(rng), 0.3 * uv(rng));
        const double yaw = uyaw(rng);
        // WHEN computing the factors on the grid and through the per-query reference
        const auto fast = sampleFactors(config, p, v, yaw, forest.grid);  // dispatches to grid
        const auto slow = sampleFactorsWith(config, p, v, yaw, reference);
        // THEN both agree exactly (same sample taken or not, same S, F, counters)
        ASSERT_EQ(fast.has_value(), slow.has_value()) << "level " << static_cast<int>(level);
        if (!fast) continue;
        ++compared;
        partial_lines += slow->spheres_outside_field > 0 ? 1 : 0;
        ASSERT_EQ(fast->safety, slow->safety) << "level " << static_cast<int>(level) << " k " << k;
        ASSERT_EQ(fast->visibility, slow->visibility)
            << "level " << static_cast<int>(level) << " spheres " << spheres << " k " << k;
        ASSERT_EQ(fast->clearance_m, slow->clearance_m);
        ASSERT_EQ(fast->spheres_outside_field, slow->spheres_outside_field);
      }
      EXPECT_GT(compared, 1000);
      EXPECT_GT(partial_lines, 50);  // the line-leaves-the-window branch was exercised
      // The visibility entry point alone (no vehicle query) agrees too.
      for (int k = 0; k < 500; ++k) {
        const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
        const double yaw = uyaw(rng);
        int out_fast = -1, out_slow = -2;
        ASSERT_EQ(visibilityFactor(config, p, yaw, forest.grid, &out_fast),
                  visibilityFactorWith(config, p, yaw, reference, &out_slow));
        ASSERT_EQ(out_fast, out_slow);
      }
    }
  }
}

TEST_F(GridKernel, PredictionsAndTreeSegmentsEqualPerQueryPath) {
  // GIVEN a mid-window start state and 30 arcs of 45 samples through the forest, exact mode
  // (the fast mode has its own test: test_trust_fast_prediction.cpp)
  TrustConfig config;
  config.prediction = PredictionMode::kExact;
  const PerQuery reference(forest.grid);
  TrustState start = initialTrustState(config);
  for (int i = 0; i < 9; ++i) addTrustSample(config, &start, 0.8, 0.7, 0.05 * i);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uw(-0.75, 0.75), uz(0.6, 1.9);
  constexpr int kN = 45;
  for (const detail::GridSimd level : levels()) {
    detail::setGridSimd(level);
    for (int c = 0; c < 30; ++c) {
      const double w = uw(rng), z = uz(rng), yaw0 = 0.5 * uw(rng);
      std::vector<Eigen::Vector3d> p(kN), v(kN);
      std::vector<double> yaw(kN);
      for (int j = 0; j < kN; ++j) {
        yaw[j] = yaw0 + w * 0.05 * j;
        v[j] = Eigen::Vector3d(2.0 * std::cos(yaw[j]), 2.0 * std::sin(yaw[j]), 0.1);
        p[j] = (j == 0 ? Eigen::Vector3d(0.0, 0.0, z) : p[j - 1] + 0.05 * v[j - 1]);
      }
      // WHEN predicting on the grid, per query, and as a chain of 3 tree edges on the grid
      TrustState end_fast, end_slow;
      const double fast =
          predictAverageTrust(config, start, p.data(), v.data(), yaw.data(), kN, forest.grid,
                              &end_fast);
      const double slow = predictAverageTrustWith(config, start, p.data(), v.data(), yaw.data(),
                                                  kN, reference, &end_slow);
      TrustPrediction e1, e2, e3;
      predictTrustSegment(config, start, &p[0], &v[0], &yaw[0], 10, forest.grid, &e1);
      predictTrustSegment(config, e1, &p[10], &v[10], &yaw[10], 20, forest.grid, &e2);
      predictTrustSegment(config, e2, &p[30], &v[30], &yaw[30], 15, forest.grid, &e3);
      // THEN all three agree exactly
      ASSERT_EQ(fast, slow) << "level " << static_cast<int>(level) << " arc " << c;
      ASSERT_EQ(end_fast.trust, end_slow.trust);
      ASSERT_EQ(end_fast.window_visibility, end_slow.window_visibility);
      ASSERT_EQ(e3.averageTrust(), fast);
      ASSERT_EQ(e3.end.window_safety, end_fast.window_safety);
    }
  }
}

TEST_F(GridKernel, PredictionKernelEqualsPerSampleFactorsAtEveryLevel) {
  // GIVEN random samples inside, near and outside the window (lines that leave it), in chunks of
  // 1..64 (the prediction's kernel puts 8 samples in a vector at AVX-512), exact mode
  TrustConfig config;
  config.prediction = PredictionMode::kExact;
  detail::GridGeometry g;
  ASSERT_TRUE(detail::makeGridGeometry(forest.grid, &g));
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> ux(-2.0, 6.5), uy(-3.5, 3.5), uz(0.0, 2.5),
      uv(-2.0, 2.0), uyaw(-4.0, 4.0);
  for (const int spheres : {20, 7, 1, 64}) {
    config.visibility_spheres = spheres;
    const detail::SphereTable table = detail::makeSphereTable(config);
    for (const detail::GridSimd level : levels()) {
      detail::setGridSimd(level);
      int partial = 0;
      for (int c = 0; c < 60; ++c) {
        const int n = 1 + static_cast<int>(rng() % 64);
        std::vector<Eigen::Vector3d> p(n), v(n);
        std::vector<double> yaw(n), s(n), f(n);
        std::vector<unsigned char> ok(n);
        for (int j = 0; j < n; ++j) {
          p[j] = Eigen::Vector3d(ux(rng), uy(rng), uz(rng));
          v[j] = Eigen::Vector3d(uv(rng), uv(rng), 0.3 * uv(rng));
          yaw[j] = uyaw(rng);
        }
        // WHEN the prediction's kernel computes the chunk
        detail::gridFactors(config, table, g, p.data(), v.data(), yaw.data(), n, s.data(),
                            f.data(), ok.data());
        // THEN every sample equals sampleFactors() (the online path) bit for bit
        for (int j = 0; j < n; ++j) {
          const auto one = sampleFactors(config, p[j], v[j], yaw[j], forest.grid);
          ASSERT_EQ(ok[j] != 0, one.has_value()) << "level " << static_cast<int>(level);
          if (!one) continue;
          partial += one->spheres_outside_field > 0 ? 1 : 0;
          ASSERT_EQ(s[j], one->safety);
          ASSERT_EQ(f[j], one->visibility) << "level " << static_cast<int>(level) << " j " << j;
        }
      }
      EXPECT_GT(partial, 50);
    }
  }
}

TEST_F(GridKernel, InvalidViewTakesNoSample) {
  const TrustConfig config;
  const EsdfView invalid;
  EXPECT_FALSE(sampleFactors(config, {0, 0, 1}, {1, 0, 0}, 0.0, invalid));
  int outside = 0;
  EXPECT_EQ(visibilityFactor(config, {0, 0, 1}, 0.0, invalid, &outside), 1.0);
  EXPECT_EQ(outside, config.visibility_spheres);
  const TrustState start = initialTrustState(config);
  std::vector<Eigen::Vector3d> p(5, Eigen::Vector3d(0, 0, 1)), v(5, Eigen::Vector3d(1, 0, 0));
  std::vector<double> yaw(5, 0.0);
  EXPECT_EQ(predictAverageTrust(config, start, p.data(), v.data(), yaw.data(), 5, invalid),
            start.trust);
}

TEST_F(GridKernel, LevelSwitchIsClampedToTheCpu) {
  EXPECT_EQ(detail::setGridSimd(detail::GridSimd::kScalar), detail::GridSimd::kScalar);
  EXPECT_EQ(detail::gridSimd(), detail::GridSimd::kScalar);
  EXPECT_EQ(detail::setGridSimd(detail::GridSimd::kAvx512), detail::gridSimdSupported());
}

}  // namespace
}  // namespace trustfly::trust
