// Piecewise-polynomial trajectory shared by the planner (which produces it) and the simulator
// (which tracks it). Each piece holds, per axis, the coefficients of a polynomial of degree at
// most kMaxPolynomialDegree in the piece's local time tau in [0, duration_s], ascending:
//   p(tau) = c0 + c1 tau + c2 tau^2 + ... + c8 tau^8.
// Degree 8 covers the planner's motion primitives (paper eq. 20-21); MINCO pieces (s = 3) are
// degree 5 with the upper coefficients zero.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace trustfly {

constexpr int kMaxPolynomialDegree = 8;
constexpr int kNumPolynomialCoeffs = kMaxPolynomialDegree + 1;
constexpr int kMaxTrajectoryPieces = 32;  // capacity of the Trajectory message

using PieceCoeffs = Eigen::Matrix<double, 3, kNumPolynomialCoeffs>;  // row = axis, col = power

struct PolynomialPiece {
  double duration_s{0.0};
  PieceCoeffs coeffs_W{PieceCoeffs::Zero()};  // world frame, metres
};

// Position and its first four derivatives at one instant, world frame.
struct FlatOutput {
  Eigen::Vector3d position_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3d velocity_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3d acceleration_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3d jerk_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3d snap_W{Eigen::Vector3d::Zero()};
};

// Value of the d-th derivative (0 <= d <= kMaxPolynomialDegree) of the piece at local time tau.
Eigen::Vector3d evaluatePiece(const PieceCoeffs& coeffs_W, double tau_s, int derivative);

class Trajectory {
 public:
  Trajectory() = default;
  Trajectory(double start_time_s, std::vector<PolynomialPiece> pieces);

  double startTime() const { return start_time_s_; }
  double endTime() const { return start_time_s_ + total_duration_s_; }
  double totalDuration() const { return total_duration_s_; }
  const std::vector<PolynomialPiece>& pieces() const { return pieces_; }
  bool empty() const { return pieces_.empty(); }

  // True when t_s lies in [startTime(), endTime()].
  bool covers(double t_s) const;

  // Derivative d of the position at absolute time t_s; nullopt outside the covered interval.
  std::optional<Eigen::Vector3d> evaluate(double t_s, int derivative) const;
  // Position..snap at absolute time t_s; nullopt outside the covered interval.
  std::optional<FlatOutput> flatOutput(double t_s) const;
  // As flatOutput(), but clamps t_s into the covered interval (empty trajectory -> nullopt).
  std::optional<FlatOutput> flatOutputClamped(double t_s) const;

  // Validity for hand-over and for the wire: 1..kMaxTrajectoryPieces pieces, every duration
  // finite and > 0, every coefficient and the start time finite. On failure, *why names it.
  bool isValid(const char** why = nullptr) const;

 private:
  // Index of the piece holding absolute time t_s and the local time inside it.
  void locate(double t_s, int* piece, double* tau_s) const;

  double start_time_s_{0.0};
  double total_duration_s_{0.0};
  std::vector<PolynomialPiece> pieces_;
};

}  // namespace trustfly
