// Motion primitives guided by the operator's intent (paper sec. 5.1.1, eqs. 20-21).
// A primitive is one degree-8 polynomial per axis, fixed by nine conditions per axis:
// position, velocity, acceleration, jerk and snap at t = 0 equal the start state (five), and at
// t = T the velocity equals the unicycle velocity (eq. 20) rotated into the world frame while
// acceleration, jerk and snap vanish (four). The end position is free.
#pragma once

#include <trustfly/common/trajectory.hpp>

#include <Eigen/Core>

namespace trustfly::planner {

// Operator input u_h = (v_x, omega, v_z) in the level frame C (world-z aligned, attached to the
// vehicle, x along the current heading).
struct UnicycleCommand {
  double forward_velocity_mps{0.0};
  double yaw_rate_radps{0.0};
  double vertical_velocity_mps{0.0};
};

// eq. (20)-(21): the unicycle velocity at time T, [v_x cos(wT), v_x sin(wT), v_z] in the level
// frame at the start of the primitive, rotated into the world frame by the start heading.
Eigen::Vector3d unicycleEndVelocity(const UnicycleCommand& command, double start_yaw_rad,
                                    double duration_s);

// Heading at the end of a primitive: the unicycle integrates the yaw rate (eq. 20, 4th row).
inline double unicycleEndYaw(const UnicycleCommand& command, double start_yaw_rad,
                             double duration_s) {
  return start_yaw_rad + command.yaw_rate_radps * duration_s;
}

// Solves eq. (21) for one duration. The 4x4 system of the end conditions depends only on T, so
// its inverse is computed once here and every primitive of that duration costs a few products.
class PrimitiveSolver {
 public:
  explicit PrimitiveSolver(double duration_s = 1.0);

  double duration() const { return duration_s_; }

  // Coefficients (ascending, world frame) of the primitive from `start` (position..snap) to the
  // end velocity `end_velocity_W` with zero acceleration, jerk and snap at T.
  PieceCoeffs solve(const FlatOutput& start, const Eigen::Vector3d& end_velocity_W) const;

 private:
  double duration_s_;
  Eigen::Matrix4d inverse_;  // maps residual end conditions (d = 1..4) to c5..c8
};

// Convenience: the primitive gamma_u for command u from `start` with heading `start_yaw_rad`.
PieceCoeffs makePrimitive(const FlatOutput& start, double start_yaw_rad,
                          const UnicycleCommand& command, double duration_s);

}  // namespace trustfly::planner
