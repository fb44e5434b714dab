// Flight metrics as SPEC 5 defines them, computed in one place for the batch mission and the
// distributed one (the simulator node records them), plus the report files they are written to.
//   distance_m      path length of the vehicle from the start to the goal line (state ticks)
//   duration_s      sim time from the start to the goal line (or to the timeout)
//   avg_velocity    distance / duration
//   jerk_integral   integral of |j_ref|^2 dt of the executed reference, at the physics rate
//   num_inputs      the operator's input count (stick changes beyond the dead band)
//   avg_trust       time average of the system's trust estimate (uniform 20 Hz samples)
//   min_clearance_m minimum body-to-tree clearance over the flight (FCL distance)
//   planner cycle   p50 / p99 of the planner's total cycle time (wall ms)
// and the diagnostics of how trust acts on the flight (CycleDiagnostics, one per 20 Hz cycle):
//   avg_safety, avg_visibility, avg_performance, avg_capability   S, F, P, C of the system's
//                   trust estimate (eqs. 12, 15, 17, 18), time averages
//   avg_lambda_t, avg_lambda_o, avg_safety_distance_m   weights and Xi_thr used (eqs. 37-38)
//   lambda_o_coverage   (p95 - p5 of lambda_o over the planning cycles) / Lambda_o
//   avg_trust_spread    mean over cycles of max - min T(xi) of the evaluated candidates
//   trust_decided_share share of selections in which the trust term changed the candidate
//   obstacle_active_share  share of optimiser samples where J_o is active
//   avg_clearance_m, clearance_p10_m   clearance of the executed path (body to trees)
//   avg_intent_distance_m  mean Frechet distance from the chosen candidate to the pilot's own
//                   primitive gamma_uh (how far the assistance departs from the pilot's intent)
#pragma once

#include "trustfly/common/forest.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace trustfly::mission {

struct FlightIdentity {
  std::string forest{"dense"};
  std::string method{"trust-aware"};
  int pilot{1};
  std::uint64_t seed{1};
  std::string pilot_style{"gap"};    // synthetic pilot archetype: gap | assistive
  double pilot_trust_coupling{1.0};  // how strongly its tolerances follow its own trust
};

struct FlightMetrics {
  FlightIdentity id;
  bool reached_goal{false};
  std::uint64_t collisions{0};
  double distance_m{0.0};
  double duration_s{0.0};
  double avg_velocity_mps{0.0};
  double jerk_integral{0.0};
  std::uint64_t num_inputs{0};
  double avg_trust{0.0};
  double min_clearance_m{0.0};
  double planner_cycle_ms_p50{0.0};
  double planner_cycle_ms_p99{0.0};
  // Beyond SPEC 5, for diagnosis.
  std::uint64_t planner_cycles{0};
  std::uint64_t fallback_primitive{0};
  std::uint64_t fallback_brake{0};
  std::uint64_t stale_esdf_cycles{0};
  double avg_pilot_trust{0.0};
  // How trust acts (see the top of this file); NaN where nothing was measured.
  double avg_safety{0.0};
  double avg_visibility{0.0};
  double avg_performance{0.0};
  double avg_capability{0.0};
  double avg_lambda_t{0.0};
  double avg_lambda_o{0.0};
  double lambda_o_coverage{0.0};
  double avg_safety_distance_m{0.0};
  double avg_trust_spread{0.0};
  double trust_decided_share{0.0};
  double obstacle_active_share{0.0};
  double avg_clearance_m{0.0};
  double clearance_p10_m{0.0};
  double avg_intent_distance_m{0.0};
};

// What one 20 Hz cycle shows of the trust model and the planner (the sim service reads the same
// from the trust and planner status messages). NaN: not available this cycle.
struct CycleDiagnostics {
  double safety{std::numeric_limits<double>::quiet_NaN()};       // S(k) of the last sample
  double visibility{std::numeric_limits<double>::quiet_NaN()};   // F(k)
  double performance{std::numeric_limits<double>::quiet_NaN()};  // P of the last update
  double capability{std::numeric_limits<double>::quiet_NaN()};   // C of the last update
  bool planned{false};  // the planner ran (ESDF fresh): the fields below are this cycle's
  double lambda_t{0.0};
  double lambda_o{0.0};
  double safety_distance_m{0.0};
  double trust_spread{std::numeric_limits<double>::quiet_NaN()};
  bool selected{false};       // a candidate was selected (intent distance is valid)
  bool trust_decided{false};
  int optimizer_samples{0};
  int obstacle_active_samples{0};
  double intent_distance_m{std::numeric_limits<double>::quiet_NaN()};
  double clearance_m{std::numeric_limits<double>::quiet_NaN()};  // executed path, body to trees
};

struct TimelineRow {
  double t_s{0.0};
  Eigen::Vector3d position_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3d velocity_W{Eigen::Vector3d::Zero()};
  double yaw_rad{0.0};
  Eigen::Vector3d command{Eigen::Vector3d::Zero()};  // v_x [m/s], omega [rad/s], v_z [m/s]
  std::uint64_t input_count{0};
  double trust{0.0};
  double pilot_trust{0.0};  // NaN when the pilot is not synthetic
  double lambda_t{0.0};
  double lambda_o{0.0};
  double planner_ms{0.0};
  double clearance_m{0.0};
  std::uint64_t collisions{0};
  bool failsafe{false};
  // Diagnostics of the cycle (CycleDiagnostics; NaN when not available).
  double safety{std::numeric_limits<double>::quiet_NaN()};
  double visibility{std::numeric_limits<double>::quiet_NaN()};
  double performance{std::numeric_limits<double>::quiet_NaN()};
  double capability{std::numeric_limits<double>::quiet_NaN()};
  double safety_distance_m{std::numeric_limits<double>::quiet_NaN()};
  double trust_spread{std::numeric_limits<double>::quiet_NaN()};
  int trust_decided{0};
  double obstacle_active_share{std::numeric_limits<double>::quiet_NaN()};
  double intent_distance_m{std::numeric_limits<double>::quiet_NaN()};
};

// Fills the diagnostics columns of a timeline row from one cycle's diagnostics.
void setRowDiagnostics(const CycleDiagnostics& d, TimelineRow* row);

class MetricsRecorder {
 public:
  explicit MetricsRecorder(double goal_x_m) : goal_x_m_(goal_x_m) {}

  void onPhysicsStep(double dt_s, const Eigen::Vector3d& reference_jerk_W);
  // Returns true once the vehicle has crossed the goal line (then the flight is over).
  bool onState(double t_s, const Eigen::Vector3d& position_W);
  void onTrust(double trust) { trust_sum_ += trust; ++trust_samples_; }
  void onPilotTrust(double trust) { pilot_trust_sum_ += trust; ++pilot_trust_samples_; }
  void onPlannerCycle(double total_ms, int result);
  // The operator's running input count. A restarted operator counts again from 0: a count that
  // falls to a value > 0 is a new operator session and adds to the earlier ones; a fall to 0 is
  // ignored (a restarted planner echoes 0 until its first input arrives, then the old count).
  void onInputs(std::uint64_t count);
  void onClearance(double clearance_m);
  void onCollisions(std::uint64_t count) { collisions_ = count; }
  void onDiagnostics(const CycleDiagnostics& d);
  // Lambda_o of the planner config (lambda_o_coverage is relative to it; 0: coverage 0).
  void setLambdaObstacleSpan(double span) { lambda_o_span_ = span; }
  void addRow(const TimelineRow& row) { rows_.push_back(row); }

  bool reachedGoal() const { return reached_; }
  const std::vector<TimelineRow>& rows() const { return rows_; }
  FlightMetrics finish(const FlightIdentity& id) const;

 private:
  double goal_x_m_;
  bool reached_{false};
  bool has_position_{false};
  Eigen::Vector3d last_position_W_{Eigen::Vector3d::Zero()};
  double start_t_s_{0.0};
  double last_t_s_{0.0};
  double distance_m_{0.0};
  double jerk_integral_{0.0};
  double trust_sum_{0.0};
  std::uint64_t trust_samples_{0};
  double pilot_trust_sum_{0.0};
  std::uint64_t pilot_trust_samples_{0};
  std::vector<double> cycle_ms_;
  std::uint64_t fallback_primitive_{0};
  std::uint64_t fallback_brake_{0};
  std::uint64_t stale_{0};
  std::uint64_t inputs_{0};
  std::uint64_t input_session_base_{0};  // inputs of earlier operator sessions
  std::uint64_t last_input_count_{0};
  std::uint64_t collisions_{0};
  double min_clearance_m_{1e9};
  std::vector<TimelineRow> rows_;
  // Diagnostics sums.
  double sum_safety_{0.0}, sum_visibility_{0.0}, sum_performance_{0.0}, sum_capability_{0.0};
  std::uint64_t n_factors_{0}, n_performance_{0};
  double sum_lambda_t_{0.0}, sum_lambda_o_{0.0}, sum_safety_distance_{0.0};
  std::vector<double> lambda_o_;
  double lambda_o_span_{0.0};
  double sum_spread_{0.0};
  std::uint64_t n_spread_{0};
  std::uint64_t n_selected_{0}, n_trust_decided_{0};
  double sum_intent_{0.0};
  std::uint64_t optimizer_samples_{0}, obstacle_active_samples_{0};
  std::vector<double> clearance_;
};

// Nearest-rank percentile; NaN when empty.
double percentile(std::vector<double> values, double q);

// Report files (the formats the experiment report reads).
std::string metricsJson(const FlightMetrics& m);
void writeMetricsJson(const std::string& path, const FlightMetrics& m);
void writeTimelineCsv(const std::string& path, const std::vector<TimelineRow>& rows);
void writeForestCsv(const std::string& path, const ForestWorld& world);
// The one-screen summary printed after a flight (trustfly-mission, trustfly-sim).
std::string formatSummary(const FlightMetrics& m, double wall_s);
// flights.csv header and one row (columns named as the metrics.json keys).
std::string flightsCsvHeader();
std::string flightsCsvRow(const FlightMetrics& m);

}  // namespace trustfly::mission
