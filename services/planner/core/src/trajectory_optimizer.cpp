#include <trustfly/planner/trajectory_optimizer.hpp>
#include <trustfly/planner/trust_weights.hpp>

#include <LBFGS.h>

#include <cmath>
#include <exception>
#include <limits>

namespace trustfly::planner {

TrustWeights trustAwareWeights(const TrustWeightConfig& config, double trust, bool trust_aware,
                               double base_safety_distance_m) {
  const double T = std::isfinite(trust) ? trust : 0.0;
  TrustWeights weights;
  weights.time = config.time_weight_base;
  weights.obstacle = config.obstacle_weight_base;
  weights.safety_distance_m = base_safety_distance_m;
  if (trust_aware) {
    // eq. (38); the logistic is written with exp of a non-positive argument to avoid overflow.
    auto logistic = [](double x) {
      return x >= 0.0 ? 1.0 / (1.0 + std::exp(-x)) : std::exp(x) / (1.0 + std::exp(x));
    };
    weights.time +=
        config.time_weight_gain * logistic(config.time_weight_slope * (T - config.trust_high));
    const double low_trust = logistic(-config.obstacle_weight_slope * (T - config.trust_low));
    weights.obstacle += config.obstacle_weight_gain * low_trust;
    weights.safety_distance_m += config.safety_distance_gain_m * low_trust;
  }
  return weights;
}

namespace {

// 6-vector of the d-th derivative of [1, t, ..., t^5] at t.
Eigen::Matrix<double, 6, 1> quinticBasis(double t, int d) {
  Eigen::Matrix<double, 6, 1> beta = Eigen::Matrix<double, 6, 1>::Zero();
  double power = 1.0;  // t^(k - d)
  for (int k = d; k < 6; ++k) {
    double factor = 1.0;
    for (int i = 0; i < d; ++i) {
      factor *= static_cast<double>(k - i);
    }
    beta(k) = factor * power;
    power *= t;
  }
  return beta;
}

}  // namespace

TrajectoryOptimizer::TrajectoryOptimizer(const OptimizerConfig& config,
                                         const OptimizerLimits& limits)
    : config_(config), limits_(limits), obstacle_threshold_m_(config.obstacle_threshold_m) {}

double TrajectoryOptimizer::tauToDuration(double tau) {
  return tau > 0.0 ? (0.5 * tau + 1.0) * tau + 1.0 : 1.0 / ((0.5 * tau - 1.0) * tau + 1.0);
}

double TrajectoryOptimizer::durationToTau(double duration_s) {
  return duration_s > 1.0 ? std::sqrt(2.0 * duration_s - 1.0) - 1.0
                          : 1.0 - std::sqrt(2.0 / duration_s - 1.0);
}

double TrajectoryOptimizer::durationDerivative(double tau) {
  if (tau > 0.0) {
    return tau + 1.0;
  }
  const double den = (0.5 * tau - 1.0) * tau + 1.0;
  return (1.0 - tau) / (den * den);
}

void TrajectoryOptimizer::setProblem(const Eigen::Matrix3d& head_pva,
                                     const Eigen::Matrix3d& tail_pva, const Eigen::Matrix3Xd& q,
                                     const Eigen::VectorXd& durations, const DistanceField* field) {
  pieces_ = static_cast<int>(durations.size());
  head_ = head_pva;
  tail_ = tail_pva;
  q0_ = q;
  T0_ = durations;
  field_ = field;
  minco_.setConditions(head_, tail_, pieces_);
  partial_c_.setZero(6 * pieces_, 3);
  partial_T_.setZero(pieces_);
  q_.setZero(3, pieces_ - 1);
  T_.setZero(pieces_);
  grad_q_.setZero(3, pieces_ - 1);
  grad_T_.setZero(pieces_);
}

void TrajectoryOptimizer::addSampledPenalties(Eigen::MatrixX3d* partial_c,
                                              Eigen::VectorXd* partial_T, CostTerms* terms) const {
  const int kappa = std::max(config_.samples_per_piece, 1);
  const double f = config_.feasibility_fraction;
  const double limit2[3] = {std::pow(f * limits_.max_velocity_mps, 2),
                            std::pow(f * limits_.max_acceleration_mps2, 2),
                            std::pow(f * limits_.max_jerk_mps3, 2)};
  const double z_low = limits_.min_altitude_m + config_.altitude_margin_m;
  const double z_high = limits_.max_altitude_m - config_.altitude_margin_m;
  const Eigen::MatrixX3d& c = minco_.coeffs();
  for (int i = 0; i < pieces_; ++i) {
    const double Ti = minco_.durations()(i);
    const double step = Ti / kappa;
    const auto ci = c.block<6, 3>(6 * i, 0);
    for (int j = 0; j <= kappa; ++j) {
      const double t = step * j;
      const double w = (j == 0 || j == kappa) ? 0.5 : 1.0;  // trapezoidal rule
      const double dt_dT = static_cast<double>(j) / kappa;  // eq. (31)
      ++terms->samples;
      Eigen::Matrix<double, 6, 1> beta[5];
      Eigen::Vector3d deriv[5];
      for (int d = 0; d < 5; ++d) {
        beta[d] = quinticBasis(t, d);
        deriv[d] = ci.transpose() * beta[d];
      }
      // Safety, eqs. (29)-(32). Points outside the field's domain have no penalty here; the
      // hard check after optimisation rejects them.
      double distance_m = 0.0;
      Eigen::Vector3d gradient_W = Eigen::Vector3d::Zero();
      if (weights_.obstacle != 0.0 && field_ != nullptr &&
          field_->distanceAndGradient(deriv[0], &distance_m, &gradient_W)) {
        const double violation = obstacle_threshold_m_ - distance_m;
        if (violation > 0.0) {
          const double v2 = violation * violation;
          terms->obstacle += step * w * v2 * violation;
          ++terms->obstacle_active_samples;
          const Eigen::Vector3d dJ_dp = -weights_.obstacle * step * w * 3.0 * v2 * gradient_W;
          partial_c->block<6, 3>(6 * i, 0) += beta[0] * dJ_dp.transpose();
          (*partial_T)(i) +=
              weights_.obstacle * w * v2 * violation / kappa + dJ_dp.dot(deriv[1]) * dt_dT;
        }
      }
      // The ground as an obstacle of J_o: distance z - ground_z, gradient +z.
      if (weights_.obstacle != 0.0) {
        const double violation = config_.ground_threshold_m - (deriv[0].z() - config_.ground_z_m);
        if (violation > 0.0) {
          const double v2 = violation * violation;
          terms->obstacle += step * w * v2 * violation;
          Eigen::Vector3d dJ_dp = Eigen::Vector3d::Zero();
          dJ_dp.z() = -weights_.obstacle * step * w * 3.0 * v2;
          partial_c->block<6, 3>(6 * i, 0) += beta[0] * dJ_dp.transpose();
          (*partial_T)(i) +=
              weights_.obstacle * w * v2 * violation / kappa + dJ_dp.dot(deriv[1]) * dt_dT;
        }
      }
      // Dynamic feasibility, eqs. (34)-(36), for n = 1, 2, 3 (v, a, j).
      if (weights_.feasibility != 0.0) {
        for (int n = 1; n <= 3; ++n) {
          const double G = deriv[n].squaredNorm() - limit2[n - 1];
          if (G > 0.0) {
            const double G2 = G * G;
            terms->feasibility += step * w * G2 * G;
            const Eigen::Vector3d dJ_dx =
                weights_.feasibility * step * w * 3.0 * G2 * 2.0 * deriv[n];
            partial_c->block<6, 3>(6 * i, 0) += beta[n] * dJ_dx.transpose();
            (*partial_T)(i) +=
                weights_.feasibility * w * G2 * G / kappa + dJ_dx.dot(deriv[n + 1]) * dt_dT;
          }
        }
      }
      // Altitude band (our addition, same cubic form as J_o).
      if (weights_.altitude != 0.0) {
        const double z = deriv[0].z();
        const double below = z_low - z;
        const double above = z - z_high;
        const double violation = std::max(below, above);
        if (violation > 0.0) {
          const double v2 = violation * violation;
          terms->altitude += step * w * v2 * violation;
          const double sign = below > above ? -1.0 : 1.0;  // d violation / dz
          Eigen::Vector3d dJ_dp = Eigen::Vector3d::Zero();
          dJ_dp.z() = weights_.altitude * step * w * 3.0 * v2 * sign;
          partial_c->block<6, 3>(6 * i, 0) += beta[0] * dJ_dp.transpose();
          (*partial_T)(i) +=
              weights_.altitude * w * v2 * violation / kappa + dJ_dp.dot(deriv[1]) * dt_dT;
        }
      }
    }
  }
}

double TrajectoryOptimizer::cost(const Eigen::Matrix3Xd& q, const Eigen::VectorXd& durations,
                                 Eigen::Matrix3Xd* grad_q, Eigen::VectorXd* grad_T,
                                 CostTerms* terms) {
  CostTerms local;
  minco_.generate(q, durations);
  partial_c_.setZero();
  partial_T_.setZero();
  local.time = durations.sum();         // J_t
  partial_T_.array() += weights_.time;  // dJ_t/dT = 1
  local.energy = minco_.energy();       // J_e, eq. (33)
  minco_.addEnergyPartials(weights_.energy, &partial_c_, &partial_T_);
  addSampledPenalties(&partial_c_, &partial_T_, &local);
  local.total = weights_.time * local.time + weights_.obstacle * local.obstacle +
                weights_.energy * local.energy + weights_.feasibility * local.feasibility +
                weights_.altitude * local.altitude;
  if (grad_q != nullptr && grad_T != nullptr) {
    minco_.propagateGradient(&partial_c_, partial_T_, grad_q, grad_T);
  }
  if (terms != nullptr) {
    *terms = local;
  }
  last_terms_ = local;
  return local.total;
}

double TrajectoryOptimizer::costInVariables(const Eigen::VectorXd& x, Eigen::VectorXd* grad) {
  const int nq = 3 * (pieces_ - 1);
  for (int i = 0; i < pieces_ - 1; ++i) {
    q_.col(i) = x.segment<3>(3 * i);
  }
  for (int i = 0; i < pieces_; ++i) {
    T_(i) = tauToDuration(x(nq + i));
  }
  const double value = cost(q_, T_, &grad_q_, &grad_T_, nullptr);
  ++evaluations_;
  if (grad != nullptr) {
    for (int i = 0; i < pieces_ - 1; ++i) {
      grad->segment<3>(3 * i) = grad_q_.col(i);
    }
    for (int i = 0; i < pieces_; ++i) {
      (*grad)(nq + i) = grad_T_(i) * durationDerivative(x(nq + i));
    }
  }
  if (!std::isfinite(value) || (grad != nullptr && !grad->allFinite())) {
    // LBFGS++'s line search backs off from NaN; a huge value with a zero gradient does too.
    if (grad != nullptr) {
      grad->setZero();
    }
    return std::numeric_limits<double>::max();
  }
  if (value < best_cost_) {
    best_cost_ = value;
    best_x_ = x;
  }
  return value;
}

OptimizerResult TrajectoryOptimizer::optimize() {
  OptimizerResult result;
  const int nq = 3 * (pieces_ - 1);
  Eigen::VectorXd x(nq + pieces_);
  for (int i = 0; i < pieces_ - 1; ++i) {
    x.segment<3>(3 * i) = q0_.col(i);
  }
  for (int i = 0; i < pieces_; ++i) {
    x(nq + i) = durationToTau(T0_(i));
  }
  evaluations_ = 0;
  best_cost_ = std::numeric_limits<double>::infinity();
  best_x_ = x;
  costInVariables(x, nullptr);
  result.initial = last_terms_;

  LBFGSpp::LBFGSParam<double> param;
  param.m = std::max(config_.memory, 1);
  param.epsilon = 0.0;
  param.epsilon_rel = config_.gradient_tolerance;
  param.past = 3;
  param.delta = 1e-5;
  param.max_iterations = std::max(config_.max_iterations, 1);
  param.max_linesearch = 40;
  param.linesearch = LBFGSpp::LBFGS_LINESEARCH_BACKTRACKING_WOLFE;
  auto objective = [this](const Eigen::VectorXd& xv, Eigen::VectorXd& grad) {
    return costInVariables(xv, &grad);
  };
  double fx = 0.0;
  try {
    LBFGSpp::LBFGSSolver<double> solver(param);
    result.iterations = solver.minimize(objective, x, fx);
    result.converged = true;
  } catch (const std::exception&) {
    // Line-search failure near a kink of the penalties: the best point seen is still valid.
    result.converged = false;
  }
  costInVariables(best_x_, nullptr);  // leaves the best spline in minco_
  result.final = last_terms_;
  result.evaluations = evaluations_;
  return result;
}

}  // namespace trustfly::planner
