#include "trustfly/common/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace trustfly {
namespace {

// GIVEN a piece p(t) = 1 + 2t + 3t^2 + ... + 9t^8 on each axis (scaled per axis)
PieceCoeffs rampCoeffs() {
  PieceCoeffs c;
  for (int i = 0; i < kNumPolynomialCoeffs; ++i) {
    c(0, i) = i + 1.0;
    c(1, i) = -(i + 1.0);
    c(2, i) = 0.5 * (i + 1.0);
  }
  return c;
}

double analytic(double t, int d) {
  // d-th derivative of sum_{i} (i+1) t^i
  double v = 0.0;
  for (int i = d; i <= kMaxPolynomialDegree; ++i) {
    double f = 1.0;
    for (int k = 0; k < d; ++k) f *= (i - k);
    v += (i + 1.0) * f * std::pow(t, i - d);
  }
  return v;
}

TEST(Trajectory, PieceDerivativesMatchAnalytic) {
  const PieceCoeffs c = rampCoeffs();
  for (double t : {0.0, 0.3, 0.77, 1.2}) {
    for (int d = 0; d <= kMaxPolynomialDegree; ++d) {
      const Eigen::Vector3d v = evaluatePiece(c, t, d);
      const double a = analytic(t, d);
      EXPECT_NEAR(v.x(), a, 1e-9 * std::max(1.0, std::abs(a))) << "t=" << t << " d=" << d;
      EXPECT_NEAR(v.y(), -a, 1e-9 * std::max(1.0, std::abs(a)));
      EXPECT_NEAR(v.z(), 0.5 * a, 1e-9 * std::max(1.0, std::abs(a)));
    }
  }
  EXPECT_EQ(evaluatePiece(c, 0.5, kMaxPolynomialDegree + 1), Eigen::Vector3d::Zero());
}

TEST(Trajectory, LocatesPiecesAndRespectsCoverage) {
  // GIVEN two constant-velocity pieces: 1 m/s in x for 2 s, then 1 m/s in y for 1 s
  PolynomialPiece a;
  a.duration_s = 2.0;
  a.coeffs_W(0, 1) = 1.0;
  PolynomialPiece b;
  b.duration_s = 1.0;
  b.coeffs_W(0, 0) = 2.0;
  b.coeffs_W(1, 1) = 1.0;
  const Trajectory traj(10.0, {a, b});
  EXPECT_DOUBLE_EQ(traj.totalDuration(), 3.0);
  EXPECT_TRUE(traj.isValid());
  // WHEN evaluated inside each piece THEN the right piece answers
  EXPECT_TRUE(traj.evaluate(11.0, 0)->isApprox(Eigen::Vector3d(1.0, 0, 0)));
  EXPECT_TRUE(traj.evaluate(12.5, 0)->isApprox(Eigen::Vector3d(2.0, 0.5, 0)));
  EXPECT_TRUE(traj.flatOutput(12.5)->velocity_W.isApprox(Eigen::Vector3d(0, 1, 0)));
  // THEN outside the covered interval there is no answer, but the clamped query holds the end
  EXPECT_FALSE(traj.evaluate(9.99, 0).has_value());
  EXPECT_FALSE(traj.flatOutput(13.01).has_value());
  EXPECT_TRUE(traj.flatOutputClamped(20.0)->position_W.isApprox(Eigen::Vector3d(2.0, 1.0, 0)));
}

TEST(Trajectory, RejectsInvalidPieces) {
  PolynomialPiece p;
  p.duration_s = 1.0;
  const char* why = nullptr;
  EXPECT_FALSE(Trajectory(0.0, {}).isValid(&why));
  p.duration_s = -1.0;
  EXPECT_FALSE(Trajectory(0.0, {p}).isValid(&why));
  EXPECT_NE(std::string(why).find("duration"), std::string::npos);
  p.duration_s = 1.0;
  p.coeffs_W(2, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(Trajectory(0.0, {p}).isValid(&why));
  EXPECT_NE(std::string(why).find("coefficient"), std::string::npos);
  p.coeffs_W(2, 3) = 0.0;
  EXPECT_FALSE(Trajectory(std::numeric_limits<double>::infinity(), {p}).isValid());
  EXPECT_FALSE(Trajectory(0.0, std::vector<PolynomialPiece>(kMaxTrajectoryPieces + 1, p)).isValid());
  EXPECT_TRUE(Trajectory(0.0, std::vector<PolynomialPiece>(kMaxTrajectoryPieces, p)).isValid());
}

}  // namespace
}  // namespace trustfly
