// MINCO s = 3 (paper eqs. 26-27, Wang et al. T-RO 2022) and the penalties of eqs. (28)-(36):
// the spline equals the minimum-jerk solution of a dense KKT system, boundary conditions hold,
// and every analytic gradient matches central finite differences for q and T.
#include <trustfly/planner/minco.hpp>
#include <trustfly/planner/trajectory_optimizer.hpp>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <functional>
#include <random>

namespace trustfly::planner {
namespace {

struct Problem {
  Eigen::Matrix3d head;
  Eigen::Matrix3d tail;
  Eigen::Matrix3Xd q;
  Eigen::VectorXd T;
};

Problem makeProblem(int M, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Problem p;
  p.head << 0.0, 1.0, 0.3,  //
      0.0, 0.2, -0.4,       //
      1.0, 0.1, 0.2;
  p.tail << 1.5 * M, 1.2, 0.0,  //
      0.5, -0.3, 0.1,           //
      1.2, 0.0, -0.2;
  p.q.resize(3, M - 1);
  p.T.resize(M);
  for (int i = 0; i < M - 1; ++i) {
    p.q.col(i) << 1.5 * (i + 1) + 0.2 * u(rng), 0.3 * u(rng), 1.0 + 0.2 * u(rng);
  }
  for (int i = 0; i < M; ++i) p.T(i) = 0.8 + 0.3 * u(rng);
  return p;
}

// int_0^T beta3 beta3^T dt for the degree-5 basis (rows/cols 3..5 only).
Eigen::Matrix<double, 6, 6> jerkGram(double T) {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  auto fac = [](int k) { return k * (k - 1) * (k - 2); };
  for (int k = 3; k < 6; ++k) {
    for (int l = 3; l < 6; ++l) {
      const int power = (k - 3) + (l - 3) + 1;
      H(k, l) = fac(k) * fac(l) * std::pow(T, power) / power;
    }
  }
  return H;
}

Eigen::Matrix<double, 1, 6> basisRow(double t, int d) {
  Eigen::Matrix<double, 1, 6> row = Eigen::Matrix<double, 1, 6>::Zero();
  for (int k = d; k < 6; ++k) {
    double f = 1.0;
    for (int i = 0; i < d; ++i) f *= (k - i);
    row(k) = f * std::pow(t, k - d);
  }
  return row;
}

TEST(Minco, EqualsDenseMinimumJerkSolution) {
  for (int M : {1, 2, 3, 6}) {
    // GIVEN fixed q, T and boundary states
    const Problem p = makeProblem(M, 11u + static_cast<unsigned>(M));
    MincoS3 minco;
    minco.setConditions(p.head, p.tail, M);
    minco.generate(p.q, p.T);
    // WHEN the minimum-jerk problem is solved densely: min c^T H c s.t. head, waypoints,
    // C^2 continuity, tail (KKT system, no MINCO structure used)
    const int n = 6 * M;
    const int m = 4 * M + 2;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    Eigen::MatrixXd E = Eigen::MatrixXd::Zero(m, n);
    Eigen::MatrixXd f = Eigen::MatrixXd::Zero(m, 3);
    for (int i = 0; i < M; ++i) H.block<6, 6>(6 * i, 6 * i) = jerkGram(p.T(i));
    int r = 0;
    for (int d = 0; d < 3; ++d, ++r) {
      E.block<1, 6>(r, 0) = basisRow(0.0, d);
      f.row(r) = p.head.col(d).transpose();
    }
    for (int i = 0; i < M - 1; ++i) {
      E.block<1, 6>(r, 6 * i) = basisRow(p.T(i), 0);
      f.row(r++) = p.q.col(i).transpose();
      for (int d = 0; d < 3; ++d, ++r) {
        E.block<1, 6>(r, 6 * i) = basisRow(p.T(i), d);
        E.block<1, 6>(r, 6 * i + 6) = -basisRow(0.0, d);
      }
    }
    for (int d = 0; d < 3; ++d, ++r) {
      E.block<1, 6>(r, 6 * (M - 1)) = basisRow(p.T(M - 1), d);
      f.row(r) = p.tail.col(d).transpose();
    }
    ASSERT_EQ(r, m);
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
    K.topLeftCorner(n, n) = 2.0 * H;
    K.topRightCorner(n, m) = E.transpose();
    K.bottomLeftCorner(m, n) = E;
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n + m, 3);
    rhs.bottomRows(m) = f;
    const Eigen::MatrixXd solution = K.fullPivLu().solve(rhs);
    // THEN MINCO's banded solve gives the same coefficients
    const double scale = solution.topRows(n).cwiseAbs().maxCoeff();
    EXPECT_LT((minco.coeffs() - solution.topRows(n)).cwiseAbs().maxCoeff(), 1e-9 * scale)
        << "M=" << M;
    // AND the boundary conditions and waypoints hold, with C^4 continuity at the joints
    // (jerk and snap continuity are the optimality conditions of s = 3)
    const Eigen::MatrixX3d& c = minco.coeffs();
    for (int d = 0; d < 3; ++d) {
      EXPECT_LT((evaluateQuintic(c.block<6, 3>(0, 0), 0.0, d) - p.head.col(d)).norm(), 1e-9);
      EXPECT_LT(
          (evaluateQuintic(c.block<6, 3>(6 * (M - 1), 0), p.T(M - 1), d) - p.tail.col(d)).norm(),
          1e-9);
    }
    for (int i = 0; i < M - 1; ++i) {
      EXPECT_LT((evaluateQuintic(c.block<6, 3>(6 * i, 0), p.T(i), 0) - p.q.col(i)).norm(), 1e-9);
      for (int d = 0; d <= 4; ++d) {
        EXPECT_LT((evaluateQuintic(c.block<6, 3>(6 * i, 0), p.T(i), d) -
                   evaluateQuintic(c.block<6, 3>(6 * i + 6, 0), 0.0, d))
                      .norm(),
                  1e-7 * (1.0 + scale))
            << "joint " << i << " d=" << d;
      }
    }
    // AND the analytic energy equals the dense quadratic form (eq. 33)
    double dense_energy = 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      dense_energy += solution.topRows(n).col(axis).dot(H * solution.topRows(n).col(axis));
    }
    EXPECT_NEAR(minco.energy(), dense_energy, 1e-9 * std::abs(dense_energy));
  }
}

// Smooth field: one spherical obstacle (exact signed distance, gradient away from it).
class SphereField : public DistanceField {
 public:
  SphereField(Eigen::Vector3d c, double r) : c_(c), r_(r) {}
  bool distance(const Eigen::Vector3d& p, double* d) const override {
    *d = (p - c_).norm() - r_;
    return true;
  }
  bool distanceAndGradient(const Eigen::Vector3d& p, double* d, Eigen::Vector3d* g) const override {
    *d = (p - c_).norm() - r_;
    *g = (p - c_).normalized();
    return true;
  }

 private:
  Eigen::Vector3d c_;
  double r_;
};

struct GradientCase {
  const char* name;
  OptimizerWeights weights;
  std::function<double(const CostTerms&)> term;
};

void expectGradientMatchesFiniteDifferences(TrajectoryOptimizer* opt, const Problem& p,
                                            const char* name) {
  const int M = static_cast<int>(p.T.size());
  Eigen::Matrix3Xd gq;
  Eigen::VectorXd gT;
  opt->cost(p.q, p.T, &gq, &gT, nullptr);
  double max_abs = 0.0;
  std::vector<double> numeric;
  std::vector<double> analytic;
  const double h = 1e-6;
  for (int i = 0; i < M - 1; ++i) {
    for (int a = 0; a < 3; ++a) {
      Eigen::Matrix3Xd qp = p.q, qm = p.q;
      qp(a, i) += h;
      qm(a, i) -= h;
      numeric.push_back((opt->cost(qp, p.T, nullptr, nullptr, nullptr) -
                         opt->cost(qm, p.T, nullptr, nullptr, nullptr)) /
                        (2 * h));
      analytic.push_back(gq(a, i));
    }
  }
  for (int i = 0; i < M; ++i) {
    Eigen::VectorXd Tp = p.T, Tm = p.T;
    Tp(i) += h;
    Tm(i) -= h;
    numeric.push_back((opt->cost(p.q, Tp, nullptr, nullptr, nullptr) -
                       opt->cost(p.q, Tm, nullptr, nullptr, nullptr)) /
                      (2 * h));
    analytic.push_back(gT(i));
  }
  for (double v : numeric) max_abs = std::max(max_abs, std::abs(v));
  ASSERT_GT(max_abs, 0.0) << name;
  for (size_t k = 0; k < numeric.size(); ++k) {
    const double denom = std::max(std::abs(numeric[k]), 1e-3 * max_abs);
    EXPECT_LT(std::abs(analytic[k] - numeric[k]) / denom, 1e-5)
        << name << " component " << k << " analytic " << analytic[k] << " numeric " << numeric[k];
  }
}

TEST(Minco, EveryPenaltyGradientMatchesFiniteDifferences) {
  // GIVEN a 4-piece problem that activates every penalty: an obstacle next to the path, tight
  // dynamic limits, a waypoint below the altitude band
  Problem p = makeProblem(4, 5u);
  p.q.col(1).z() = 0.33;
  SphereField field(p.q.col(0) + Eigen::Vector3d(0.0, 0.55, 0.0), 0.3);
  OptimizerConfig config;
  config.samples_per_piece = 10;
  config.obstacle_threshold_m = 0.5;
  OptimizerLimits limits;
  limits.max_velocity_mps = 1.2;
  limits.max_acceleration_mps2 = 1.5;
  limits.max_jerk_mps3 = 3.0;
  TrajectoryOptimizer opt(config, limits);
  opt.setProblem(p.head, p.tail, p.q, p.T, &field);
  const GradientCase cases[] = {
      {"J_t", {1, 0, 0, 0, 0}, [](const CostTerms& t) { return t.time; }},
      {"J_o", {0, 1, 0, 0, 0}, [](const CostTerms& t) { return t.obstacle; }},
      {"J_e", {0, 0, 1, 0, 0}, [](const CostTerms& t) { return t.energy; }},
      {"J_d", {0, 0, 0, 1, 0}, [](const CostTerms& t) { return t.feasibility; }},
      {"J_z", {0, 0, 0, 0, 1}, [](const CostTerms& t) { return t.altitude; }},
      {"total", {10.0, 1e4, 1.0, 1e2, 1e4}, [](const CostTerms& t) { return t.total; }},
  };
  for (const GradientCase& c : cases) {
    opt.setWeights(c.weights);
    CostTerms terms;
    opt.cost(p.q, p.T, nullptr, nullptr, &terms);
    // THEN the term is active (the test would be vacuous otherwise) ...
    EXPECT_GT(c.term(terms), 0.0) << c.name;
    // ... and its gradient w.r.t. q and T matches central differences
    expectGradientMatchesFiniteDifferences(&opt, p, c.name);
  }
}

TEST(Minco, GradientInUnconstrainedVariablesMatchesFiniteDifferences) {
  // GIVEN the map T(tau) that keeps durations positive
  for (double tau : {-2.0, -0.3, 0.0, 0.4, 2.5}) {
    const double T = TrajectoryOptimizer::tauToDuration(tau);
    EXPECT_GT(T, 0.0);
    EXPECT_NEAR(TrajectoryOptimizer::durationToTau(T), tau, 1e-12);
    const double h = 1e-6;
    EXPECT_NEAR(TrajectoryOptimizer::durationDerivative(tau),
                (TrajectoryOptimizer::tauToDuration(tau + h) -
                 TrajectoryOptimizer::tauToDuration(tau - h)) /
                    (2 * h),
                1e-8);
  }
  // WHEN the total cost is differentiated in x = [q; tau]
  Problem p = makeProblem(3, 9u);
  SphereField field({1.5, 0.3, 1.0}, 0.3);
  OptimizerLimits limits;
  limits.max_velocity_mps = 1.2;
  TrajectoryOptimizer opt(OptimizerConfig{}, limits);
  opt.setProblem(p.head, p.tail, p.q, p.T, &field);
  opt.setWeights({10.0, 1e4, 1.0, 1e2, 1e4});
  Eigen::VectorXd x(3 * 2 + 3);
  for (int i = 0; i < 2; ++i) x.segment<3>(3 * i) = p.q.col(i);
  for (int i = 0; i < 3; ++i) x(6 + i) = TrajectoryOptimizer::durationToTau(p.T(i));
  Eigen::VectorXd g(x.size());
  opt.costInVariables(x, &g);
  // THEN it matches central differences
  for (int k = 0; k < x.size(); ++k) {
    const double h = 1e-6;
    Eigen::VectorXd xp = x, xm = x;
    xp(k) += h;
    xm(k) -= h;
    const double fd =
        (opt.costInVariables(xp, nullptr) - opt.costInVariables(xm, nullptr)) / (2 * h);
    EXPECT_LT(std::abs(g(k) - fd), 1e-5 * std::max(std::abs(fd), 1e-3 * g.cwiseAbs().maxCoeff()))
        << "component " << k;
  }
}

TEST(Minco, OptimizationReducesTheCostAndKeepsBoundaryConditions) {
  // GIVEN a path grazing an obstacle
  Problem p = makeProblem(4, 21u);
  SphereField field({3.0, 0.3, 1.0}, 0.35);
  TrajectoryOptimizer opt(OptimizerConfig{}, OptimizerLimits{});
  opt.setProblem(p.head, p.tail, p.q, p.T, &field);
  opt.setWeights({10.0, 1e4, 1.0, 1e3, 1e4});
  // WHEN optimised
  const OptimizerResult r = opt.optimize();
  // THEN the cost drops, stays finite, and the head and tail states are kept
  EXPECT_LT(r.final.total, r.initial.total);
  EXPECT_TRUE(std::isfinite(r.final.total));
  const Trajectory traj = opt.minco().toTrajectory(0.0);
  ASSERT_TRUE(traj.isValid());
  for (int d = 0; d < 3; ++d) {
    EXPECT_LT((*traj.evaluate(0.0, d) - p.head.col(d)).norm(), 1e-8);
    EXPECT_LT((*traj.evaluate(traj.endTime(), d) - p.tail.col(d)).norm(), 1e-6);
  }
}

}  // namespace
}  // namespace trustfly::planner
