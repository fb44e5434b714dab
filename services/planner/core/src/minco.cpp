#include <trustfly/planner/minco.hpp>

#include <algorithm>
#include <cmath>

namespace trustfly::planner {

void BandedSystem::create(int n, int p, int q) {
  n_ = n;
  p_ = p;
  q_ = q;
  data_.assign(static_cast<size_t>(n * (p + q + 1)), 0.0);
}

void BandedSystem::reset() { std::fill(data_.begin(), data_.end(), 0.0); }

void BandedSystem::factorizeLU() {
  for (int k = 0; k <= n_ - 2; ++k) {
    const int i_max = std::min(k + p_, n_ - 1);
    const double pivot = (*this)(k, k);
    for (int i = k + 1; i <= i_max; ++i) {
      if ((*this)(i, k) != 0.0) {
        (*this)(i, k) /= pivot;
      }
    }
    const int j_max = std::min(k + q_, n_ - 1);
    for (int j = k + 1; j <= j_max; ++j) {
      const double u = (*this)(k, j);
      if (u != 0.0) {
        for (int i = k + 1; i <= i_max; ++i) {
          if ((*this)(i, k) != 0.0) {
            (*this)(i, j) -= (*this)(i, k) * u;
          }
        }
      }
    }
  }
}

void BandedSystem::solve(Eigen::MatrixX3d* b) const {
  Eigen::MatrixX3d& x = *b;
  for (int j = 0; j <= n_ - 1; ++j) {
    const int i_max = std::min(j + p_, n_ - 1);
    for (int i = j + 1; i <= i_max; ++i) {
      if ((*this)(i, j) != 0.0) {
        x.row(i) -= (*this)(i, j) * x.row(j);
      }
    }
  }
  for (int j = n_ - 1; j >= 0; --j) {
    x.row(j) /= (*this)(j, j);
    const int i_min = std::max(0, j - q_);
    for (int i = i_min; i <= j - 1; ++i) {
      if ((*this)(i, j) != 0.0) {
        x.row(i) -= (*this)(i, j) * x.row(j);
      }
    }
  }
}

void BandedSystem::solveAdjoint(Eigen::MatrixX3d* b) const {
  Eigen::MatrixX3d& x = *b;
  for (int j = 0; j <= n_ - 1; ++j) {
    x.row(j) /= (*this)(j, j);
    const int i_max = std::min(j + q_, n_ - 1);
    for (int i = j + 1; i <= i_max; ++i) {
      if ((*this)(j, i) != 0.0) {
        x.row(i) -= (*this)(j, i) * x.row(j);
      }
    }
  }
  for (int j = n_ - 1; j >= 0; --j) {
    const int i_min = std::max(0, j - p_);
    for (int i = i_min; i <= j - 1; ++i) {
      if ((*this)(j, i) != 0.0) {
        x.row(i) -= (*this)(j, i) * x.row(j);
      }
    }
  }
}

Eigen::Vector3d evaluateQuintic(const Eigen::Ref<const Eigen::Matrix<double, 6, 3>>& c, double t,
                                int d) {
  Eigen::Vector3d value = Eigen::Vector3d::Zero();
  double power = 1.0;
  for (int k = d; k < 6; ++k) {
    double factor = 1.0;
    for (int i = 0; i < d; ++i) {
      factor *= static_cast<double>(k - i);
    }
    value += factor * power * c.row(k).transpose();
    power *= t;
  }
  return value;
}

void MincoS3::setConditions(const Eigen::Matrix3d& head_pva, const Eigen::Matrix3d& tail_pva,
                            int pieces) {
  pieces_ = pieces;
  head_ = head_pva;
  tail_ = tail_pva;
  const int n = kCoeffsPerPiece * pieces;
  A_.create(n, 6, 6);
  b_.setZero(n, 3);
  c_.setZero(n, 3);
  adjoint_.setZero(n, 3);
  T_.setOnes(pieces);
}

void MincoS3::generate(const Eigen::Matrix3Xd& q, const Eigen::VectorXd& durations) {
  const int M = pieces_;
  T_ = durations;
  A_.reset();
  b_.setZero();
  // Head: p, v, a of piece 0 at t = 0.
  A_(0, 0) = 1.0;
  A_(1, 1) = 1.0;
  A_(2, 2) = 2.0;
  b_.row(0) = head_.col(0).transpose();
  b_.row(1) = head_.col(1).transpose();
  b_.row(2) = head_.col(2).transpose();
  for (int i = 0; i < M - 1; ++i) {
    const double t1 = T_(i);
    const double t2 = t1 * t1;
    const double t3 = t2 * t1;
    const double t4 = t2 * t2;
    const double t5 = t4 * t1;
    const int r = 6 * i;
    // Jerk and snap continuity first so the diagonal holds c3, c4 (banded, no pivoting).
    A_(r + 3, r + 3) = 6.0;
    A_(r + 3, r + 4) = 24.0 * t1;
    A_(r + 3, r + 5) = 60.0 * t2;
    A_(r + 3, r + 9) = -6.0;
    A_(r + 4, r + 4) = 24.0;
    A_(r + 4, r + 5) = 120.0 * t1;
    A_(r + 4, r + 10) = -24.0;
    // Position of piece i at T_i equals q_i.
    A_(r + 5, r + 0) = 1.0;
    A_(r + 5, r + 1) = t1;
    A_(r + 5, r + 2) = t2;
    A_(r + 5, r + 3) = t3;
    A_(r + 5, r + 4) = t4;
    A_(r + 5, r + 5) = t5;
    b_.row(r + 5) = q.col(i).transpose();
    // Position, velocity and acceleration continuity.
    A_(r + 6, r + 0) = 1.0;
    A_(r + 6, r + 1) = t1;
    A_(r + 6, r + 2) = t2;
    A_(r + 6, r + 3) = t3;
    A_(r + 6, r + 4) = t4;
    A_(r + 6, r + 5) = t5;
    A_(r + 6, r + 6) = -1.0;
    A_(r + 7, r + 1) = 1.0;
    A_(r + 7, r + 2) = 2.0 * t1;
    A_(r + 7, r + 3) = 3.0 * t2;
    A_(r + 7, r + 4) = 4.0 * t3;
    A_(r + 7, r + 5) = 5.0 * t4;
    A_(r + 7, r + 7) = -1.0;
    A_(r + 8, r + 2) = 2.0;
    A_(r + 8, r + 3) = 6.0 * t1;
    A_(r + 8, r + 4) = 12.0 * t2;
    A_(r + 8, r + 5) = 20.0 * t3;
    A_(r + 8, r + 8) = -2.0;
  }
  // Tail: p, v, a of piece M-1 at T_{M-1}.
  {
    const double t1 = T_(M - 1);
    const double t2 = t1 * t1;
    const double t3 = t2 * t1;
    const double t4 = t2 * t2;
    const double t5 = t4 * t1;
    const int r = 6 * M - 3;
    const int c = 6 * (M - 1);
    A_(r, c + 0) = 1.0;
    A_(r, c + 1) = t1;
    A_(r, c + 2) = t2;
    A_(r, c + 3) = t3;
    A_(r, c + 4) = t4;
    A_(r, c + 5) = t5;
    A_(r + 1, c + 1) = 1.0;
    A_(r + 1, c + 2) = 2.0 * t1;
    A_(r + 1, c + 3) = 3.0 * t2;
    A_(r + 1, c + 4) = 4.0 * t3;
    A_(r + 1, c + 5) = 5.0 * t4;
    A_(r + 2, c + 2) = 2.0;
    A_(r + 2, c + 3) = 6.0 * t1;
    A_(r + 2, c + 4) = 12.0 * t2;
    A_(r + 2, c + 5) = 20.0 * t3;
    b_.row(r) = tail_.col(0).transpose();
    b_.row(r + 1) = tail_.col(1).transpose();
    b_.row(r + 2) = tail_.col(2).transpose();
  }
  A_.factorizeLU();
  c_ = b_;
  A_.solve(&c_);
}

double MincoS3::energy() const {
  double energy = 0.0;
  for (int i = 0; i < pieces_; ++i) {
    const double t1 = T_(i);
    const double t2 = t1 * t1;
    const double t3 = t2 * t1;
    const double t4 = t2 * t2;
    const double t5 = t4 * t1;
    const auto c3 = c_.row(6 * i + 3);
    const auto c4 = c_.row(6 * i + 4);
    const auto c5 = c_.row(6 * i + 5);
    // int_0^T ||6 c3 + 24 c4 t + 60 c5 t^2||^2 dt
    energy += 36.0 * c3.squaredNorm() * t1 + 144.0 * c3.dot(c4) * t2 +
              192.0 * c4.squaredNorm() * t3 + 240.0 * c3.dot(c5) * t3 + 720.0 * c4.dot(c5) * t4 +
              720.0 * c5.squaredNorm() * t5;
  }
  return energy;
}

void MincoS3::addEnergyPartials(double weight, Eigen::MatrixX3d* partial_c,
                                Eigen::VectorXd* partial_T) const {
  for (int i = 0; i < pieces_; ++i) {
    const double t1 = T_(i);
    const double t2 = t1 * t1;
    const double t3 = t2 * t1;
    const double t4 = t2 * t2;
    const double t5 = t4 * t1;
    const Eigen::RowVector3d c3 = c_.row(6 * i + 3);
    const Eigen::RowVector3d c4 = c_.row(6 * i + 4);
    const Eigen::RowVector3d c5 = c_.row(6 * i + 5);
    partial_c->row(6 * i + 3) += weight * (72.0 * c3 * t1 + 144.0 * c4 * t2 + 240.0 * c5 * t3);
    partial_c->row(6 * i + 4) += weight * (144.0 * c3 * t2 + 384.0 * c4 * t3 + 720.0 * c5 * t4);
    partial_c->row(6 * i + 5) += weight * (240.0 * c3 * t3 + 720.0 * c4 * t4 + 1440.0 * c5 * t5);
    // d/dT int_0^T f = f(T) = ||jerk(T)||^2 (eq. 33).
    const Eigen::RowVector3d jerk = 6.0 * c3 + 24.0 * c4 * t1 + 60.0 * c5 * t2;
    (*partial_T)(i) += weight * jerk.squaredNorm();
  }
}

void MincoS3::propagateGradient(Eigen::MatrixX3d* partial_c, const Eigen::VectorXd& partial_T,
                                Eigen::Matrix3Xd* grad_q, Eigen::VectorXd* grad_T) const {
  const int M = pieces_;
  A_.solveAdjoint(partial_c);
  const Eigen::MatrixX3d& G = *partial_c;
  grad_q->resize(3, M - 1);
  *grad_T = partial_T;
  for (int i = 0; i < M - 1; ++i) {
    grad_q->col(i) = G.row(6 * i + 5).transpose();
    // Rows of A that hold piece i at T_i: their T-derivative times c is the next derivative.
    const auto ci = c_.block<6, 3>(6 * i, 0);
    const Eigen::Vector3d d1 = evaluateQuintic(ci, T_(i), 1);
    const Eigen::Vector3d d2 = evaluateQuintic(ci, T_(i), 2);
    const Eigen::Vector3d d3 = evaluateQuintic(ci, T_(i), 3);
    const Eigen::Vector3d d4 = evaluateQuintic(ci, T_(i), 4);
    const Eigen::Vector3d d5 = evaluateQuintic(ci, T_(i), 5);
    const int r = 6 * i;
    (*grad_T)(i) -= G.row(r + 3).dot(d4) + G.row(r + 4).dot(d5) + G.row(r + 5).dot(d1) +
                    G.row(r + 6).dot(d1) + G.row(r + 7).dot(d2) + G.row(r + 8).dot(d3);
  }
  const auto cl = c_.block<6, 3>(6 * (M - 1), 0);
  const int r = 6 * M - 3;
  (*grad_T)(M - 1) -= G.row(r).dot(evaluateQuintic(cl, T_(M - 1), 1)) +
                      G.row(r + 1).dot(evaluateQuintic(cl, T_(M - 1), 2)) +
                      G.row(r + 2).dot(evaluateQuintic(cl, T_(M - 1), 3));
}

Trajectory MincoS3::toTrajectory(double start_time_s) const {
  std::vector<PolynomialPiece> pieces(static_cast<size_t>(pieces_));
  for (int i = 0; i < pieces_; ++i) {
    PolynomialPiece& piece = pieces[static_cast<size_t>(i)];
    piece.duration_s = T_(i);
    piece.coeffs_W.setZero();
    piece.coeffs_W.leftCols<6>() = c_.block<6, 3>(6 * i, 0).transpose();
  }
  return Trajectory(start_time_s, std::move(pieces));
}

}  // namespace trustfly::planner
