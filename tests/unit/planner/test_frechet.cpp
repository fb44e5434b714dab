// Discrete Frechet distance (paper eq. 23) against a brute-force evaluation of the definition:
// every order-preserving complete coupling enumerated, max over the coupling, min over couplings.
#include <trustfly/planner/frechet.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>
#include <vector>

namespace trustfly::planner {
namespace {

using Curve = std::vector<Eigen::Vector3d>;

// Enumerates every monotone coupling (alpha, beta): steps (1,0), (0,1), (1,1) from (0,0) to
// (n-1, m-1); returns min over couplings of the max pair distance (definition 23).
void enumerate(const Curve& p, const Curve& q, size_t i, size_t j, double running, double* best) {
  running = std::max(running, (p[i] - q[j]).norm());
  if (i + 1 == p.size() && j + 1 == q.size()) {
    *best = std::min(*best, running);
    return;
  }
  if (i + 1 < p.size()) enumerate(p, q, i + 1, j, running, best);
  if (j + 1 < q.size()) enumerate(p, q, i, j + 1, running, best);
  if (i + 1 < p.size() && j + 1 < q.size()) enumerate(p, q, i + 1, j + 1, running, best);
}

double bruteForce(const Curve& p, const Curve& q) {
  double best = std::numeric_limits<double>::infinity();
  enumerate(p, q, 0, 0, 0.0, &best);
  return best;
}

Curve randomCurve(std::mt19937_64& rng, int n) {
  std::normal_distribution<double> g(0.0, 1.0);
  Curve c;
  for (int i = 0; i < n; ++i) c.emplace_back(g(rng), g(rng), g(rng));
  return c;
}

TEST(Frechet, MatchesBruteForceOnSmallRandomCurves) {
  // GIVEN random curves with 1..5 points each
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + trial % 5;
    const int m = 1 + (trial / 5) % 5;
    const Curve p = randomCurve(rng, n);
    const Curve q = randomCurve(rng, m);
    // WHEN computed by dynamic programming THEN it equals the enumerated definition
    EXPECT_NEAR(discreteFrechetDistance(p, q), bruteForce(p, q), 1e-12) << n << "x" << m;
    // AND it is symmetric
    EXPECT_NEAR(discreteFrechetDistance(p, q), discreteFrechetDistance(q, p), 1e-12);
  }
}

TEST(Frechet, TextbookCases) {
  // Parallel segments one apart: the distance is the offset.
  const Curve a = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  const Curve b = {{0, 1, 0}, {1, 1, 0}, {2, 1, 0}};
  EXPECT_NEAR(discreteFrechetDistance(a, b), 1.0, 1e-15);
  // A curve and its reverse: the endpoints must be coupled, so 2 (the Hausdorff distance is 0).
  const Curve r = {{2, 0, 0}, {1, 0, 0}, {0, 0, 0}};
  EXPECT_NEAR(discreteFrechetDistance(a, r), 2.0, 1e-15);
  // Identical curves: 0; a single point against a curve: its farthest point.
  EXPECT_NEAR(discreteFrechetDistance(a, a), 0.0, 1e-15);
  const Curve point = {{0, 0, 0}};
  EXPECT_NEAR(discreteFrechetDistance(point, a), 2.0, 1e-15);
  // Resampling: a curve against a denser sampling of itself is bounded by half the spacing.
  const Curve dense = {{0, 0, 0}, {0.5, 0, 0}, {1, 0, 0}, {1.5, 0, 0}, {2, 0, 0}};
  EXPECT_NEAR(discreteFrechetDistance(a, dense), 0.5, 1e-15);
  // The dog-leash example: a detour of height 3 in the middle of one curve.
  const Curve detour = {{0, 0, 0}, {1, 3, 0}, {2, 0, 0}};
  EXPECT_NEAR(discreteFrechetDistance(a, detour), 3.0, 1e-15);
}

TEST(Frechet, RowFormContinuesFromAPrefix) {
  // GIVEN a curve split into a prefix and a suffix (as a tree path is parent + child)
  std::mt19937_64 rng(3);
  const Curve p = randomCurve(rng, 9);
  const Curve q = randomCurve(rng, 6);
  std::vector<double> a(q.size()), b(q.size());
  frechetFirstRow(p[0], q.data(), 6, a.data());
  for (size_t i = 1; i < p.size(); ++i) {
    frechetNextRow(p[i], q.data(), 6, a.data(), b.data());
    std::swap(a, b);
    // THEN after each point the last entry is the distance of that prefix
    const Curve prefix(p.begin(), p.begin() + static_cast<long>(i) + 1);
    EXPECT_NEAR(frechetFromRow(a.back()), bruteForce(prefix, q), 1e-12);
  }
}

}  // namespace
}  // namespace trustfly::planner
