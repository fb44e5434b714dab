#include <trustfly/planner/primitive.hpp>

#include <Eigen/LU>

#include <cmath>

namespace trustfly::planner {
namespace {

// d-th derivative of t^k at t, i.e. k!/(k-d)! t^(k-d) (0 when d > k).
double monomialDerivative(int k, int d, double t) {
  if (d > k) {
    return 0.0;
  }
  double factor = 1.0;
  for (int i = 0; i < d; ++i) {
    factor *= static_cast<double>(k - i);
  }
  return factor * std::pow(t, k - d);
}

}  // namespace

Eigen::Vector3d unicycleEndVelocity(const UnicycleCommand& command, double start_yaw_rad,
                                    double duration_s) {
  const double heading = command.yaw_rate_radps * duration_s;  // in the level frame
  const double vx_C = command.forward_velocity_mps * std::cos(heading);
  const double vy_C = command.forward_velocity_mps * std::sin(heading);
  const double c = std::cos(start_yaw_rad);
  const double s = std::sin(start_yaw_rad);
  return {c * vx_C - s * vy_C, s * vx_C + c * vy_C, command.vertical_velocity_mps};
}

PrimitiveSolver::PrimitiveSolver(double duration_s) : duration_s_(duration_s) {
  Eigen::Matrix4d end_conditions;
  for (int d = 1; d <= 4; ++d) {
    for (int k = 5; k <= 8; ++k) {
      end_conditions(d - 1, k - 5) = monomialDerivative(k, d, duration_s);
    }
  }
  // Full pivoting: computed once per duration, so robustness beats speed here.
  inverse_ = end_conditions.fullPivLu().inverse();
}

PieceCoeffs PrimitiveSolver::solve(const FlatOutput& start,
                                   const Eigen::Vector3d& end_velocity_W) const {
  PieceCoeffs c = PieceCoeffs::Zero();
  c.col(0) = start.position_W;
  c.col(1) = start.velocity_W;
  c.col(2) = 0.5 * start.acceleration_W;
  c.col(3) = start.jerk_W / 6.0;
  c.col(4) = start.snap_W / 24.0;
  const double T = duration_s_;
  // Residual of each end condition after the part fixed by the start state (eq. 21).
  Eigen::Matrix<double, 3, 4> residual;
  for (int d = 1; d <= 4; ++d) {
    Eigen::Vector3d fixed = Eigen::Vector3d::Zero();
    for (int k = d; k <= 4; ++k) {
      fixed += monomialDerivative(k, d, T) * c.col(k);
    }
    const Eigen::Vector3d target = d == 1 ? end_velocity_W : Eigen::Vector3d::Zero();
    residual.col(d - 1) = target - fixed;
  }
  c.block<3, 4>(0, 5) = residual * inverse_.transpose();
  return c;
}

PieceCoeffs makePrimitive(const FlatOutput& start, double start_yaw_rad,
                          const UnicycleCommand& command, double duration_s) {
  const PrimitiveSolver solver(duration_s);
  return solver.solve(start, unicycleEndVelocity(command, start_yaw_rad, duration_s));
}

}  // namespace trustfly::planner
