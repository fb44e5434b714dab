// Hard safety check shared by the primitive tree (eq. 21 candidates must lie in X_safe) and the
// final check of what is published. A sample is safe when it lies inside the
// local map range and the distance field's domain, keeps ESDF clearance >= radius + margin, stays
// within the altitude bounds and, optionally, within the dynamic limits. Points where the field
// has no answer are unsafe: the planner never trusts space it cannot see.
#pragma once

#include <trustfly/common/distance_field.hpp>
#include <trustfly/common/trajectory.hpp>

#include <Eigen/Core>

#include <limits>

namespace trustfly::planner {

struct SafetyConfig {
  double vehicle_radius_m{0.2};
  // Added to the radius for the sampled check: between two samples 0.05 s apart at 2.5 m/s the
  // vehicle moves 0.125 m, so a 0.1 m margin keeps the continuous clearance above the radius.
  double safety_margin_m{0.1};
  double min_altitude_m{0.3};
  double max_altitude_m{2.7};
  double max_velocity_mps{2.5};
  double max_acceleration_mps2{6.0};
  double max_jerk_mps3{60.0};
  double local_map_half_extent_xy_m{6.0};  // box around the planning start (ESDF window 12.8 m)
  double check_dt_s{0.05};
  bool check_dynamics{true};
  // The ground plane (planner.ground_z_m): the ESDF holds the trees only, so minDistance() takes
  // the ground into account here (the hard check covers it with min_altitude_m).
  double ground_z_m{0.0};
};

enum class SafetyViolation { kNone, kOutsideMap, kClearance, kAltitude, kDynamics, kNonFinite };

const char* toString(SafetyViolation violation);

class SafetyChecker {
 public:
  explicit SafetyChecker(const SafetyConfig& config = SafetyConfig{});

  const SafetyConfig& config() const { return config_; }
  double requiredClearance() const { return config_.vehicle_radius_m + config_.safety_margin_m; }

  // Centre of the local map range (the planning start position), world frame.
  void setLocalMapCenter(const Eigen::Vector3d& center_W) { center_W_ = center_W; }

  // ESDF distance [m] at the planning start, set once per cycle. A start already inside the
  // margin (d_start < radius + margin) would otherwise fail every candidate at its second sample,
  // leaving the vehicle parked against a tree: later samples then need
  // min(radius + margin, d_start), i.e. a plan may not get closer than where it starts (escape
  // and tangential moves pass; approaching does not). That holds below the radius too: the
  // perception ESDF takes unknown space next to an obstacle as occupied, so a start can read
  // less than the radius with the real obstacle further away, and a vehicle parked there must
  // still be able to fly away. +inf (the default): the full radius + margin everywhere.
  void setStartDistance(double distance_m) { start_distance_m_ = distance_m; }
  // Altitude [m] of the planning start, set once per cycle: a start outside [min_altitude_m,
  // max_altitude_m] widens the band to it, so a vehicle that a brake left below the band can
  // climb back instead of every candidate failing at its start (it then sat on the ground).
  // NaN (the default): the band as configured.
  void setStartAltitude(double z_m) { start_z_m_ = z_m; }

  // Vertical braking room (set by the Planner from its brake): with it, a sample after the start
  // is only safe when the nominal brake from it would come to rest inside the altitude band. The
  // brake to rest (PrimitiveSolver, end velocity 0) from (v, a, j, snap 0) over T moves
  //   k_v v T + k_a a T^2 + k_j j T^3,   T = max(min_duration_s, 2 |v| / max_acceleration),
  // with k_* the displacements of the unit brake over T = 1 (the solve scales with T). Without it
  // a plan could descend at full rate to just above the floor, and a brake from there (the next
  // cycle's only option when the candidates fail) sank through it: seen in a kill test, where the
  // vehicle touched the ground. Off by default (unit tests of the checker alone).
  struct VerticalBrake {
    double min_duration_s{0.0};
    double k_velocity{0.0};
    double k_acceleration{0.0};
    double k_jerk{0.0};
  };
  void setVerticalBrake(const VerticalBrake& brake) {
    vertical_brake_ = brake;
    vertical_brake_on_ = true;
  }
  // Altitude [m] where the nominal brake from (p, v, a, j) comes to rest (p.z when off).
  double brakeRestAltitude(const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W,
                           const Eigen::Vector3d& a_W, const Eigen::Vector3d& j_W) const;
  double requiredClearanceAfterStart() const;

  // Smallest distance [m] to the ESDF obstacles and to the ground plane over the samples of a
  // piece (every check_dt_s and its end);
  // -inf when a sample has no field answer or is non-finite. Used to rank emergency brakes.
  double minDistance(const DistanceField& field, const PieceCoeffs& coeffs_W,
                     double duration_s) const;

  // One sample: position..jerk, world frame. Never throws. `is_start` marks the planning start
  // state, which is where the vehicle already is: it only needs clearance >= min(radius,
  // d_start) (the margin covers the gap between samples, and the start generally lies between two
  // samples of the previous plan). Every later sample needs requiredClearanceAfterStart().
  SafetyViolation checkSample(const DistanceField& field, const Eigen::Vector3d& p_W,
                              const Eigen::Vector3d& v_W, const Eigen::Vector3d& a_W,
                              const Eigen::Vector3d& j_W, bool is_start = false) const;

  // A polynomial piece sampled every check_dt_s / substeps (and at its end). `starts_at_start`:
  // the piece begins at the planning start state (see checkSample). The tree's candidates are
  // checked at check_dt_s; what is published at kPublishedSubsteps times finer, because the
  // dynamic limits have no margin for what happens between samples (a 0.3 s primitive peaked at
  // a jerk of 65 m/s^3 between two samples within 60).
  static constexpr int kPublishedSubsteps = 4;
  SafetyViolation checkPiece(const DistanceField& field, const PieceCoeffs& coeffs_W,
                             double duration_s, bool starts_at_start = false,
                             int substeps = 1) const;

  // Every piece of a trajectory, plus its validity (finite coefficients, 1..32 pieces). The
  // trajectory is taken to begin at the planning start state.
  SafetyViolation checkTrajectory(const DistanceField& field, const Trajectory& trajectory,
                                  int substeps = 1) const;

 private:
  SafetyConfig config_;
  double start_distance_m_{std::numeric_limits<double>::infinity()};
  double start_z_m_{std::numeric_limits<double>::quiet_NaN()};
  VerticalBrake vertical_brake_;
  bool vertical_brake_on_{false};
  Eigen::Vector3d center_W_{Eigen::Vector3d::Zero()};
};

// Position, velocity, acceleration and jerk of a piece at local time t (columns 0..3), computed
// with one basis matrix so callers can precompute it for fixed sample times.
using KinematicBasis = Eigen::Matrix<double, kNumPolynomialCoeffs, 4>;
KinematicBasis kinematicBasis(double t_s);

// Position (and velocity when v_W is non-null) of a piece at local time t by Horner's rule: the
// hot-path evaluation (no pow).
inline Eigen::Vector3d positionAt(const PieceCoeffs& c, double t_s,
                                  Eigen::Vector3d* v_W = nullptr) {
  Eigen::Vector3d p = c.col(kMaxPolynomialDegree);
  Eigen::Vector3d v = kMaxPolynomialDegree * c.col(kMaxPolynomialDegree);
  for (int k = kMaxPolynomialDegree - 1; k >= 1; --k) {
    p = p * t_s + c.col(k);
    v = v * t_s + static_cast<double>(k) * c.col(k);
  }
  p = p * t_s + c.col(0);
  if (v_W != nullptr) {
    *v_W = v;
  }
  return p;
}

}  // namespace trustfly::planner
