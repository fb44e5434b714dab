// Trust-aware assistive planner (paper sec. 5, Algorithm 1; SPEC 3.5): one planning cycle
//   1. human primitive gamma_uh (eq. 20-21, T_h),
//   2. motion primitive tree (Algorithm 1, Table 1, eq. 22),
//   3. selection by discrete Frechet distance to xi_L and gamma_uh minus w_T x predicted trust
//      (eq. 23-25),
//   4. MINCO optimisation with trust-aware weights (eq. 26-38),
//   5. hard re-check of what is published, with fallbacks (selected primitive path, then a
//      braking trajectory). Never a colliding or non-finite trajectory.
// The trust-unaware baseline is the same code with w_T = 0 and Delta lambda = 0 (mode switch).
#pragma once

#include <trustfly/common/distance_field.hpp>
#include <trustfly/common/trajectory.hpp>
#include <trustfly/planner/primitive.hpp>
#include <trustfly/planner/primitive_tree.hpp>
#include <trustfly/planner/safety_check.hpp>
#include <trustfly/planner/trajectory_optimizer.hpp>
#include <trustfly/planner/trust_weights.hpp>

#include <Eigen/Core>

#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace trustfly::planner {

// Samples along one candidate path at a fixed interval (the trust model's Delta t = 0.05 s),
// starting at the planning start (sample 0 = start state). Positions and velocities in the world
// frame; yaw = heading of the velocity (the controller flies yaw along velocity, SPEC 3.2), or the
// node heading when nearly hovering.
struct CandidateSamples {
  double dt_s{0.05};
  double start_time_s{0.0};
  std::vector<Eigen::Vector3d> position_W;
  std::vector<Eigen::Vector3d> velocity_W;
  std::vector<double> yaw_rad;
  int size() const { return static_cast<int>(position_W.size()); }
  void clear() {
    position_W.clear();
    velocity_W.clear();
    yaw_rad.clear();
  }
};

// Forward trust prediction T(xi) of eq. (25): the trust model run along the candidate from the
// current trust state. Implemented by the trust library's adapter; tests use fakes.
class TrustPredictor {
 public:
  virtual ~TrustPredictor();
  virtual double predictAverageTrust(const CandidateSamples& samples) const = 0;

  // Optional tree form (candidates are root-to-node paths of the primitive tree and share their
  // prefixes): beginTree(N) starts a cycle of N nodes (node 0 = the root, the start state, no
  // samples) and returns whether the form is supported; then predictNode(node, parent, samples)
  // continues the parent's prediction with the node's own samples and returns T(xi) of the
  // whole root-to-node path. Must equal predictAverageTrust() of the concatenated samples. The
  // planner calls a node only after its parent in the same cycle.
  virtual bool beginTree(int nodes) const {
    (void)nodes;
    return false;
  }
  virtual double predictNode(int node, int parent, const CandidateSamples& node_samples) const {
    (void)node;
    (void)parent;
    return predictAverageTrust(node_samples);
  }
};

enum class PlannerMode { kTrustAware, kTrustUnaware };

struct SelectionConfig {
  double current_trajectory_weight_per_m{1.0};  // w_L
  double human_primitive_weight_per_m{2.0};     // w_U
  double trust_weight{2.0};                     // w_T (0 in trust_unaware mode)
  double frechet_dt_s{0.1};                     // sampling of eq. (24) for both curves
  double current_trajectory_horizon_s{2.0};     // part of xi_L compared, from the start time
  int max_trust_evaluations{200};  // trust is predicted for the best candidates by distance
  double trust_sample_dt_s{0.05};  // the trust model's sampling interval
};

// Backing away from where the vehicle is parked. At rest (or already backing away) with no safe
// candidate, the operator's direction is blocked closer than the tree's turns can avoid (at
// 1.5 m/s and 0.75 rad/s they bend on a 2 m radius): braking again would park it there until
// the timeout. The planner then flies a slow primitive path backwards, away from the nose,
// to the most open spot within its reach (largest ESDF distance at its end), and tries the
// operator's tree again from there every cycle. The speed stays below the simulator's
// yaw_follow_min_speed_mps so the nose, and with it the camera and the operator's frame,
// holds its heading.
struct EscapeConfig {
  double speed_mps{0.25};           // 0: never back away (brake and wait)
  double max_start_speed_mps{0.3};  // only from a start this slow, not moving forwards
  // Only while the operator asks to go forwards at least this fast: a centred stick asks to
  // hold still, and then the vehicle brakes and hovers instead of backing away.
  double min_forward_command_mps{0.1};
};

struct PlannerConfig {
  PlannerMode mode{PlannerMode::kTrustAware};
  double max_operator_velocity_mps{2.0};   // |v_x| is clamped to this (SPEC 3.5)
  double human_primitive_duration_s{2.0};  // T_h
  double brake_duration_min_s{0.6};        // shortest braking trajectory tried
  // Publish the brake with the largest minimum ESDF distance when no brake passes the hard check
  // (PlannerStatus::emergency_brake); false: publish nothing (the vehicle flies on along its
  // last plan, even into an obstacle seen since).
  bool emergency_brake{true};
  // What is published must cover this much time of safe motion: by its own length, or, when
  // shorter, with one of the checked brakes from its end (endsBrakeable); 0: only the hard
  // check along it.
  double brakeable_within_s{1.0};
  EscapeConfig escape;
  SafetyConfig safety;
  TreeConfig tree;
  SelectionConfig selection;
  OptimizerConfig optimizer;
  TrustWeightConfig trust_weights;
};

// Throws trustfly::ConfigError on inconsistent values (Lambda_o <= Lambda_t, T_L >= T_H, more
// than 32 MINCO pieces, ...), naming the config key. The YAML loader is in planner_config.hpp.
void validatePlannerConfig(const PlannerConfig& config);

// State the plan starts from: position..snap (world frame) and heading, at time_s.
struct StartState {
  double time_s{0.0};
  FlatOutput state;
  double yaw_rad{0.0};
};

// Re-planning start (SPEC 3.5): the state predicted on the current trajectory at now + latency,
// so successive trajectories join smoothly. Falls back to the measured state (position,
// velocity; higher derivatives zero) when the current trajectory does not cover that time or is
// not finite. Yaw (the level frame of the operator's command): heading of the velocity when
// faster than 0.1 m/s and within 90 degrees of the nose (the nose follows the velocity, a
// controller lag behind it), else `measured_yaw_rad` (hovering, or backing away nose first).
StartState replanStartState(const Trajectory& current, double now_s, double latency_s,
                            const FlatOutput& measured, double measured_yaw_rad);

struct PlannerInput {
  StartState start;
  UnicycleCommand command;             // u_h (level frame)
  const Trajectory* current{nullptr};  // xi_L, may be null or empty
  double trust{0.5};                   // current trust estimate T_U^h
  const DistanceField* field{nullptr};
  const TrustPredictor* trust_predictor{nullptr};  // may be null (no trust term)
};

enum class Fallback { kNone, kPrimitivePath, kBrake };
enum class PlanError { kOk, kInvalidInput, kNoField, kNoSafeTrajectory };

const char* toString(Fallback fallback);
const char* toString(PlanError error);

struct PlannerStatus {
  // Per-stage wall time [ms] (optimisation includes the final check and fallbacks but the brake).
  double tree_ms{0.0};
  double selection_ms{0.0};
  double optimization_ms{0.0};
  double total_ms{0.0};
  // The same stages in CPU time of the planning thread [ms] (cost on one core).
  double tree_cpu_ms{0.0};
  double selection_cpu_ms{0.0};
  double optimization_cpu_ms{0.0};
  double total_cpu_ms{0.0};
  int tree_nodes{0};
  int candidates{0};
  int trust_evaluations{0};
  int selected_node{-1};
  int selected_depth{0};
  // Chosen selection terms (eq. 25).
  double frechet_current_m{0.0};
  double frechet_human_m{0.0};
  double predicted_trust{0.0};
  double selection_cost{0.0};
  // Optimisation (eq. 28) terms of the published MINCO spline (zero when not optimised).
  CostTerms optimizer_terms;
  int optimizer_iterations{0};
  bool optimizer_converged{false};
  double lambda_time{0.0};
  double lambda_obstacle{0.0};
  double safety_distance_m{0.0};  // Xi_thr of J_o this cycle (trust_weights.hpp)
  // Selection diagnostics (trust-aware mode with a predictor; otherwise NaN / false):
  // max - min of T(xi) over the evaluated candidates, and whether the trust term changed the
  // choice (the selected candidate has a larger distance cost than the one w_T = 0 selects).
  double trust_spread{std::numeric_limits<double>::quiet_NaN()};
  bool trust_decided{false};
  bool optimized{false};  // the optimiser ran this cycle (optimizer_terms are its final terms)
  bool start_snap_released{false};  // tree rebuilt with zero start snap (see plan())
  Fallback fallback{Fallback::kNone};
  // The brake published failed the hard check (start already inside the margin, or an obstacle
  // newly seen inside the stopping distance): it is the brake with the largest minimum ESDF
  // distance, published anyway because keeping the old plan would fly into what was just seen.
  bool emergency_brake{false};
  double brake_min_distance_m{0.0};  // smallest ESDF distance along the published brake [m]
  SafetyViolation rejected_because{SafetyViolation::kNone};  // why the previous stage failed
  PlanError error{PlanError::kOk};
  std::string message;
};

struct PlanResult {
  bool has_trajectory{false};  // false: keep the current trajectory (it was checked when sent)
  Trajectory trajectory;
  PlannerStatus status;
};

class Planner {
 public:
  // Throws ConfigError on an invalid config.
  explicit Planner(const PlannerConfig& config);

  const PlannerConfig& config() const { return config_; }

  // One planning cycle. Never throws; failures are reported in status.error / message.
  PlanResult plan(const PlannerInput& input);

  // For tests and introspection: the tree and the selection of the last cycle.
  const PrimitiveTree& tree() const { return tree_; }
  const SafetyChecker& safetyChecker() const { return checker_; }
  const std::vector<double>& lastSelectionCosts() const { return selection_cost_; }

  // The human primitive gamma_uh of the last cycle.
  const PieceCoeffs& humanPrimitive() const { return human_primitive_; }

 private:
  void sampleCandidate(int node, const FlatOutput& start, double start_time_s, double start_yaw,
                       double dt_s, CandidateSamples* samples);
  // Samples k = first_k..last_k (t = k dt on the path) that fall in tree node `node`, whose
  // primitive starts at path time piece_start_s. Shared by whole-candidate and per-node sampling
  // so both give the same samples.
  void appendNodeSamples(int node, double piece_start_s, int first_k, int last_k, double dt_s,
                         CandidateSamples* samples) const;
  // T(xi) of candidate `node` through the predictor's tree form: its ancestors' edges are
  // predicted once per cycle (memo in tree_trust_done_).
  double treeTrust(int node, double dt_s, const TrustPredictor& predictor);
  bool buildPrimitivePath(int node, double start_time_s, Trajectory* out);
  bool buildPrimitivePath(const PrimitiveTree& tree, int node, double start_time_s,
                          Trajectory* out);
  bool optimizePath(int node, const StartState& start, const DistanceField& field,
                    const TrustWeights& lambda, PlanResult* result);
  // Whether a trajectory that passed the hard check covers brakeable_within_s: it is at least
  // that long, or it ends where a brake is safe (at rest, or one of buildBrake's checked brakes
  // from its end state passes (a brake leaving the local map
  // range counts as passing: beyond it the planner cannot judge, and it re-plans long before it
  // gets there). A plan that fails this is published only when no checked brake from the start
  // passes either (then it is still safer than an emergency brake).
  bool endsBrakeable(const DistanceField& field, const Trajectory& trajectory) const;
  // The backing-away path of EscapeConfig from `start` when it applies (at rest or already
  // backing away, escape on): built, hard-checked and brakeable, else false.
  bool buildEscape(const StartState& start, const DistanceField& field, Trajectory* out);
  // `current`: the trajectory being flown (may be null); when it is a brake to rest, continuing
  // it is the first emergency candidate.
  bool buildBrake(const StartState& start, const DistanceField& field, const Trajectory* current,
                  Trajectory* out, PlannerStatus* status);

  PlannerConfig config_;
  PrimitiveTree tree_;
  PrimitiveTree escape_tree_;  // level, reversed (buildEscape)
  SafetyChecker checker_;
  TrajectoryOptimizer optimizer_;
  PrimitiveSolver human_solver_;
  // A path that passed the hard check but ends where no brake is safe (see endsBrakeable).
  Trajectory unbrakeable_;
  Fallback unbrakeable_fallback_{Fallback::kNone};
  bool has_unbrakeable_{false};
  PieceCoeffs human_primitive_{PieceCoeffs::Zero()};
  // Workspaces (reserved once).
  std::vector<Eigen::Vector3d> human_samples_;
  std::vector<Eigen::Vector3d> current_samples_;
  std::vector<double> rows_human_;    // last Frechet row per node vs gamma_uh
  std::vector<double> rows_current_;  // last Frechet row per node vs xi_L
  std::vector<double> row_scratch_;
  std::vector<double> selection_cost_;
  std::vector<double> escape_score_;  // ESDF distance at each escape node's end (buildEscape)
  std::vector<double> distance_cost_;
  std::vector<int> order_;
  std::vector<int> chain_;
  CandidateSamples candidate_;
  // Tree form of the trust prediction, per node: done this cycle, path time at its end, last
  // trust sample index k on its path, and its T(xi).
  std::vector<char> tree_trust_done_;
  std::vector<double> tree_end_s_;
  std::vector<int> tree_last_k_;
  std::vector<double> tree_trust_;
};

}  // namespace trustfly::planner
