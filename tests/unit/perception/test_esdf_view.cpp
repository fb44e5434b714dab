// EsdfView: trilinear interpolation over the LocalEsdf wire layout, read in place.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "trustfly/common/esdf_view.hpp"

namespace trustfly {
namespace {

struct Grid {
  Eigen::Vector3i size{9, 7, 5};
  Eigen::Vector3d origin_W{-1.0, 2.0, 0.05};
  double res{0.1};
  std::vector<float> data;
  template <typename F>
  void fill(F f) {
    data.resize(size.prod());
    for (int z = 0; z < size.z(); ++z)
      for (int y = 0; y < size.y(); ++y)
        for (int x = 0; x < size.x(); ++x)
          data[x + size.x() * (y + size.y() * z)] =
              static_cast<float>(f(origin_W + Eigen::Vector3d(x, y, z) * res));
  }
  EsdfView view() const { return EsdfView(data.data(), size, origin_W, res); }
};

double affine(const Eigen::Vector3d& p) { return 0.3 + 1.5 * p.x() - 0.7 * p.y() + 2.0 * p.z(); }

TEST(EsdfView, GivenAffineFieldWhenQueriedThenInterpolationAndGradientAreExact) {
  // GIVEN voxel values sampled from an affine function (trilinear reproduces it exactly)
  Grid g;
  g.fill(affine);
  const EsdfView view = g.view();
  ASSERT_TRUE(view.valid());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(0.0, 0.8), uy(0.0, 0.6), uz(0.0, 0.4);
  for (int k = 0; k < 500; ++k) {
    const Eigen::Vector3d p = g.origin_W + Eigen::Vector3d(ux(rng), uy(rng), uz(rng));
    double d = 0.0;
    Eigen::Vector3d grad;
    // WHEN querying anywhere inside  THEN value and gradient are those of the affine function
    ASSERT_TRUE(view.distanceAndGradient(p, &d, &grad));
    EXPECT_NEAR(d, affine(p), 1e-5);
    EXPECT_NEAR(grad.x(), 1.5, 1e-4);
    EXPECT_NEAR(grad.y(), -0.7, 1e-4);
    EXPECT_NEAR(grad.z(), 2.0, 1e-4);
    double d_only = 0.0;
    ASSERT_TRUE(view.distance(p, &d_only));
    EXPECT_DOUBLE_EQ(d, d_only);
  }
}

TEST(EsdfView, GivenCurvedFieldWhenDifferentiatedThenGradientMatchesFiniteDifferences) {
  Grid g;
  g.fill([](const Eigen::Vector3d& p) {
    return std::sin(3.0 * p.x()) * std::cos(2.0 * p.y()) + p.z() * p.z();
  });
  const EsdfView view = g.view();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.02, 0.98);
  const double h = 1e-6;
  for (int k = 0; k < 300; ++k) {
    // Points strictly inside a cell (the interpolant is smooth there).
    const Eigen::Vector3d cell(std::floor(u(rng) * 7), std::floor(u(rng) * 5),
                               std::floor(u(rng) * 3));
    const Eigen::Vector3d p = g.origin_W + (cell + Eigen::Vector3d(u(rng), u(rng), u(rng))) * g.res;
    double d = 0.0;
    Eigen::Vector3d grad;
    ASSERT_TRUE(view.distanceAndGradient(p, &d, &grad));
    for (int a = 0; a < 3; ++a) {
      double dp = 0.0, dm = 0.0;
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[a] = h;
      ASSERT_TRUE(view.distance(p + e, &dp));
      ASSERT_TRUE(view.distance(p - e, &dm));
      EXPECT_NEAR(grad[a], (dp - dm) / (2 * h), 1e-4) << "axis " << a;
    }
  }
}

TEST(EsdfView, GivenVoxelBordersWhenCrossedThenDistanceIsContinuous) {
  Grid g;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> noise(-1.0, 1.0);
  g.data.resize(g.size.prod());
  for (float& v : g.data) v = static_cast<float>(noise(rng));  // rough data: worst case
  const EsdfView view = g.view();
  const double eps = 1e-9;
  for (int a = 0; a < 3; ++a) {
    for (int face = 1; face < g.size[a] - 1; ++face) {
      Eigen::Vector3d p = g.origin_W + Eigen::Vector3d(0.33, 0.27, 0.21) * g.res;
      p[a] = g.origin_W[a] + face * g.res;
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[a] = eps;
      double lo = 0.0, hi = 0.0;
      ASSERT_TRUE(view.distance(p - e, &lo));
      ASSERT_TRUE(view.distance(p + e, &hi));
      EXPECT_NEAR(lo, hi, 1e-6) << "axis " << a << " face " << face;
    }
  }
}

TEST(EsdfView, GivenVoxelCentreWhenQueriedThenRawValueIsReturned) {
  Grid g;
  g.fill(affine);
  const EsdfView view = g.view();
  const Eigen::Vector3i idx(3, 4, 2);
  float raw = 0.0f;
  ASSERT_TRUE(view.voxelValue(idx, &raw));
  EXPECT_EQ(raw, g.data[3 + 9 * (4 + 7 * 2)]);
  EXPECT_EQ(view.voxelValueUnchecked(3, 4, 2), raw);
  double d = 0.0;
  ASSERT_TRUE(view.distance(view.voxelCenter(idx), &d));
  EXPECT_NEAR(d, raw, 1e-6);
  Eigen::Vector3i back;
  ASSERT_TRUE(view.voxelIndex(view.voxelCenter(idx) + Eigen::Vector3d(0.04, -0.04, 0.0), &back));
  EXPECT_EQ(back, idx);
  EXPECT_FALSE(view.voxelValue(Eigen::Vector3i(9, 0, 0), &raw));
  EXPECT_FALSE(view.voxelValue(Eigen::Vector3i(0, -1, 0), &raw));
}

TEST(EsdfView, GivenPointOutsideOrNonFiniteWhenQueriedThenFalseAndOutputsUntouched) {
  Grid g;
  g.fill(affine);
  const EsdfView view = g.view();
  const Eigen::Vector3d max_corner =
      g.origin_W + (g.size.cast<double>().array() - 1).matrix() * g.res;
  EXPECT_TRUE(view.contains(g.origin_W));
  EXPECT_TRUE(view.contains(max_corner));  // the upper faces are inside (t = 1)
  double d = 42.0;
  EXPECT_TRUE(view.distance(max_corner, &d));
  EXPECT_NEAR(d, affine(max_corner), 1e-5);
  d = 42.0;
  Eigen::Vector3d grad(1, 2, 3);
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(g.origin_W - Eigen::Vector3d(1e-6, 0, 0)),
        Eigen::Vector3d(max_corner + Eigen::Vector3d(0, 0, 1e-6)),
        Eigen::Vector3d(std::nan(""), 2.1, 0.1),
        Eigen::Vector3d(-0.9, std::numeric_limits<double>::infinity(), 0.1)}) {
    EXPECT_FALSE(view.contains(p));
    EXPECT_FALSE(view.distance(p, &d));
    EXPECT_FALSE(view.distanceAndGradient(p, &d, &grad));
  }
  EXPECT_EQ(d, 42.0);
  EXPECT_EQ(grad, Eigen::Vector3d(1, 2, 3));
}

TEST(EsdfView, GivenInvalidLayoutWhenConstructedThenEveryQueryFails) {
  std::vector<float> data(8, 1.0f);
  double d = 0.0;
  EXPECT_FALSE(EsdfView(nullptr, {2, 2, 2}, Eigen::Vector3d::Zero(), 0.1).valid());
  EXPECT_FALSE(EsdfView(data.data(), {2, 2, 1}, Eigen::Vector3d::Zero(), 0.1).valid());
  EXPECT_FALSE(EsdfView(data.data(), {2, 2, 2}, Eigen::Vector3d::Zero(), 0.0).valid());
  EsdfView view(data.data(), {2, 2, 2}, Eigen::Vector3d(std::nan(""), 0, 0), 0.1);
  EXPECT_FALSE(view.valid());
  EXPECT_FALSE(view.distance(Eigen::Vector3d::Zero(), &d));
  // Rebinding to a valid layout works without reallocation (the view never copies).
  EXPECT_TRUE(view.reset(data.data(), {2, 2, 2}, Eigen::Vector3d::Zero(), 0.1));
  EXPECT_EQ(view.data(), data.data());
  EXPECT_TRUE(view.distance(Eigen::Vector3d(0.05, 0.05, 0.05), &d));
  EXPECT_NEAR(d, 1.0, 1e-7);
  data[0] = -1.0f;  // in place: the view sees writes to the buffer
  EXPECT_TRUE(view.distance(Eigen::Vector3d::Zero(), &d));
  EXPECT_NEAR(d, -1.0, 1e-7);
}

}  // namespace
}  // namespace trustfly
