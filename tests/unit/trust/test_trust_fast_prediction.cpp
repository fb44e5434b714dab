// The fast forward prediction (prediction.mode fast: float sphere reads, polynomial sin/cos/exp;
// AVX-512F CPUs) against the exact one, its oracle: the measured error bound of S, F and of the
// predicted average trust over many random forests and paths (windows the lines leave, vehicles
// outside, ceilings, large and negative yaws), identical sample/no-sample decisions, chained tree
// segments equal to whole paths bit for bit, determinism, exactness where the fast kernel does not
// run (below AVX-512, non-grid fields, the online sampleFactors()), and the config key.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "trustfly/common/esdf_view.hpp"
#include "trustfly/trust/trust_model.hpp"

namespace trustfly::trust {
namespace {

// Bounds asserted below, with the values measured on an AVX-512 (Zen 5) machine.
constexpr double kMaxSafetyError = 1e-14;       // measured 1.1e-16: polynomial exp
constexpr double kMaxVisibilityError = 1e-6;    // measured 2.2e-7: float reads and sum
constexpr double kMaxAverageTrustError = 2e-7;  // measured 2.6e-8: T(ξ) of eq. (25)

// A random forest window: nx x ny x nz voxels at 0.1 m, trees of radius 0.15-0.4 m, optionally a
// ceiling (z varies, so the z weight matters) and a floor.
struct RandomForest {
  std::vector<float> voxels;
  EsdfView grid;
  RandomForest(unsigned seed, int nx, int ny, int nz, bool ceiling) {
    std::mt19937 rng(seed);
    const Eigen::Vector3d origin(-0.05 * nx + 0.05, -0.05 * ny + 0.05, 0.05);
    std::uniform_real_distribution<double> ux(origin.x(), -origin.x()), uy(origin.y(), -origin.y()),
        ur(0.15, 0.4);
    std::vector<Eigen::Vector3d> trees;
    const int count = 10 + static_cast<int>(rng() % 30);
    for (int i = 0; i < count; ++i) trees.emplace_back(ux(rng), uy(rng), ur(rng));
    const double top = origin.z() + 0.1 * (nz - 1) - 0.4;
    voxels.resize(static_cast<size_t>(nx) * ny * nz);
    for (int z = 0; z < nz; ++z) {
      for (int y = 0; y < ny; ++y) {
        for (int x = 0; x < nx; ++x) {
          const Eigen::Vector3d c = origin + 0.1 * Eigen::Vector3d(x, y, z);
          double d = 10.0;
          if (ceiling) d = std::min({d, top - c.z(), c.z() - 0.1});
          for (const auto& t : trees) {
            d = std::min(d, std::hypot(c.x() - t.x(), c.y() - t.y()) - t.z());
          }
          voxels[static_cast<size_t>(x) + nx * (static_cast<size_t>(y) + ny * z)] =
              static_cast<float>(d);
        }
      }
    }
    grid.reset(voxels.data(), Eigen::Vector3i(nx, ny, nz), origin, 0.1);
  }
};

struct Path {
  std::vector<Eigen::Vector3d> p, v;
  std::vector<double> yaw;
};

// An arc of n samples at Δt = 0.05 s: speed 0.5-2.5 m/s, yaw rate ±1 rad/s, climb ±0.4 m/s,
// starting anywhere in (and a little outside) the window, yaw0 in ±10 rad.
Path randomArc(std::mt19937& rng, const EsdfView& grid, int n) {
  const Eigen::Vector3d lo = grid.origin() - Eigen::Vector3d(0.5, 0.5, 0.0);
  const Eigen::Vector3d hi =
      grid.origin() + 0.1 * (grid.size().cast<double>() - Eigen::Vector3d::Ones()) +
      Eigen::Vector3d(0.5, 0.5, 0.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  Eigen::Vector3d p(lo.x() + u01(rng) * (hi.x() - lo.x()), lo.y() + u01(rng) * (hi.y() - lo.y()),
                    lo.z() + 0.2 + u01(rng) * (hi.z() - lo.z() - 0.4));
  double yaw = -10.0 + 20.0 * u01(rng);
  const double speed = 0.5 + 2.0 * u01(rng), w = -1.0 + 2.0 * u01(rng),
               vz = -0.4 + 0.8 * u01(rng);
  Path path;
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d v(speed * std::cos(yaw), speed * std::sin(yaw), vz);
    path.p.push_back(p);
    path.v.push_back(v);
    path.yaw.push_back(yaw);
    p += 0.05 * v;
    yaw += 0.05 * w;
  }
  return path;
}

TrustConfig withMode(PredictionMode mode) {
  TrustConfig c;
  c.prediction = mode;
  return c;
}

// A start state in the middle of a window, after some updates (random but valid history).
TrustState randomStart(const TrustConfig& config, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.2, 1.0);
  TrustState s = initialTrustState(config);
  const int samples = static_cast<int>(rng() % 70);
  for (int i = 0; i < samples; ++i) addTrustSample(config, &s, u(rng), u(rng), 0.05 * i);
  return s;
}

bool fastKernelRuns() { return detail::gridSimd() == detail::GridSimd::kAvx512; }

class FastPrediction : public ::testing::Test {
 protected:
  void TearDown() override { detail::setGridSimd(detail::gridSimdSupported()); }
};

TEST_F(FastPrediction, PerSampleFactorsWithinBoundAndSameDecisions) {
  // GIVEN random forests and random samples on arcs through, near and outside the windows
  const TrustConfig fast = withMode(PredictionMode::kFast);
  const TrustConfig exact = withMode(PredictionMode::kExact);
  std::mt19937 rng(5);
  double max_ds = 0.0, max_df = 0.0;
  int samples = 0, partial = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const RandomForest forest(seed, 48 + 16 * static_cast<int>(seed % 3), 64, 16 + 4 * (seed % 2),
                              seed % 2 == 0);
    detail::GridGeometry g;
    ASSERT_TRUE(detail::makeGridGeometry(forest.grid, &g));
    for (const int spheres : {20, 7, 1, 33}) {
      TrustConfig f = fast, e = exact;
      f.visibility_spheres = e.visibility_spheres = spheres;
      const detail::SphereTable table = detail::makeSphereTable(f);
      for (int c = 0; c < 60; ++c) {
        const int n = 1 + static_cast<int>(rng() % 64);
        const Path path = randomArc(rng, forest.grid, n);
        std::vector<double> s_fast(n), f_fast(n), s_exact(n), f_exact(n);
        std::vector<unsigned char> ok_fast(n), ok_exact(n);
        // WHEN computing the factors with both kernels
        detail::gridFactors(f, table, g, path.p.data(), path.v.data(), path.yaw.data(), n,
                            s_fast.data(), f_fast.data(), ok_fast.data());
        detail::gridFactors(e, table, g, path.p.data(), path.v.data(), path.yaw.data(), n,
                            s_exact.data(), f_exact.data(), ok_exact.data());
        // THEN the same samples are taken, and S, F agree within the bounds
        for (int j = 0; j < n; ++j) {
          ASSERT_EQ(ok_fast[j], ok_exact[j]) << "seed " << seed << " path " << c << " j " << j;
          if (ok_exact[j] == 0) continue;
          ++samples;
          int outside = 0;
          visibilityFactor(e, path.p[j], path.yaw[j], forest.grid, &outside);
          partial += outside > 0 && outside < spheres ? 1 : 0;
          ASSERT_TRUE(s_fast[j] >= 0.0 && s_fast[j] <= 1.0 && f_fast[j] >= 0.0 && f_fast[j] <= 1.0);
          max_ds = std::max(max_ds, std::abs(s_fast[j] - s_exact[j]));
          max_df = std::max(max_df, std::abs(f_fast[j] - f_exact[j]));
        }
      }
    }
  }
  EXPECT_GT(samples, 20000);
  EXPECT_GT(partial, 300);  // lines leaving the window were exercised
  EXPECT_LE(max_ds, kMaxSafetyError);
  EXPECT_LE(max_df, kMaxVisibilityError);
  if (!fastKernelRuns()) {
    EXPECT_EQ(max_ds, 0.0);  // no AVX-512F: the fast mode is the exact kernel
    EXPECT_EQ(max_df, 0.0);
  }
  RecordProperty("max_abs_safety_error", std::to_string(max_ds));
  RecordProperty("max_abs_visibility_error", std::to_string(max_df));
  std::printf("max |dS| %.3g, max |dF| %.3g over %d samples\n", max_ds, max_df, samples);
}

TEST_F(FastPrediction, AverageTrustWithinBoundOverRandomPaths) {
  // GIVEN 6 random forests, random mid-window start states and 4800 random 40-sample paths
  const TrustConfig fast = withMode(PredictionMode::kFast);
  const TrustConfig exact = withMode(PredictionMode::kExact);
  std::mt19937 rng(17);
  double max_error = 0.0;
  int differing = 0, paths = 0;
  for (unsigned seed = 11; seed <= 16; ++seed) {
    const RandomForest forest(seed, 128, 96, 24, seed % 3 == 0);
    for (int c = 0; c < 800; ++c) {
      const TrustState start = randomStart(exact, rng);
      const Path path = randomArc(rng, forest.grid, 40);
      // WHEN predicting T(ξ) both ways
      TrustState end_fast, end_exact;
      const double t_fast = predictAverageTrust(fast, start, path.p.data(), path.v.data(),
                                                path.yaw.data(), 40, forest.grid, &end_fast);
      const double t_exact = predictAverageTrust(exact, start, path.p.data(), path.v.data(),
                                                 path.yaw.data(), 40, forest.grid, &end_exact);
      // THEN they agree within the bound, with the same samples fed and the same updates
      ASSERT_TRUE(std::isfinite(t_fast));
      ASSERT_EQ(end_fast.samples_total, end_exact.samples_total);
      ASSERT_EQ(end_fast.k, end_exact.k);
      max_error = std::max(max_error, std::abs(t_fast - t_exact));
      differing += t_fast != t_exact ? 1 : 0;
      ++paths;
    }
  }
  EXPECT_LE(max_error, kMaxAverageTrustError);
  if (fastKernelRuns()) {
    EXPECT_GT(differing, paths / 10);  // the fast kernel really ran (it is not the exact one)
  } else {
    EXPECT_EQ(max_error, 0.0);
  }
  RecordProperty("max_abs_trust_error", std::to_string(max_error));
  std::printf("max |dT(xi)| %.3g over %d paths (%d differ)\n", max_error, paths, differing);
}

TEST_F(FastPrediction, ChainedSegmentsEqualWholePathBitForBit) {
  // GIVEN random paths cut into random segments (1..23 samples), as the planner's tree edges
  const TrustConfig fast = withMode(PredictionMode::kFast);
  const RandomForest forest(21, 96, 96, 20, true);
  std::mt19937 rng(23);
  for (int c = 0; c < 300; ++c) {
    const TrustState start = randomStart(fast, rng);
    const int n = 20 + static_cast<int>(rng() % 60);
    const Path path = randomArc(rng, forest.grid, n);
    // WHEN chaining the segments from the parent's prediction
    TrustPrediction chained = startPrediction(start);
    for (int begin = 0; begin < n;) {
      const int len = std::min(n - begin, 1 + static_cast<int>(rng() % 23));
      predictTrustSegment(fast, chained, &path.p[begin], &path.v[begin], &path.yaw[begin], len,
                          forest.grid, &chained);
      begin += len;
    }
    TrustState whole_end;
    const double whole = predictAverageTrust(fast, start, path.p.data(), path.v.data(),
                                             path.yaw.data(), n, forest.grid, &whole_end);
    // THEN average and end state equal the whole-path prediction exactly
    ASSERT_EQ(chained.averageTrust(), whole) << "path " << c;
    ASSERT_EQ(chained.end.trust, whole_end.trust);
    ASSERT_EQ(chained.end.window_safety, whole_end.window_safety);
    ASSERT_EQ(chained.end.window_visibility, whole_end.window_visibility);
    // AND a repeated call gives the same bits (deterministic)
    ASSERT_EQ(predictAverageTrust(fast, start, path.p.data(), path.v.data(), path.yaw.data(), n,
                                  forest.grid),
              whole);
  }
}

TEST_F(FastPrediction, OddInputsTakeTheExactDecisions) {
  // GIVEN samples with non-finite entries, huge yaws (libm range) and a vehicle leaving the window
  const TrustConfig fast = withMode(PredictionMode::kFast);
  const TrustConfig exact = withMode(PredictionMode::kExact);
  const RandomForest forest(31, 64, 64, 16, false);
  detail::GridGeometry g;
  ASSERT_TRUE(detail::makeGridGeometry(forest.grid, &g));
  const detail::SphereTable table = detail::makeSphereTable(fast);
  std::mt19937 rng(37);
  Path path = randomArc(rng, forest.grid, 37);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  path.p[3].x() = nan;
  path.v[5].z() = inf;
  path.yaw[7] = nan;
  path.yaw[8] = 1e6 + 0.3;
  path.yaw[9] = -3e7;
  path.yaw[10] = -1e5;
  path.p[11] = Eigen::Vector3d(100.0, 0.0, 1.0);  // outside the window
  path.p[12].z() = -5.0;                          // below it
  const int n = static_cast<int>(path.p.size());
  std::vector<double> sf(n), ff(n), se(n), fe(n);
  std::vector<unsigned char> of(n), oe(n);
  // WHEN computing the factors both ways
  detail::gridFactors(fast, table, g, path.p.data(), path.v.data(), path.yaw.data(), n, sf.data(),
                      ff.data(), of.data());
  detail::gridFactors(exact, table, g, path.p.data(), path.v.data(), path.yaw.data(), n, se.data(),
                      fe.data(), oe.data());
  // THEN the same samples are rejected and the others agree within the bounds
  for (const int j : {3, 5, 7, 11, 12}) EXPECT_EQ(of[j], 0) << j;
  for (int j = 0; j < n; ++j) {
    ASSERT_EQ(of[j], oe[j]) << j;
    if (oe[j] == 0) continue;
    EXPECT_LE(std::abs(sf[j] - se[j]), kMaxSafetyError) << j;
    EXPECT_LE(std::abs(ff[j] - fe[j]), kMaxVisibilityError) << j;
  }
}

TEST_F(FastPrediction, ExactWhereTheFastKernelDoesNotRun) {
  // GIVEN the fast mode capped below AVX-512, and the online per-sample entry point
  const TrustConfig fast = withMode(PredictionMode::kFast);
  const TrustConfig exact = withMode(PredictionMode::kExact);
  const RandomForest forest(41, 64, 64, 16, true);
  std::mt19937 rng(43);
  for (const detail::GridSimd level : {detail::GridSimd::kAvx2, detail::GridSimd::kScalar}) {
    detail::setGridSimd(level);
    for (int c = 0; c < 40; ++c) {
      const TrustState start = randomStart(exact, rng);
      const Path path = randomArc(rng, forest.grid, 40);
      // THEN the fast mode is the exact kernel there, bit for bit
      ASSERT_EQ(predictAverageTrust(fast, start, path.p.data(), path.v.data(), path.yaw.data(), 40,
                                    forest.grid),
                predictAverageTrust(exact, start, path.p.data(), path.v.data(), path.yaw.data(),
                                    40, forest.grid));
    }
  }
  detail::setGridSimd(detail::gridSimdSupported());
  // AND the online sampleFactors() (trust service, TrustEstimator) ignores the mode
  for (int c = 0; c < 2000; ++c) {
    const Path path = randomArc(rng, forest.grid, 1);
    const auto a = sampleFactors(fast, path.p[0], path.v[0], path.yaw[0], forest.grid);
    const auto b = sampleFactors(exact, path.p[0], path.v[0], path.yaw[0], forest.grid);
    ASSERT_EQ(a.has_value(), b.has_value());
    if (!a) continue;
    ASSERT_EQ(a->safety, b->safety);
    ASSERT_EQ(a->visibility, b->visibility);
  }
}

TEST(FastPredictionConfig, ModeKeyAndDefault) {
  // The default (and the shipped trust.yaml) is fast; exact is a config choice; typos are errors.
  EXPECT_EQ(TrustConfig{}.prediction, PredictionMode::kFast);
  EXPECT_EQ(trustConfigWithOverrides({}).prediction, PredictionMode::kFast);
  EXPECT_EQ(trustConfigWithOverrides({"prediction.mode=exact"}).prediction,
            PredictionMode::kExact);
  EXPECT_EQ(trustConfigWithOverrides({"prediction.mode=fast"}).prediction, PredictionMode::kFast);
  EXPECT_THROW(trustConfigWithOverrides({"prediction.mode=quick"}), ConfigError);
  EXPECT_THROW(trustConfigWithOverrides({"prediction.speed=fast"}), ConfigError);
#ifdef TRUSTFLY_TRUST_CONFIG_YAML
  EXPECT_EQ(loadTrustConfigFile(TRUSTFLY_TRUST_CONFIG_YAML).prediction, PredictionMode::kFast);
#endif
}

}  // namespace
}  // namespace trustfly::trust
