#include "trustfly/common/trajectory.hpp"

#include <cmath>
#include <utility>

namespace trustfly {

Eigen::Vector3d evaluatePiece(const PieceCoeffs& coeffs_W, double tau_s, int derivative) {
  Eigen::Vector3d value = Eigen::Vector3d::Zero();
  if (derivative < 0 || derivative > kMaxPolynomialDegree) {
    return value;
  }
  // Horner's scheme on the differentiated coefficients c_i * i!/(i-d)!.
  for (int i = kMaxPolynomialDegree; i >= derivative; --i) {
    double falling = 1.0;
    for (int k = 0; k < derivative; ++k) {
      falling *= static_cast<double>(i - k);
    }
    value = value * tau_s + falling * coeffs_W.col(i);
  }
  return value;
}

Trajectory::Trajectory(double start_time_s, std::vector<PolynomialPiece> pieces)
    : start_time_s_(start_time_s), pieces_(std::move(pieces)) {
  for (const auto& piece : pieces_) {
    total_duration_s_ += piece.duration_s;
  }
}

bool Trajectory::covers(double t_s) const {
  return !pieces_.empty() && t_s >= start_time_s_ && t_s <= endTime();
}

void Trajectory::locate(double t_s, int* piece, double* tau_s) const {
  double tau = t_s - start_time_s_;
  const int last = static_cast<int>(pieces_.size()) - 1;
  int i = 0;
  while (i < last && tau > pieces_[static_cast<size_t>(i)].duration_s) {
    tau -= pieces_[static_cast<size_t>(i)].duration_s;
    ++i;
  }
  *piece = i;
  *tau_s = tau;
}

std::optional<Eigen::Vector3d> Trajectory::evaluate(double t_s, int derivative) const {
  if (!covers(t_s)) {
    return std::nullopt;
  }
  int piece = 0;
  double tau = 0.0;
  locate(t_s, &piece, &tau);
  return evaluatePiece(pieces_[static_cast<size_t>(piece)].coeffs_W, tau, derivative);
}

std::optional<FlatOutput> Trajectory::flatOutput(double t_s) const {
  if (!covers(t_s)) {
    return std::nullopt;
  }
  return flatOutputClamped(t_s);
}

std::optional<FlatOutput> Trajectory::flatOutputClamped(double t_s) const {
  if (pieces_.empty()) {
    return std::nullopt;
  }
  const double t = std::min(std::max(t_s, start_time_s_), endTime());
  int piece = 0;
  double tau = 0.0;
  locate(t, &piece, &tau);
  const PieceCoeffs& c = pieces_[static_cast<size_t>(piece)].coeffs_W;
  FlatOutput out;
  out.position_W = evaluatePiece(c, tau, 0);
  out.velocity_W = evaluatePiece(c, tau, 1);
  out.acceleration_W = evaluatePiece(c, tau, 2);
  out.jerk_W = evaluatePiece(c, tau, 3);
  out.snap_W = evaluatePiece(c, tau, 4);
  return out;
}

bool Trajectory::isValid(const char** why) const {
  auto fail = [why](const char* reason) {
    if (why != nullptr) {
      *why = reason;
    }
    return false;
  };
  if (pieces_.empty()) {
    return fail("trajectory has no pieces");
  }
  if (pieces_.size() > static_cast<size_t>(kMaxTrajectoryPieces)) {
    return fail("trajectory has more pieces than kMaxTrajectoryPieces");
  }
  if (!std::isfinite(start_time_s_)) {
    return fail("trajectory start time is not finite");
  }
  for (const auto& piece : pieces_) {
    if (!std::isfinite(piece.duration_s) || piece.duration_s <= 0.0) {
      return fail("trajectory piece duration is not finite and positive");
    }
    if (!piece.coeffs_W.allFinite()) {
      return fail("trajectory coefficient is not finite");
    }
  }
  return true;
}

}  // namespace trustfly
