// MINCO trajectory optimisation (paper sec. 5.2, eqs. 26-36): minimise
//   lambda_t J_t + lambda_o J_o + lambda_e J_e + lambda_d J_d (+ lambda_z J_z)
// over the intermediate points q and the durations T of an s = 3 MINCO spline, with the sampled
// penalties of eqs. (29)-(36) (trapezoidal weights), analytic gradients through the MINCO
// adjoint, and L-BFGS (LBFGS++, Debian liblbfgspp-dev). J_z (altitude band, cubic like J_o) is
// our addition: the paper's field includes the ground, ours also bounds the altitude to
// [0.3, 2.7] m, and the optimiser should not fight the hard check.
// Durations stay positive through GCOPTER's C^2 map T = tau > 0 ? (tau/2 + 1) tau + 1
// : 1 / ((tau/2 - 1) tau + 1).
#pragma once

#include <trustfly/common/distance_field.hpp>
#include <trustfly/common/trajectory.hpp>
#include <trustfly/planner/minco.hpp>

#include <Eigen/Core>

namespace trustfly::planner {

struct OptimizerConfig {
  bool enabled{true};
  int pieces_per_primitive{2};       // MINCO pieces per primitive of the selected path
  int samples_per_piece{8};          // kappa_i
  double obstacle_threshold_m{0.5};  // Xi_thr of eq. (29) (the planner sets it per cycle)
  double energy_weight{1.0};         // lambda_e
  double feasibility_weight{1.0e3};  // lambda_d
  double altitude_weight{1.0e4};     // lambda_z
  double feasibility_fraction{0.9};  // penalties start at 90 % of the limits (sec. 5.2.4)
  int max_iterations{60};
  int memory{8};                    // L-BFGS history
  double gradient_tolerance{1e-5};  // relative (LBFGS++ epsilon_rel)
  double altitude_margin_m{0.1};    // J_z acts inside [min + margin, max - margin]
  // The ground plane z = ground_z_m is an obstacle of J_o (eq. 29) with the fixed threshold
  // ground_threshold_m: the ESDF holds the trees only (what trust measures), so the planner adds
  // the ground analytically. Its threshold does not follow trust (the ground is no trust issue).
  double ground_z_m{0.0};
  double ground_threshold_m{0.5};
};

struct OptimizerLimits {
  double max_velocity_mps{2.5};
  double max_acceleration_mps2{6.0};
  double max_jerk_mps3{60.0};
  double min_altitude_m{0.3};
  double max_altitude_m{2.7};
};

struct OptimizerWeights {
  double time{10.0};
  double obstacle{1.0e4};
  double energy{1.0};
  double feasibility{1.0e3};
  double altitude{1.0e4};
};

// Individual terms (unweighted) of the last evaluation.
struct CostTerms {
  double time{0.0};         // J_t [s]
  double obstacle{0.0};     // J_o
  double energy{0.0};       // J_e [m^2/s^5]
  double feasibility{0.0};  // J_d (v + a + j)
  double altitude{0.0};     // J_z
  double total{0.0};        // weighted sum
  int samples{0};                  // trapezoidal samples of eqs. (29)-(36)
  int obstacle_active_samples{0};  // of which J_o is active (ESDF distance < Xi_thr)
};

struct OptimizerResult {
  bool converged{false};  // L-BFGS stopped on its own criteria (not by an exception)
  int iterations{0};
  int evaluations{0};
  CostTerms initial;
  CostTerms final;
};

class TrajectoryOptimizer {
 public:
  TrajectoryOptimizer(const OptimizerConfig& config, const OptimizerLimits& limits);

  // Problem: head/tail (p, v, a columns), initial intermediate points and durations.
  void setProblem(const Eigen::Matrix3d& head_pva, const Eigen::Matrix3d& tail_pva,
                  const Eigen::Matrix3Xd& q, const Eigen::VectorXd& durations,
                  const DistanceField* field);
  void setWeights(const OptimizerWeights& weights) { weights_ = weights; }
  const OptimizerWeights& weights() const { return weights_; }
  // Xi_thr of J_o (eq. 29); config.obstacle_threshold_m until set.
  void setObstacleThreshold(double threshold_m) { obstacle_threshold_m_ = threshold_m; }
  double obstacleThreshold() const { return obstacle_threshold_m_; }

  // Cost of (q, T) and its gradient (either pointer may be null for the value only).
  double cost(const Eigen::Matrix3Xd& q, const Eigen::VectorXd& durations, Eigen::Matrix3Xd* grad_q,
              Eigen::VectorXd* grad_T, CostTerms* terms);

  // Cost in the unconstrained variables x = [vec(q); tau], gradient in `grad` (same size).
  double costInVariables(const Eigen::VectorXd& x, Eigen::VectorXd* grad);

  // Runs L-BFGS from the problem's initial guess. Catches LBFGS++'s exceptions (line-search
  // failures) and keeps the best point seen. The result spline is in minco().
  OptimizerResult optimize();

  // The spline at the last call of optimize() (or of cost()).
  const MincoS3& minco() const { return minco_; }

  static double tauToDuration(double tau);
  static double durationToTau(double duration_s);
  static double durationDerivative(double tau);  // dT/dtau

  int pieces() const { return pieces_; }

 private:
  void addSampledPenalties(Eigen::MatrixX3d* partial_c, Eigen::VectorXd* partial_T,
                           CostTerms* terms) const;

  OptimizerConfig config_;
  OptimizerLimits limits_;
  OptimizerWeights weights_;
  double obstacle_threshold_m_;
  const DistanceField* field_{nullptr};
  int pieces_{0};
  Eigen::Matrix3d head_{Eigen::Matrix3d::Zero()};
  Eigen::Matrix3d tail_{Eigen::Matrix3d::Zero()};
  Eigen::Matrix3Xd q0_;
  Eigen::VectorXd T0_;
  MincoS3 minco_;
  // Workspaces, sized by setProblem().
  Eigen::MatrixX3d partial_c_;
  Eigen::VectorXd partial_T_;
  Eigen::Matrix3Xd q_;
  Eigen::VectorXd T_;
  Eigen::Matrix3Xd grad_q_;
  Eigen::VectorXd grad_T_;
  Eigen::VectorXd best_x_;
  double best_cost_{0.0};
  int evaluations_{0};
  CostTerms last_terms_;
};

}  // namespace trustfly::planner
