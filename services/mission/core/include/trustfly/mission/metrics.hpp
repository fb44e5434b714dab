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
#pragma once

#include "trustfly/common/forest.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace trustfly::mission {

struct FlightIdentity {
  std::string forest{"dense"};
  std::string method{"trust-aware"};
  int pilot{1};
  std::uint64_t seed{1};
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
};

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
