#include <trustfly/planner/safety_check.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace trustfly::planner {

const char* toString(SafetyViolation violation) {
  switch (violation) {
    case SafetyViolation::kNone:
      return "none";
    case SafetyViolation::kOutsideMap:
      return "outside local map";
    case SafetyViolation::kClearance:
      return "clearance";
    case SafetyViolation::kAltitude:
      return "altitude";
    case SafetyViolation::kDynamics:
      return "dynamic limits";
    case SafetyViolation::kNonFinite:
      return "non-finite";
  }
  return "unknown";
}

KinematicBasis kinematicBasis(double t_s) {
  KinematicBasis basis = KinematicBasis::Zero();
  double powers[kNumPolynomialCoeffs];
  powers[0] = 1.0;
  for (int k = 1; k < kNumPolynomialCoeffs; ++k) {
    powers[k] = powers[k - 1] * t_s;
  }
  for (int k = 0; k < kNumPolynomialCoeffs; ++k) {
    basis(k, 0) = powers[k];
    if (k >= 1) basis(k, 1) = k * powers[k - 1];
    if (k >= 2) basis(k, 2) = k * (k - 1) * powers[k - 2];
    if (k >= 3) basis(k, 3) = k * (k - 1) * (k - 2) * powers[k - 3];
  }
  return basis;
}

SafetyChecker::SafetyChecker(const SafetyConfig& config) : config_(config) {}

SafetyViolation SafetyChecker::checkSample(const DistanceField& field, const Eigen::Vector3d& p_W,
                                           const Eigen::Vector3d& v_W, const Eigen::Vector3d& a_W,
                                           const Eigen::Vector3d& j_W, bool is_start) const {
  if (!p_W.allFinite() || !v_W.allFinite() || !a_W.allFinite() || !j_W.allFinite()) {
    return SafetyViolation::kNonFinite;
  }
  // Cheapest tests first: altitude, map range, dynamics, then the field query.
  // A start outside the altitude band (a brake that dipped below it) may fly back into it but
  // not further out: the bounds widen to the start's altitude.
  const double floor_m = std::min(config_.min_altitude_m, start_z_m_);
  const double ceiling_m = std::max(config_.max_altitude_m, start_z_m_);
  if (p_W.z() < floor_m || p_W.z() > ceiling_m) {
    return SafetyViolation::kAltitude;
  }
  // Later samples must also leave room to brake vertically inside the band (the start is where
  // the vehicle already is; from it the plan itself must pull up).
  if (vertical_brake_on_ && !is_start) {
    const double rest_z = brakeRestAltitude(p_W, v_W, a_W, j_W);
    if (rest_z < floor_m || rest_z > ceiling_m) {
      return SafetyViolation::kAltitude;
    }
  }
  const double half = config_.local_map_half_extent_xy_m;
  if (std::abs(p_W.x() - center_W_.x()) > half || std::abs(p_W.y() - center_W_.y()) > half) {
    return SafetyViolation::kOutsideMap;
  }
  if (config_.check_dynamics) {
    if (v_W.squaredNorm() > config_.max_velocity_mps * config_.max_velocity_mps ||
        a_W.squaredNorm() > config_.max_acceleration_mps2 * config_.max_acceleration_mps2 ||
        j_W.squaredNorm() > config_.max_jerk_mps3 * config_.max_jerk_mps3) {
      return SafetyViolation::kDynamics;
    }
  }
  double distance_m = 0.0;
  if (!field.distance(p_W, &distance_m)) {
    return SafetyViolation::kOutsideMap;
  }
  // The start is where the vehicle already is: it passes at its own distance even below the
  // radius (a conservative field, e.g. unknown space near a trunk taken as occupied, can put it
  // there), so that moves away from the obstacle stay possible instead of hovering forever.
  const double required_m = is_start ? std::min(config_.vehicle_radius_m, start_distance_m_)
                                     : requiredClearanceAfterStart();
  if (!(distance_m >= required_m)) {  // also rejects NaN
    return SafetyViolation::kClearance;
  }
  return SafetyViolation::kNone;
}

double SafetyChecker::brakeRestAltitude(const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W,
                                        const Eigen::Vector3d& a_W,
                                        const Eigen::Vector3d& j_W) const {
  if (!vertical_brake_on_) {
    return p_W.z();
  }
  const double T = std::max(vertical_brake_.min_duration_s,
                            2.0 * v_W.norm() / config_.max_acceleration_mps2);
  return p_W.z() + T * (vertical_brake_.k_velocity * v_W.z() +
                        T * (vertical_brake_.k_acceleration * a_W.z() +
                             T * vertical_brake_.k_jerk * j_W.z()));
}

double SafetyChecker::requiredClearanceAfterStart() const {
  return std::min(requiredClearance(), start_distance_m_);
}

double SafetyChecker::minDistance(const DistanceField& field, const PieceCoeffs& coeffs_W,
                                  double duration_s) const {
  constexpr double kNone = -std::numeric_limits<double>::infinity();
  if (!std::isfinite(duration_s) || duration_s <= 0.0 || !coeffs_W.allFinite()) return kNone;
  const int steps = std::max(1, static_cast<int>(std::ceil(duration_s / config_.check_dt_s)));
  double lowest = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= steps; ++i) {
    const double t = duration_s * static_cast<double>(i) / static_cast<double>(steps);
    const Eigen::Vector3d p = coeffs_W * kinematicBasis(t).col(0);
    double d = 0.0;
    if (!p.allFinite() || !field.distance(p, &d) || !std::isfinite(d)) return kNone;
    lowest = std::min({lowest, d, p.z() - config_.ground_z_m});
  }
  return lowest;
}

SafetyViolation SafetyChecker::checkPiece(const DistanceField& field, const PieceCoeffs& coeffs_W,
                                          double duration_s, bool starts_at_start,
                                          int substeps) const {
  if (!std::isfinite(duration_s) || duration_s <= 0.0 || !coeffs_W.allFinite()) {
    return SafetyViolation::kNonFinite;
  }
  const int steps = std::max(1, static_cast<int>(std::ceil(duration_s / config_.check_dt_s))) *
                    std::max(1, substeps);
  for (int i = 0; i <= steps; ++i) {
    const double t = duration_s * static_cast<double>(i) / static_cast<double>(steps);
    const Eigen::Matrix<double, 3, 4> k = coeffs_W * kinematicBasis(t);
    const SafetyViolation v =
        checkSample(field, k.col(0), k.col(1), k.col(2), k.col(3), starts_at_start && i == 0);
    if (v != SafetyViolation::kNone) {
      return v;
    }
  }
  return SafetyViolation::kNone;
}

SafetyViolation SafetyChecker::checkTrajectory(const DistanceField& field,
                                               const Trajectory& trajectory, int substeps) const {
  if (!trajectory.isValid()) {
    return SafetyViolation::kNonFinite;
  }
  bool first = true;
  for (const PolynomialPiece& piece : trajectory.pieces()) {
    const SafetyViolation v =
        checkPiece(field, piece.coeffs_W, piece.duration_s, first, substeps);
    first = false;
    if (v != SafetyViolation::kNone) {
      return v;
    }
  }
  return SafetyViolation::kNone;
}

}  // namespace trustfly::planner
