// MINCO, s = 3 (minimum jerk): the map c = M(q, T) of paper eq. (26)-(27) from intermediate points
// q and durations T to the coefficients of a degree-5 spline with fixed head and tail states
// (position, velocity, acceleration). Wang, Zhou, Xu, Gao, "Geometrically Constrained Trajectory
// Optimization for Multicopters", IEEE T-RO 2022, Thm. 2: the optimality conditions are a banded
// linear system A(T) c = b(q) of size 6M with lower and upper bandwidth 6.
//
// Gradients (adjoint, T-RO 2022 Prop. 3): for a cost K(c, T) with partials dK/dc and dK/dT,
//   G = A^-T dK/dc,  dK/dq_i = G(row of q_i),  dK/dT_i = dK/dT_i - tr(G^T (dA/dT_i) c).
// The LU factorisation has no pivoting, for speed (as GCOPTER); the diagonal is non-zero for any
// positive durations with this row ordering.
#pragma once

#include <trustfly/common/trajectory.hpp>

#include <Eigen/Core>

#include <vector>

namespace trustfly::planner {

// Square banded matrix with lower bandwidth p and upper bandwidth q, LU without pivoting.
class BandedSystem {
 public:
  void create(int n, int p, int q);
  void reset();  // zero every stored entry
  double& operator()(int i, int j) { return data_[static_cast<size_t>((i - j + q_) * n_ + j)]; }
  double operator()(int i, int j) const {
    return data_[static_cast<size_t>((i - j + q_) * n_ + j)];
  }
  void factorizeLU();
  // In place: b <- A^-1 b (after factorizeLU()).
  void solve(Eigen::MatrixX3d* b) const;
  // In place: b <- A^-T b (after factorizeLU()).
  void solveAdjoint(Eigen::MatrixX3d* b) const;

 private:
  int n_{0};
  int p_{0};
  int q_{0};
  std::vector<double> data_;
};

class MincoS3 {
 public:
  static constexpr int kCoeffsPerPiece = 6;

  // head_pva / tail_pva: columns position, velocity, acceleration (world frame).
  void setConditions(const Eigen::Matrix3d& head_pva, const Eigen::Matrix3d& tail_pva, int pieces);
  // q: 3 x (M-1) intermediate points; durations: M positive durations [s].
  void generate(const Eigen::Matrix3Xd& q, const Eigen::VectorXd& durations);

  int pieces() const { return pieces_; }
  const Eigen::VectorXd& durations() const { return T_; }
  // 6M x 3 coefficients, ascending per piece: row 6 i + k is the t^k coefficient of piece i.
  const Eigen::MatrixX3d& coeffs() const { return c_; }

  // J_e of eq. (33) for s = 3: sum_i int_0^Ti ||jerk||^2 dt, and its partials.
  double energy() const;
  void addEnergyPartials(double weight, Eigen::MatrixX3d* partial_c,
                         Eigen::VectorXd* partial_T) const;

  // Adjoint propagation (see header comment). partial_c is consumed (overwritten).
  void propagateGradient(Eigen::MatrixX3d* partial_c, const Eigen::VectorXd& partial_T,
                         Eigen::Matrix3Xd* grad_q, Eigen::VectorXd* grad_T) const;

  // The spline as a trustfly::Trajectory (degree-5 pieces in PieceCoeffs).
  Trajectory toTrajectory(double start_time_s) const;

 private:
  int pieces_{0};
  Eigen::Matrix3d head_{Eigen::Matrix3d::Zero()};
  Eigen::Matrix3d tail_{Eigen::Matrix3d::Zero()};
  Eigen::VectorXd T_;
  BandedSystem A_;
  Eigen::MatrixX3d b_;
  Eigen::MatrixX3d c_;
  mutable Eigen::MatrixX3d adjoint_;
};

// d-th derivative (d <= 5) of a degree-5 piece (6 x 3 block, ascending) at local time t.
Eigen::Vector3d evaluateQuintic(const Eigen::Ref<const Eigen::Matrix<double, 6, 3>>& c, double t,
                                int d);

}  // namespace trustfly::planner
