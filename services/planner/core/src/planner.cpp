#include <trustfly/planner/frechet.hpp>
#include <trustfly/planner/planner.hpp>

#include <trustfly/common/config.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>

namespace trustfly::planner {

TrustPredictor::~TrustPredictor() = default;

const char* toString(Fallback fallback) {
  switch (fallback) {
    case Fallback::kNone:
      return "none";
    case Fallback::kPrimitivePath:
      return "primitive_path";
    case Fallback::kBrake:
      return "brake";
  }
  return "unknown";
}

const char* toString(PlanError error) {
  switch (error) {
    case PlanError::kOk:
      return "ok";
    case PlanError::kInvalidInput:
      return "invalid_input";
    case PlanError::kNoField:
      return "no_field";
    case PlanError::kNoSafeTrajectory:
      return "no_safe_trajectory";
  }
  return "unknown";
}

namespace {

// A brake that only slows down: sampled every T/32, the velocity never turns against the start
// velocity and the speed never exceeds the start speed, each by more than kBrakeSlackMps (what a
// start acceleration towards the obstacle adds before the brake takes over).
constexpr double kBrakeSlackMps = 0.1;
bool isStoppingBrake(const PieceCoeffs& coeffs, double T, const Eigen::Vector3d& v0) {
  const double speed0 = v0.norm();
  constexpr int kSamples = 32;
  for (int i = 1; i <= kSamples; ++i) {
    const Eigen::Vector3d v = evaluatePiece(coeffs, T * i / kSamples, 1);
    if (v.norm() > speed0 + kBrakeSlackMps) return false;
    if (speed0 > 1e-9 && v.dot(v0) / speed0 < -kBrakeSlackMps) return false;
  }
  return true;
}

// Brake durations tried, as multiples of the nominal max(brake_duration_min_s, 2 |v| / a_max).
constexpr double kBrakeFactors[] = {1.0, 1.5, 2.0, 3.0, 4.0};

double nowMs() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// CPU time of the calling thread: what the cycle costs on one core, whatever else the machine
// runs (wall time is reported beside it).
double cpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

bool finiteState(const FlatOutput& s) {
  return s.position_W.allFinite() && s.velocity_W.allFinite() && s.acceleration_W.allFinite() &&
         s.jerk_W.allFinite() && s.snap_W.allFinite();
}

double headingOr(const Eigen::Vector3d& velocity_W, double fallback_yaw_rad) {
  const double speed_xy = velocity_W.head<2>().norm();
  return speed_xy > 0.1 ? std::atan2(velocity_W.y(), velocity_W.x()) : fallback_yaw_rad;
}

// The tree's action grid without its vertical velocities (the escape tree: trunks are vertical,
// so climbing or sinking while backing away buys no room).
TreeConfig levelTree(TreeConfig tree) {
  tree.vertical_velocity_min_mps = 0.0;
  tree.vertical_velocity_max_mps = 0.0;
  tree.vertical_velocity_count = 1;
  return tree;
}

// Fréchet samples per primitive are bounded (stack buffer): 1.5 s / 0.1 s = 15 by default.
constexpr int kMaxSamplesPerPrimitive = 64;

// Number of samples (excluding local time 0) of a piece of duration T at spacing <= dt.
int samplesIn(double duration_s, double dt_s) {
  return std::max(1, static_cast<int>(std::ceil(duration_s / dt_s - 1e-9)));
}

// The displacement of the unit brake (T = 1, PrimitiveSolver to rest) per unit start velocity,
// acceleration and jerk: buildBrake's nominal brake, so the checker's vertical room is the room
// that brake needs.
SafetyChecker::VerticalBrake verticalBrakeOf(const PlannerConfig& config) {
  const PrimitiveSolver unit(1.0);
  auto rest = [&unit](int derivative) {
    FlatOutput start;  // all zero
    Eigen::Vector3d* entry[] = {&start.velocity_W, &start.acceleration_W, &start.jerk_W};
    entry[derivative]->z() = 1.0;
    const PieceCoeffs coeffs = unit.solve(start, Eigen::Vector3d::Zero());
    return evaluatePiece(coeffs, 1.0, 0).z();
  };
  SafetyChecker::VerticalBrake brake;
  brake.min_duration_s = config.brake_duration_min_s;
  brake.k_velocity = rest(0);
  brake.k_acceleration = rest(1);
  brake.k_jerk = rest(2);
  return brake;
}

}  // namespace

void validatePlannerConfig(const PlannerConfig& c) {
  auto fail = [](const std::string& key, const std::string& why) {
    throw ConfigError("planner." + key + ": " + why);
  };
  const bool no_trust_gains =
      c.trust_weights.obstacle_weight_gain == 0.0 && c.trust_weights.time_weight_gain == 0.0;
  if (!no_trust_gains &&
      !(c.trust_weights.obstacle_weight_gain > c.trust_weights.time_weight_gain)) {
    fail("trust_weights.obstacle_weight_gain",
         "must exceed time_weight_gain (Lambda_o > Lambda_t, paper sec. 5.3; both 0 turns the "
         "trust-dependent weights off)");
  }
  if (!(c.trust_weights.trust_low < c.trust_weights.trust_high)) {
    fail("trust_weights.trust_low", "must be below trust_high (T_L < T_H)");
  }
  if (c.tree.yaw_rate_min_radps > c.tree.yaw_rate_max_radps) {
    fail("tree.yaw_rate_min_radps", "must not exceed yaw_rate_max_radps");
  }
  if (c.tree.vertical_velocity_min_mps > c.tree.vertical_velocity_max_mps) {
    fail("tree.vertical_velocity_min_mps", "must not exceed vertical_velocity_max_mps");
  }
  if (!(c.tree.duration_min_s > 0.0) || c.tree.duration_min_s > c.tree.duration_max_s) {
    fail("tree.duration_min_s", "must be > 0 and not exceed duration_max_s");
  }
  if (c.tree.max_depth * c.optimizer.pieces_per_primitive > kMaxTrajectoryPieces) {
    fail("optimizer.pieces_per_primitive",
         "tree.max_depth x pieces_per_primitive exceeds the 32 trajectory pieces");
  }
  if (c.safety.min_altitude_m >= c.safety.max_altitude_m) {
    fail("safety.min_altitude_m", "must be below max_altitude_m");
  }
  if (!(c.safety.check_dt_s > 0.0)) fail("safety.check_dt_s", "must be > 0");
  if (!(c.selection.frechet_dt_s > 0.0)) fail("selection.frechet_dt_s", "must be > 0");
  if (!(c.selection.trust_sample_dt_s > 0.0)) fail("selection.trust_sample_dt_s", "must be > 0");
  if (!(c.human_primitive_duration_s > 0.0)) fail("human_primitive_duration_s", "must be > 0");
  if (c.tree.max_nodes < 2) fail("tree.max_nodes", "must be >= 2");
  if (c.escape.speed_mps > c.escape.max_start_speed_mps) {
    fail("escape.speed_mps",
         "must not exceed escape.max_start_speed_mps (an escape under way must be able to "
         "continue)");
  }
  if (c.tree.duration_max_s / c.selection.frechet_dt_s > kMaxSamplesPerPrimitive) {
    fail("selection.frechet_dt_s", "too small: more than 64 samples per primitive");
  }
}

StartState replanStartState(const Trajectory& current, double now_s, double latency_s,
                            const FlatOutput& measured, double measured_yaw_rad) {
  StartState start;
  start.time_s = now_s + latency_s;
  const std::optional<FlatOutput> predicted =
      current.empty() ? std::nullopt : current.flatOutput(start.time_s);
  if (predicted && finiteState(*predicted)) {
    start.state = *predicted;
  } else {
    // Constant-acceleration extrapolation of the measurement over the latency.
    const double L = latency_s;
    start.state.position_W =
        measured.position_W + measured.velocity_W * L + 0.5 * measured.acceleration_W * L * L;
    start.state.velocity_W = measured.velocity_W + measured.acceleration_W * L;
    start.state.acceleration_W = measured.acceleration_W;
  }
  start.yaw_rad = headingOr(start.state.velocity_W, measured_yaw_rad);
  if (std::cos(start.yaw_rad - measured_yaw_rad) < 0.0) {
    start.yaw_rad = measured_yaw_rad;
  }
  return start;
}

Planner::Planner(const PlannerConfig& config)
    : config_(config),
      tree_(config.tree, config.safety),
      escape_tree_(levelTree(config.tree), config.safety),
      checker_(config.safety),
      optimizer_(config.optimizer,
                 OptimizerLimits{config.safety.max_velocity_mps,
                                 config.safety.max_acceleration_mps2, config.safety.max_jerk_mps3,
                                 config.safety.min_altitude_m, config.safety.max_altitude_m}),
      human_solver_(config.human_primitive_duration_s) {
  validatePlannerConfig(config_);
  checker_.setVerticalBrake(verticalBrakeOf(config_));
  const size_t nodes = static_cast<size_t>(config_.tree.max_nodes);
  const int human_m =
      samplesIn(config_.human_primitive_duration_s, config_.selection.frechet_dt_s) + 1;
  const int current_m =
      samplesIn(config_.selection.current_trajectory_horizon_s, config_.selection.frechet_dt_s) + 2;
  human_samples_.reserve(static_cast<size_t>(human_m));
  current_samples_.reserve(static_cast<size_t>(current_m));
  rows_human_.reserve(nodes * static_cast<size_t>(human_m));
  rows_current_.reserve(nodes * static_cast<size_t>(current_m));
  row_scratch_.reserve(2 * static_cast<size_t>(std::max(human_m, current_m)));
  selection_cost_.reserve(nodes);
  distance_cost_.reserve(nodes);
  order_.reserve(nodes);
  chain_.reserve(static_cast<size_t>(config_.tree.max_depth) + 1);
  const double max_path_s = config_.tree.max_depth * config_.tree.duration_max_s;
  const size_t trust_samples =
      static_cast<size_t>(std::ceil(max_path_s / config_.selection.trust_sample_dt_s)) + 2;
  candidate_.position_W.reserve(trust_samples);
  candidate_.velocity_W.reserve(trust_samples);
  candidate_.yaw_rad.reserve(trust_samples);
  tree_trust_done_.reserve(nodes);
  tree_end_s_.reserve(nodes);
  tree_last_k_.reserve(nodes);
  tree_trust_.reserve(nodes);
}

// Last trust sample index k (t = k dt) of a path of duration total_s.
static int lastSampleIndex(double total_s, double dt_s) {
  return static_cast<int>(std::floor(total_s / dt_s + 1e-9));
}

void Planner::appendNodeSamples(int node, double piece_start_s, int first_k, int last_k,
                                double dt_s, CandidateSamples* samples) const {
  const TreeNode& n = tree_.nodes()[static_cast<size_t>(node)];
  for (int k = first_k; k <= last_k; ++k) {
    const double t = k * dt_s;
    const double tau = std::min(t - piece_start_s, n.duration_s);
    Eigen::Vector3d v;
    const Eigen::Vector3d p = positionAt(n.coeffs_W, tau, &v);
    const double node_yaw =
        n.start_yaw_rad + (n.end_yaw_rad - n.start_yaw_rad) * (tau / n.duration_s);
    samples->position_W.push_back(p);
    samples->velocity_W.push_back(v);
    samples->yaw_rad.push_back(headingOr(v, node_yaw));
  }
}

void Planner::sampleCandidate(int node, const FlatOutput& start, double start_time_s,
                              double start_yaw, double dt_s, CandidateSamples* samples) {
  (void)start;
  (void)start_yaw;
  tree_.chainTo(node, &chain_);
  samples->clear();
  samples->dt_s = dt_s;
  samples->start_time_s = start_time_s;
  // Sample k (t = k dt, k = 0..K) belongs to the first primitive of the chain whose end time
  // reaches it (k <= its last index): the same split as the per-node form (treeTrust), so the
  // samples of a candidate are its parent's samples plus its own primitive's.
  const auto& nodes = tree_.nodes();
  double piece_start = 0.0;
  int last_k = -1;
  for (const int n : chain_) {
    const double piece_end = piece_start + nodes[static_cast<size_t>(n)].duration_s;
    const int node_last_k = lastSampleIndex(piece_end, dt_s);
    appendNodeSamples(n, piece_start, last_k + 1, node_last_k, dt_s, samples);
    last_k = std::max(last_k, node_last_k);
    piece_start = piece_end;
  }
}

double Planner::treeTrust(int node, double dt_s, const TrustPredictor& predictor) {
  tree_.chainTo(node, &chain_);
  const auto& nodes = tree_.nodes();
  size_t first = 0;  // first node of the chain not predicted yet this cycle
  while (first < chain_.size() && tree_trust_done_[static_cast<size_t>(chain_[first])] != 0) {
    ++first;
  }
  for (size_t i = first; i < chain_.size(); ++i) {
    const int n = chain_[i];
    const int parent = nodes[static_cast<size_t>(n)].parent;
    const double piece_start = tree_end_s_[static_cast<size_t>(parent)];
    const double piece_end = piece_start + nodes[static_cast<size_t>(n)].duration_s;
    const int parent_last_k = tree_last_k_[static_cast<size_t>(parent)];
    const int node_last_k = std::max(parent_last_k, lastSampleIndex(piece_end, dt_s));
    candidate_.clear();
    candidate_.dt_s = dt_s;
    appendNodeSamples(n, piece_start, parent_last_k + 1, node_last_k, dt_s, &candidate_);
    tree_trust_[static_cast<size_t>(n)] = predictor.predictNode(n, parent, candidate_);
    tree_end_s_[static_cast<size_t>(n)] = piece_end;
    tree_last_k_[static_cast<size_t>(n)] = node_last_k;
    tree_trust_done_[static_cast<size_t>(n)] = 1;
  }
  return tree_trust_[static_cast<size_t>(node)];
}

bool Planner::buildPrimitivePath(int node, double start_time_s, Trajectory* out) {
  return buildPrimitivePath(tree_, node, start_time_s, out);
}

bool Planner::buildPrimitivePath(const PrimitiveTree& tree, int node, double start_time_s,
                                 Trajectory* out) {
  tree.chainTo(node, &chain_);
  std::vector<PolynomialPiece> pieces;
  pieces.reserve(chain_.size());
  for (const int n : chain_) {
    const TreeNode& tn = tree.nodes()[static_cast<size_t>(n)];
    pieces.push_back(PolynomialPiece{tn.duration_s, tn.coeffs_W});
  }
  *out = Trajectory(start_time_s, std::move(pieces));
  return out->isValid();
}

bool Planner::buildEscape(const StartState& start, const DistanceField& field, Trajectory* out) {
  const EscapeConfig& escape = config_.escape;
  if (!(escape.speed_mps > 0.0)) return false;
  const Eigen::Vector2d v_xy = start.state.velocity_W.head<2>();
  const Eigen::Vector2d nose(std::cos(start.yaw_rad), std::sin(start.yaw_rad));
  if (v_xy.norm() > escape.max_start_speed_mps || v_xy.dot(nose) > 0.05) return false;
  // The operator's tree turned round (its level frame faces away from the nose) and level.
  UnicycleCommand back;
  back.forward_velocity_mps = escape.speed_mps;
  escape_tree_.build(start.state, start.yaw_rad + M_PI, back, Eigen::Vector3d::Zero(), field,
                     checker_);
  const auto& nodes = escape_tree_.nodes();
  order_.clear();
  escape_score_.assign(nodes.size(), -std::numeric_limits<double>::infinity());
  for (int n = 1; n < static_cast<int>(nodes.size()); ++n) {
    double d = 0.0;
    if (field.distance(nodes[static_cast<size_t>(n)].end_position_W, &d) && std::isfinite(d)) {
      escape_score_[static_cast<size_t>(n)] = d;
      order_.push_back(n);
    }
  }
  // Most open end first; the first that passes the published check (finer than the tree's).
  std::stable_sort(order_.begin(), order_.end(), [&](int a, int b) {
    return escape_score_[static_cast<size_t>(a)] > escape_score_[static_cast<size_t>(b)];
  });
  constexpr int kMaxTries = 16;
  for (int i = 0; i < std::min(kMaxTries, static_cast<int>(order_.size())); ++i) {
    if (buildPrimitivePath(escape_tree_, order_[static_cast<size_t>(i)], start.time_s, out) &&
        checker_.checkTrajectory(field, *out, SafetyChecker::kPublishedSubsteps) ==
            SafetyViolation::kNone &&
        endsBrakeable(field, *out)) {
      return true;
    }
  }
  return false;
}

bool Planner::optimizePath(int node, const StartState& start, const DistanceField& field,
                           const TrustWeights& lambda, PlanResult* result) {
  tree_.chainTo(node, &chain_);
  const int per = std::max(config_.optimizer.pieces_per_primitive, 1);
  const int M = static_cast<int>(chain_.size()) * per;
  Eigen::Matrix3Xd q(3, M - 1);
  Eigen::VectorXd durations(M);
  int piece = 0;
  Eigen::Matrix3d tail = Eigen::Matrix3d::Zero();
  for (const int n : chain_) {
    const TreeNode& tn = tree_.nodes()[static_cast<size_t>(n)];
    for (int s = 1; s <= per; ++s) {
      durations(piece) = tn.duration_s / per;
      if (piece < M - 1) {
        q.col(piece) = evaluatePiece(tn.coeffs_W, tn.duration_s * s / per, 0);
      }
      ++piece;
    }
    tail.col(0) = tn.end_position_W;
    tail.col(1) = tn.end_velocity_W;
  }
  Eigen::Matrix3d head;
  head.col(0) = start.state.position_W;
  head.col(1) = start.state.velocity_W;
  head.col(2) = start.state.acceleration_W;
  optimizer_.setProblem(head, tail, q, durations, &field);
  optimizer_.setWeights(
      OptimizerWeights{lambda.time, lambda.obstacle, config_.optimizer.energy_weight,
                       config_.optimizer.feasibility_weight, config_.optimizer.altitude_weight});
  optimizer_.setObstacleThreshold(lambda.safety_distance_m);
  const OptimizerResult opt = optimizer_.optimize();
  result->status.optimizer_terms = opt.final;
  result->status.optimized = true;
  result->status.optimizer_iterations = opt.iterations;
  result->status.optimizer_converged = opt.converged;
  Trajectory trajectory = optimizer_.minco().toTrajectory(start.time_s);
  const SafetyViolation violation =
      checker_.checkTrajectory(field, trajectory, SafetyChecker::kPublishedSubsteps);
  if (violation != SafetyViolation::kNone) {
    result->status.rejected_because = violation;
    return false;
  }
  if (!endsBrakeable(field, trajectory)) {
    unbrakeable_ = std::move(trajectory);
    unbrakeable_fallback_ = Fallback::kNone;
    has_unbrakeable_ = true;
    return false;
  }
  result->trajectory = std::move(trajectory);
  return true;
}

bool Planner::endsBrakeable(const DistanceField& field, const Trajectory& trajectory) const {
  if (config_.brakeable_within_s <= 0.0) {
    return true;
  }
  // A plan that is itself safe for brakeable_within_s covers the next cycles (its end is
  // re-planned dozens of times before it is reached: checking a brake from the end of every plan
  // braked 30x more often in the dense forest, from the state 1 s ahead 100x, for plans that
  // were safe for seconds). A shorter plan must end where a checked brake is safe.
  if (trajectory.endTime() - trajectory.startTime() >= config_.brakeable_within_s) {
    return true;
  }
  const FlatOutput end = *trajectory.flatOutputClamped(trajectory.endTime());
  constexpr double kAtRestMps = 0.05;
  if (end.velocity_W.norm() < kAtRestMps && end.acceleration_W.norm() < kAtRestMps) {
    return true;
  }
  // The durations buildBrake tries (the nominal one alone can exceed the acceleration limit).
  const double nominal =
      std::max(config_.brake_duration_min_s,
               2.0 * end.velocity_W.norm() / config_.safety.max_acceleration_mps2);
  for (const double factor : kBrakeFactors) {
    const double T = nominal * factor;
    const PieceCoeffs brake = PrimitiveSolver(T).solve(end, Eigen::Vector3d::Zero());
    const SafetyViolation after =
        checker_.checkPiece(field, brake, T, false, SafetyChecker::kPublishedSubsteps);
    if (after == SafetyViolation::kNone || after == SafetyViolation::kOutsideMap) {
      return true;
    }
  }
  return false;
}

bool Planner::buildBrake(const StartState& start, const DistanceField& field,
                         const Trajectory* current, Trajectory* out,
                         PlannerStatus* status) {
  // Stop with zero velocity, acceleration, jerk and snap (eq. 21 with u = 0); try longer
  // durations until one stops without turning back (isStoppingBrake) and passes the hard check.
  const double speed = start.state.velocity_W.norm();
  const double nominal =
      std::max(config_.brake_duration_min_s, 2.0 * speed / config_.safety.max_acceleration_mps2);
  double best_distance = -std::numeric_limits<double>::infinity();
  double best_T = 0.0;
  PieceCoeffs best_coeffs = PieceCoeffs::Zero();
  for (const double factor : kBrakeFactors) {
    const double T = nominal * factor;
    const PrimitiveSolver solver(T);
    const PieceCoeffs coeffs = solver.solve(start.state, Eigen::Vector3d::Zero());
    if (isStoppingBrake(coeffs, T, start.state.velocity_W) &&
        checker_.checkPiece(field, coeffs, T, true, SafetyChecker::kPublishedSubsteps) ==
            SafetyViolation::kNone) {
      *out = Trajectory(start.time_s, {PolynomialPiece{T, coeffs}});
      status->brake_min_distance_m = checker_.minDistance(field, coeffs, T);
      return out->isValid();
    }
  }
  // Emergency candidates (none above passed the hard check). First from the start state as it
  // is: when the previous cycle published an emergency brake, that keeps decelerating along it.
  // Then with jerk and snap released: a start taken from a short emergency brake can carry a
  // jerk of tens of m/s^3, and a brake inheriting it swings the velocity through zero and flies
  // backwards, blind (the camera looks ahead), which the largest-clearance rule below would
  // otherwise prefer; so a candidate that reverses or speeds up is never taken
  // (isStoppingBrake), and the release only happens when no candidate of the level before
  // stops monotonically. (Releasing them every cycle restarts the deceleration ramp from zero
  // jerk each cycle; measured: a vehicle at 1.8 m/s re-braked that way every 50 ms kept its
  // speed for 0.45 s and hit a trunk.) Last, the start
  // acceleration is released too (then every candidate stops). Durations: the shortest brakes
  // the acceleration limit allows (below brake_duration_min_s: when the start is already close,
  // stopping sooner is what keeps the distance), then the nominal ones; ties go to the shorter.
  // Dynamics are not checked otherwise (the tracker saturates; a contact is worse).
  const double shortest = std::max(0.2, 2.0 * speed / config_.safety.max_acceleration_mps2);
  FlatOutput released = start.state;
  auto consider = [&](double T) {
    const PrimitiveSolver solver(T);
    const PieceCoeffs coeffs = solver.solve(released, Eigen::Vector3d::Zero());
    if (!isStoppingBrake(coeffs, T, released.velocity_W)) return;
    const double d = checker_.minDistance(field, coeffs, T);
    if (d > best_distance + 1e-6) {
      best_distance = d;
      best_T = T;
      best_coeffs = coeffs;
    }
  };
  // Continuing the brake being flown: the brake to rest from its own state over its remaining
  // time is that same polynomial (nine conditions fix a degree-8 piece), so an emergency brake
  // re-planned every cycle keeps decelerating along one profile instead of starting a new
  // 0.6 s one from each state it reaches.
  if (current != nullptr && current->pieces().size() == 1 && current->covers(start.time_s)) {
    const double remaining = current->endTime() - start.time_s;
    const auto v_end = current->evaluate(current->endTime(), 1);
    if (remaining > 0.05 && v_end && v_end->norm() < 1e-6) consider(remaining);
  }
  for (int release = 0; release < 3 && best_T == 0.0; ++release) {
    if (release == 1) {
      released.jerk_W.setZero();
      released.snap_W.setZero();
    } else if (release == 2) {
      released.acceleration_W.setZero();
    }
    for (const double factor : kBrakeFactors) {
      const double T = shortest * factor;
      if (T >= nominal - 1e-9) break;
      consider(T);
    }
    for (const double factor : kBrakeFactors) consider(nominal * factor);
  }
  // Emergency brake: nothing passes the hard check (the start is inside the margin, or an
  // obstacle was just seen within the stopping distance). Publishing nothing would leave the
  // vehicle on its previous plan, which is the one flying into that obstacle, so the brake with
  // the largest minimum ESDF distance is published whenever the field answers along it.
  if (best_T > 0.0 && std::isfinite(best_distance) && config_.emergency_brake) {
    *out = Trajectory(start.time_s, {PolynomialPiece{best_T, best_coeffs}});
    status->emergency_brake = true;
    status->brake_min_distance_m = best_distance;
    return out->isValid();
  }
  return false;
}

PlanResult Planner::plan(const PlannerInput& input) {
  const double t_begin = nowMs();
  const double c_begin = cpuMs();
  PlanResult result;
  PlannerStatus& status = result.status;
  if (input.field == nullptr) {
    status.error = PlanError::kNoField;
    status.message = "no distance field";
    return result;
  }
  const DistanceField& field = *input.field;
  const StartState& start = input.start;
  const UnicycleCommand& raw = input.command;
  if (!finiteState(start.state) || !std::isfinite(start.yaw_rad) || !std::isfinite(start.time_s) ||
      !std::isfinite(raw.forward_velocity_mps) || !std::isfinite(raw.yaw_rate_radps) ||
      !std::isfinite(raw.vertical_velocity_mps) || !std::isfinite(input.trust)) {
    status.error = PlanError::kInvalidInput;
    status.message = "non-finite start state, command or trust";
    return result;
  }
  const bool trust_aware = config_.mode == PlannerMode::kTrustAware;
  const TrustWeights lambda = trustAwareWeights(config_.trust_weights, input.trust, trust_aware,
                                                config_.optimizer.obstacle_threshold_m);
  status.lambda_time = lambda.time;
  status.lambda_obstacle = lambda.obstacle;
  status.safety_distance_m = lambda.safety_distance_m;

  // Operator command within the envelope of SPEC 3.5 / Table 1.
  UnicycleCommand command;
  command.forward_velocity_mps =
      std::clamp(raw.forward_velocity_mps, -config_.max_operator_velocity_mps,
                 config_.max_operator_velocity_mps);
  command.yaw_rate_radps = std::clamp(raw.yaw_rate_radps, config_.tree.yaw_rate_min_radps,
                                      config_.tree.yaw_rate_max_radps);
  command.vertical_velocity_mps =
      std::clamp(raw.vertical_velocity_mps, config_.tree.vertical_velocity_min_mps,
                 config_.tree.vertical_velocity_max_mps);

  // 1. Human primitive gamma_uh and its direction d_h (eq. 22).
  const double T_h = config_.human_primitive_duration_s;
  human_primitive_ =
      human_solver_.solve(start.state, unicycleEndVelocity(command, start.yaw_rad, T_h));
  const Eigen::Vector3d human_displacement =
      evaluatePiece(human_primitive_, T_h, 0) - start.state.position_W;
  const double human_length = human_displacement.norm();
  const Eigen::Vector3d human_direction = human_length > 1e-9
                                              ? Eigen::Vector3d(human_displacement / human_length)
                                              : Eigen::Vector3d::Zero();

  // 2. Tree (Algorithm 1, lines 1-12).
  checker_.setLocalMapCenter(start.state.position_W);
  double start_distance_m = std::numeric_limits<double>::infinity();
  if (!field.distance(start.state.position_W, &start_distance_m) ||
      !std::isfinite(start_distance_m)) {
    start_distance_m = std::numeric_limits<double>::infinity();  // the start check rejects it
  }
  checker_.setStartDistance(start_distance_m);
  checker_.setStartAltitude(start.state.position_W.z());
  tree_.build(start.state, start.yaw_rad, command, human_direction, field, checker_);
  // A min-jerk (MINCO) plan has snap jumps at its joints; matching a large start snap in every
  // degree-8 primitive (eq. 21) can push all of them over the jerk limit. The tracker uses
  // feed-forward up to jerk only (SPEC 3.2), so when nothing survives, retry with the start snap
  // released (continuity up to jerk is kept).
  StartState relaxed = start;
  if (tree_.nodes().size() <= 1 && start.state.snap_W.squaredNorm() > 0.0) {
    relaxed.state.snap_W.setZero();
    tree_.build(relaxed.state, relaxed.yaw_rad, command, human_direction, field, checker_);
    status.start_snap_released = true;
  }
  const double t_tree = nowMs();
  const double c_tree = cpuMs();
  status.tree_ms = t_tree - t_begin;
  status.tree_cpu_ms = c_tree - c_begin;
  const auto& nodes = tree_.nodes();
  const int N = static_cast<int>(nodes.size());
  status.tree_nodes = N;
  status.candidates = N - 1;

  // 3. Selection (lines 13-15, eqs. 23-25).
  int best = -1;
  if (N > 1) {
    const double dt = config_.selection.frechet_dt_s;
    human_samples_.clear();
    const int human_steps = samplesIn(T_h, dt);
    for (int k = 0; k <= human_steps; ++k) {
      human_samples_.push_back(evaluatePiece(human_primitive_, T_h * k / human_steps, 0));
    }
    current_samples_.clear();
    if (input.current != nullptr && input.current->covers(start.time_s)) {
      const double horizon = std::min(config_.selection.current_trajectory_horizon_s,
                                      input.current->endTime() - start.time_s);
      const int steps = static_cast<int>(std::floor(horizon / dt + 1e-9));
      for (int k = 0; k <= steps; ++k) {
        const auto p = input.current->evaluate(start.time_s + k * dt, 0);
        if (p && p->allFinite()) current_samples_.push_back(*p);
      }
    }
    const int mh = static_cast<int>(human_samples_.size());
    const int ml = static_cast<int>(current_samples_.size());
    rows_human_.resize(static_cast<size_t>(N) * mh);
    rows_current_.resize(static_cast<size_t>(N) * ml);
    row_scratch_.resize(2 * static_cast<size_t>(std::max(mh, ml)));
    distance_cost_.assign(static_cast<size_t>(N), 0.0);
    selection_cost_.assign(static_cast<size_t>(N), std::numeric_limits<double>::infinity());
    frechetFirstRow(start.state.position_W, human_samples_.data(), mh, rows_human_.data());
    if (ml > 0) {
      frechetFirstRow(start.state.position_W, current_samples_.data(), ml, rows_current_.data());
    }
    // Rows continue from the parent's last row: a candidate is its parent's path plus this
    // primitive's samples (parents precede children in nodes).
    auto continueRows = [&](const TreeNode& tn, int n, const Eigen::Vector3d* points, int count,
                            const Eigen::Vector3d* q, int m, std::vector<double>* rows) {
      if (m == 0) return;
      const double* prev = rows->data() + static_cast<size_t>(tn.parent) * m;
      double* a = row_scratch_.data();
      double* b = row_scratch_.data() + m;
      for (int k = 0; k < count; ++k) {
        double* out = k + 1 == count ? rows->data() + static_cast<size_t>(n) * m : a;
        frechetNextRow(points[k], q, m, prev, out);
        prev = out;
        std::swap(a, b);
      }
    };
    const double wL = config_.selection.current_trajectory_weight_per_m;
    const double wU = config_.selection.human_primitive_weight_per_m;
    for (int n = 1; n < N; ++n) {
      const TreeNode& tn = nodes[static_cast<size_t>(n)];
      const int steps = std::min(samplesIn(tn.duration_s, dt), kMaxSamplesPerPrimitive);
      Eigen::Vector3d points[kMaxSamplesPerPrimitive];
      for (int k = 1; k <= steps; ++k) {
        points[k - 1] = positionAt(tn.coeffs_W, tn.duration_s * k / steps);
      }
      continueRows(tn, n, points, steps, human_samples_.data(), mh, &rows_human_);
      continueRows(tn, n, points, steps, current_samples_.data(), ml, &rows_current_);
      const double dh = frechetFromRow(rows_human_[static_cast<size_t>(n) * mh + mh - 1]);
      const double dl =
          ml > 0 ? frechetFromRow(rows_current_[static_cast<size_t>(n) * ml + ml - 1]) : 0.0;
      distance_cost_[static_cast<size_t>(n)] = wL * dl + wU * dh;
    }
    const double wT = trust_aware ? config_.selection.trust_weight : 0.0;
    double chosen_trust = 0.0;
    if (wT > 0.0 && input.trust_predictor != nullptr) {
      // Trust is predicted for the best candidates by distance (the predictor is the costly
      // part); only those are eligible, which is exact when the trust term cannot reorder
      // candidates beyond that set.
      order_.resize(static_cast<size_t>(N - 1));
      for (int n = 1; n < N; ++n) order_[static_cast<size_t>(n - 1)] = n;
      const int evaluate = std::min(N - 1, std::max(config_.selection.max_trust_evaluations, 1));
      std::nth_element(
          order_.begin(), order_.begin() + (evaluate - 1), order_.end(), [&](int a, int b) {
            return distance_cost_[static_cast<size_t>(a)] < distance_cost_[static_cast<size_t>(b)];
          });
      double best_cost = std::numeric_limits<double>::infinity();
      double trust_min = std::numeric_limits<double>::infinity();
      double trust_max = -std::numeric_limits<double>::infinity();
      // The choice without the trust term (w_T = 0) over the same eligible set, for the
      // diagnostics: the nth_element above puts the distance minimum among them.
      int best_by_distance = -1;
      // Tree form when the predictor has it: every tree edge is predicted once, continuing its
      // parent (candidates share their prefixes); same values as whole candidates.
      const bool tree_form = input.trust_predictor->beginTree(N);
      if (tree_form) {
        tree_trust_done_.assign(static_cast<size_t>(N), 0);
        tree_end_s_.assign(static_cast<size_t>(N), 0.0);
        tree_last_k_.assign(static_cast<size_t>(N), -1);
        tree_trust_.assign(static_cast<size_t>(N), input.trust);
        tree_trust_done_[0] = 1;  // the root: start state, no samples
      }
      for (int i = 0; i < evaluate; ++i) {
        const int n = order_[static_cast<size_t>(i)];
        double trust = 0.0;
        if (tree_form) {
          trust = treeTrust(n, config_.selection.trust_sample_dt_s, *input.trust_predictor);
        } else {
          sampleCandidate(n, start.state, start.time_s, start.yaw_rad,
                          config_.selection.trust_sample_dt_s, &candidate_);
          trust = input.trust_predictor->predictAverageTrust(candidate_);
        }
        const double cost =
            distance_cost_[static_cast<size_t>(n)] - wT * (std::isfinite(trust) ? trust : 0.0);
        selection_cost_[static_cast<size_t>(n)] = cost;
        if (std::isfinite(trust)) {
          trust_min = std::min(trust_min, trust);
          trust_max = std::max(trust_max, trust);
        }
        if (best_by_distance < 0 || distance_cost_[static_cast<size_t>(n)] <
                                        distance_cost_[static_cast<size_t>(best_by_distance)]) {
          best_by_distance = n;
        }
        if (cost < best_cost) {
          best_cost = cost;
          best = n;
          chosen_trust = trust;
        }
      }
      status.trust_evaluations = evaluate;
      status.trust_spread = trust_max >= trust_min ? trust_max - trust_min : 0.0;
      // Decided: the trust term made the choice worse by distance (a tie in distance is not a
      // change of choice, whichever of the tied candidates comes first).
      status.trust_decided = best > 0 && best_by_distance > 0 &&
                             distance_cost_[static_cast<size_t>(best)] >
                                 distance_cost_[static_cast<size_t>(best_by_distance)];
    } else {
      double best_cost = std::numeric_limits<double>::infinity();
      for (int n = 1; n < N; ++n) {
        selection_cost_[static_cast<size_t>(n)] = distance_cost_[static_cast<size_t>(n)];
        if (distance_cost_[static_cast<size_t>(n)] < best_cost) {
          best_cost = distance_cost_[static_cast<size_t>(n)];
          best = n;
        }
      }
    }
    if (best > 0) {
      status.selected_node = best;
      status.selected_depth = nodes[static_cast<size_t>(best)].depth;
      status.frechet_human_m = frechetFromRow(rows_human_[static_cast<size_t>(best) * mh + mh - 1]);
      status.frechet_current_m =
          ml > 0 ? frechetFromRow(rows_current_[static_cast<size_t>(best) * ml + ml - 1]) : 0.0;
      status.predicted_trust = chosen_trust;
      status.selection_cost = selection_cost_[static_cast<size_t>(best)];
    }
  }
  const double t_select = nowMs();
  const double c_select = cpuMs();
  status.selection_ms = t_select - t_tree;
  status.selection_cpu_ms = c_select - c_tree;

  // 4.-5. Optimisation (lines 16-17) and the check of what is published.
  has_unbrakeable_ = false;
  if (best > 0) {
    const Fallback primitive_kind =
        config_.optimizer.enabled ? Fallback::kPrimitivePath : Fallback::kNone;
    if (config_.optimizer.enabled && optimizePath(best, start, field, lambda, &result)) {
      result.has_trajectory = true;
      status.fallback = Fallback::kNone;
    } else if (buildPrimitivePath(best, start.time_s, &result.trajectory) &&
               checker_.checkTrajectory(field, result.trajectory,
                                        SafetyChecker::kPublishedSubsteps) ==
                   SafetyViolation::kNone) {
      if (endsBrakeable(field, result.trajectory)) {
        result.has_trajectory = true;
        status.fallback = primitive_kind;
        if (config_.optimizer.enabled) {
          status.message = has_unbrakeable_
                               ? std::string("optimised trajectory ends where no brake is safe, "
                                             "primitive path published")
                               : std::string("optimised trajectory rejected (") +
                                     toString(status.rejected_because) +
                                     "), primitive path published";
        }
      } else if (!has_unbrakeable_) {
        unbrakeable_ = result.trajectory;
        unbrakeable_fallback_ = primitive_kind;
        has_unbrakeable_ = true;
      }
    }
  }
  status.optimization_ms = nowMs() - t_select;
  status.optimization_cpu_ms = cpuMs() - c_select;
  if (!result.has_trajectory) {
    // A path that fails only endsBrakeable loses to any brake, the emergency one included: with
    // no brake that passes, flying on along a short plan accelerated towards the obstacle every
    // cycle (unit test: a wall 1.8 m ahead at 1.8 m/s). It is published only when there is no
    // brake at all (the field has no answer along any, or emergency_brake is off).
    if (raw.forward_velocity_mps >= config_.escape.min_forward_command_mps &&
        buildEscape(relaxed, field, &result.trajectory)) {
      result.has_trajectory = true;
      status.fallback = Fallback::kPrimitivePath;
      status.message = "no safe candidate at rest, backing away";
    } else if (buildBrake(relaxed, field, input.current, &result.trajectory, &status)) {
      result.has_trajectory = true;
      status.fallback = Fallback::kBrake;
      status.message = has_unbrakeable_ ? "selected path ends where no brake is safe, braking"
                       : best > 0       ? "selected path unsafe, braking"
                                        : "no safe candidate, braking";
      if (status.emergency_brake) status.message += " (emergency: brake below the margin)";
    } else if (has_unbrakeable_) {
      result.trajectory = std::move(unbrakeable_);
      result.has_trajectory = true;
      status.fallback = unbrakeable_fallback_;
      status.message = "selected path ends where no brake is safe, published (no brake at all)";
    } else {
      result.trajectory = Trajectory();
      status.error = PlanError::kNoSafeTrajectory;
      status.message = "no safe trajectory (tree, optimiser and braking all rejected)";
    }
  }
  status.total_ms = nowMs() - t_begin;
  status.total_cpu_ms = cpuMs() - c_begin;
  return result;
}

}  // namespace trustfly::planner
