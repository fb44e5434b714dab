#include "trustfly/mission/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace trustfly::mission {

void MetricsRecorder::onPhysicsStep(double dt_s, const Eigen::Vector3d& reference_jerk_W) {
  if (!reached_ && reference_jerk_W.allFinite()) {
    jerk_integral_ += reference_jerk_W.squaredNorm() * dt_s;
  }
}

void MetricsRecorder::onInputs(std::uint64_t count) {
  if (count == 0 && last_input_count_ > 0) return;
  if (count < last_input_count_) input_session_base_ += last_input_count_;
  last_input_count_ = count;
  inputs_ = input_session_base_ + count;
}

bool MetricsRecorder::onState(double t_s, const Eigen::Vector3d& position_W) {
  if (reached_) {
    return true;
  }
  if (!has_position_) {
    has_position_ = true;
    start_t_s_ = t_s;
  } else {
    const Eigen::Vector3d step = position_W - last_position_W_;
    if (position_W.x() >= goal_x_m_ && last_position_W_.x() < goal_x_m_) {
      // Stop at the goal line: count only the part of the last step before it.
      const double f = (goal_x_m_ - last_position_W_.x()) / (position_W.x() - last_position_W_.x());
      distance_m_ += f * step.norm();
      last_t_s_ = last_t_s_ + f * (t_s - last_t_s_);
      reached_ = true;
      return true;
    }
    distance_m_ += step.norm();
  }
  last_position_W_ = position_W;
  last_t_s_ = t_s;
  return false;
}

void MetricsRecorder::onPlannerCycle(double total_ms, int result) {
  switch (result) {
    case 1: ++fallback_primitive_; break;
    case 2: ++fallback_brake_; break;
    case 3: ++stale_; return;  // nothing was planned: no cycle time
    default: break;
  }
  cycle_ms_.push_back(total_ms);
}

void MetricsRecorder::onClearance(double clearance_m) {
  if (std::isfinite(clearance_m)) {
    min_clearance_m_ = std::min(min_clearance_m_, clearance_m);
  }
}

void MetricsRecorder::onDiagnostics(const CycleDiagnostics& d) {
  if (reached_) {
    return;
  }
  if (std::isfinite(d.safety) && std::isfinite(d.visibility)) {
    sum_safety_ += d.safety;
    sum_visibility_ += d.visibility;
    ++n_factors_;
  }
  if (std::isfinite(d.performance) && std::isfinite(d.capability)) {
    sum_performance_ += d.performance;
    sum_capability_ += d.capability;
    ++n_performance_;
  }
  if (d.planned) {
    sum_lambda_t_ += d.lambda_t;
    sum_lambda_o_ += d.lambda_o;
    sum_safety_distance_ += d.safety_distance_m;
    lambda_o_.push_back(d.lambda_o);
    if (std::isfinite(d.trust_spread)) {
      sum_spread_ += d.trust_spread;
      ++n_spread_;
    }
    if (d.selected) {
      ++n_selected_;
      n_trust_decided_ += d.trust_decided ? 1u : 0u;
      if (std::isfinite(d.intent_distance_m)) sum_intent_ += d.intent_distance_m;
    }
    optimizer_samples_ += static_cast<std::uint64_t>(std::max(d.optimizer_samples, 0));
    obstacle_active_samples_ += static_cast<std::uint64_t>(std::max(d.obstacle_active_samples, 0));
  }
  if (std::isfinite(d.clearance_m)) {
    clearance_.push_back(d.clearance_m);
  }
}

void setRowDiagnostics(const CycleDiagnostics& d, TimelineRow* row) {
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  row->safety = d.safety;
  row->visibility = d.visibility;
  row->performance = d.performance;
  row->capability = d.capability;
  row->safety_distance_m = d.planned ? d.safety_distance_m : kNan;
  row->trust_spread = d.planned ? d.trust_spread : kNan;
  row->trust_decided = d.trust_decided ? 1 : 0;
  row->obstacle_active_share =
      d.optimizer_samples > 0
          ? static_cast<double>(d.obstacle_active_samples) / d.optimizer_samples
          : kNan;
  row->intent_distance_m = d.selected ? d.intent_distance_m : kNan;
}

double percentile(std::vector<double> values, double q) {
  if (values.empty()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  std::sort(values.begin(), values.end());
  const double rank = std::ceil(q / 100.0 * static_cast<double>(values.size()));
  const auto i = static_cast<size_t>(std::clamp(rank, 1.0, static_cast<double>(values.size()))) - 1;
  return values[i];
}

FlightMetrics MetricsRecorder::finish(const FlightIdentity& id) const {
  FlightMetrics m;
  m.id = id;
  m.reached_goal = reached_;
  m.collisions = collisions_;
  m.distance_m = distance_m_;
  m.duration_s = last_t_s_ - start_t_s_;
  m.avg_velocity_mps = m.duration_s > 0 ? m.distance_m / m.duration_s : 0.0;
  m.jerk_integral = jerk_integral_;
  m.num_inputs = inputs_;
  m.avg_trust = trust_samples_ > 0 ? trust_sum_ / static_cast<double>(trust_samples_) : 0.0;
  m.avg_pilot_trust = pilot_trust_samples_ > 0
                          ? pilot_trust_sum_ / static_cast<double>(pilot_trust_samples_)
                          : std::numeric_limits<double>::quiet_NaN();
  m.min_clearance_m = min_clearance_m_;
  m.planner_cycle_ms_p50 = percentile(cycle_ms_, 50.0);
  m.planner_cycle_ms_p99 = percentile(cycle_ms_, 99.0);
  m.planner_cycles = cycle_ms_.size();
  m.fallback_primitive = fallback_primitive_;
  m.fallback_brake = fallback_brake_;
  m.stale_esdf_cycles = stale_;
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  auto mean = [kNan](double sum, std::uint64_t n) {
    return n > 0 ? sum / static_cast<double>(n) : kNan;
  };
  m.avg_safety = mean(sum_safety_, n_factors_);
  m.avg_visibility = mean(sum_visibility_, n_factors_);
  m.avg_performance = mean(sum_performance_, n_performance_);
  m.avg_capability = mean(sum_capability_, n_performance_);
  const auto planned = static_cast<std::uint64_t>(lambda_o_.size());
  m.avg_lambda_t = mean(sum_lambda_t_, planned);
  m.avg_lambda_o = mean(sum_lambda_o_, planned);
  m.avg_safety_distance_m = mean(sum_safety_distance_, planned);
  m.lambda_o_coverage =
      planned > 0 && lambda_o_span_ > 0.0
          ? (percentile(lambda_o_, 95.0) - percentile(lambda_o_, 5.0)) / lambda_o_span_
          : 0.0;
  m.avg_trust_spread = mean(sum_spread_, n_spread_);
  m.trust_decided_share = mean(static_cast<double>(n_trust_decided_), n_selected_);
  m.obstacle_active_share =
      mean(static_cast<double>(obstacle_active_samples_), optimizer_samples_);
  double clearance_sum = 0.0;
  for (const double c : clearance_) clearance_sum += c;
  m.avg_clearance_m = mean(clearance_sum, clearance_.size());
  m.clearance_p10_m = percentile(clearance_, 10.0);
  m.avg_intent_distance_m = mean(sum_intent_, n_selected_);
  return m;
}

namespace {
std::string num(double v, int precision = 6) {
  if (!std::isfinite(v)) {
    return "null";
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}
std::string csvNum(double v, int precision = 6) {
  if (!std::isfinite(v)) {
    return "nan";
  }
  return num(v, precision);
}
}  // namespace

std::string metricsJson(const FlightMetrics& m) {
  std::ostringstream o;
  o << "{\n"
    << "  \"forest\": \"" << m.id.forest << "\",\n"
    << "  \"method\": \"" << m.id.method << "\",\n"
    << "  \"pilot\": " << m.id.pilot << ",\n"
    << "  \"seed\": " << m.id.seed << ",\n"
    << "  \"reached_goal\": " << (m.reached_goal ? "true" : "false") << ",\n"
    << "  \"collisions\": " << m.collisions << ",\n"
    << "  \"distance_m\": " << num(m.distance_m, 9) << ",\n"
    << "  \"duration_s\": " << num(m.duration_s, 9) << ",\n"
    << "  \"avg_velocity_mps\": " << num(m.avg_velocity_mps, 9) << ",\n"
    << "  \"jerk_integral\": " << num(m.jerk_integral, 9) << ",\n"
    << "  \"num_inputs\": " << m.num_inputs << ",\n"
    << "  \"avg_trust\": " << num(m.avg_trust, 9) << ",\n"
    << "  \"min_clearance_m\": " << num(m.min_clearance_m, 9) << ",\n"
    << "  \"planner_cycle_ms_p50\": " << num(m.planner_cycle_ms_p50) << ",\n"
    << "  \"planner_cycle_ms_p99\": " << num(m.planner_cycle_ms_p99) << ",\n"
    << "  \"planner_cycles\": " << m.planner_cycles << ",\n"
    << "  \"fallback_primitive\": " << m.fallback_primitive << ",\n"
    << "  \"fallback_brake\": " << m.fallback_brake << ",\n"
    << "  \"stale_esdf_cycles\": " << m.stale_esdf_cycles << ",\n"
    << "  \"avg_pilot_trust\": " << num(m.avg_pilot_trust, 9) << ",\n"
    << "  \"pilot_style\": \"" << m.id.pilot_style << "\",\n"
    << "  \"pilot_trust_coupling\": " << num(m.id.pilot_trust_coupling, 9) << ",\n"
    << "  \"avg_safety\": " << num(m.avg_safety, 9) << ",\n"
    << "  \"avg_visibility\": " << num(m.avg_visibility, 9) << ",\n"
    << "  \"avg_performance\": " << num(m.avg_performance, 9) << ",\n"
    << "  \"avg_capability\": " << num(m.avg_capability, 9) << ",\n"
    << "  \"avg_lambda_t\": " << num(m.avg_lambda_t, 9) << ",\n"
    << "  \"avg_lambda_o\": " << num(m.avg_lambda_o, 9) << ",\n"
    << "  \"lambda_o_coverage\": " << num(m.lambda_o_coverage, 9) << ",\n"
    << "  \"avg_safety_distance_m\": " << num(m.avg_safety_distance_m, 9) << ",\n"
    << "  \"avg_trust_spread\": " << num(m.avg_trust_spread, 9) << ",\n"
    << "  \"trust_decided_share\": " << num(m.trust_decided_share, 9) << ",\n"
    << "  \"obstacle_active_share\": " << num(m.obstacle_active_share, 9) << ",\n"
    << "  \"avg_clearance_m\": " << num(m.avg_clearance_m, 9) << ",\n"
    << "  \"clearance_p10_m\": " << num(m.clearance_p10_m, 9) << ",\n"
    << "  \"avg_intent_distance_m\": " << num(m.avg_intent_distance_m, 9) << "\n"
    << "}\n";
  return o.str();
}

static std::ofstream openOut(const std::string& path) {
  std::ofstream out(path);
  if (!out) {
    throw std::runtime_error("cannot write " + path);
  }
  return out;
}

void writeMetricsJson(const std::string& path, const FlightMetrics& m) {
  openOut(path) << metricsJson(m);
}

void writeTimelineCsv(const std::string& path, const std::vector<TimelineRow>& rows) {
  std::ofstream out = openOut(path);
  out << "t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,yaw_rad,cmd_vx_mps,cmd_wz_radps,cmd_vz_mps,"
         "input_count,trust,pilot_trust,lambda_t,lambda_o,planner_ms,clearance_m,collisions,"
         "failsafe,safety,visibility,performance,capability,safety_distance_m,trust_spread,"
         "trust_decided,obstacle_active_share,intent_distance_m\n";
  for (const auto& r : rows) {
    out << csvNum(r.t_s, 9) << ',' << csvNum(r.position_W.x(), 9) << ','
        << csvNum(r.position_W.y(), 9) << ',' << csvNum(r.position_W.z(), 9) << ','
        << csvNum(r.velocity_W.x()) << ',' << csvNum(r.velocity_W.y()) << ','
        << csvNum(r.velocity_W.z()) << ',' << csvNum(r.yaw_rad) << ',' << csvNum(r.command.x())
        << ',' << csvNum(r.command.y()) << ',' << csvNum(r.command.z()) << ',' << r.input_count
        << ',' << csvNum(r.trust) << ',' << csvNum(r.pilot_trust) << ',' << csvNum(r.lambda_t)
        << ',' << csvNum(r.lambda_o) << ',' << csvNum(r.planner_ms) << ','
        << csvNum(r.clearance_m) << ',' << r.collisions << ',' << (r.failsafe ? 1 : 0) << ','
        << csvNum(r.safety) << ',' << csvNum(r.visibility) << ',' << csvNum(r.performance) << ','
        << csvNum(r.capability) << ',' << csvNum(r.safety_distance_m) << ','
        << csvNum(r.trust_spread) << ',' << r.trust_decided << ','
        << csvNum(r.obstacle_active_share) << ',' << csvNum(r.intent_distance_m) << '\n';
  }
}

void writeForestCsv(const std::string& path, const ForestWorld& world) {
  std::ofstream out = openOut(path);
  out << "x_m,y_m,radius_m,height_m\n";
  for (const auto& t : world.trees) {
    out << csvNum(t.x_m, 9) << ',' << csvNum(t.y_m, 9) << ',' << csvNum(t.radius_m, 9) << ','
        << csvNum(t.height_m, 9) << '\n';
  }
}

std::string formatSummary(const FlightMetrics& m, double wall_s) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
          "trustfly mission: %s forest, %s, pilot %d, seed %llu\n"
          "  goal reached      %s\n  collisions        %llu\n  distance          %.2f m\n"
          "  duration          %.2f s\n  average velocity  %.2f m/s\n  jerk integral     %.2f\n"
          "  operator inputs   %llu\n  average trust     %.3f\n  min clearance     %.3f m\n"
          "  planner cycle     p50 %.2f ms, p99 %.2f ms (%llu cycles, %llu primitive / %llu brake "
          "fallbacks)\n  wall time         %.1f s (%.1fx real time)\n",
          m.id.forest.c_str(), m.id.method.c_str(), m.id.pilot, (unsigned long long)m.id.seed,
          m.reached_goal ? "yes" : "NO", (unsigned long long)m.collisions, m.distance_m,
          m.duration_s, m.avg_velocity_mps, m.jerk_integral, (unsigned long long)m.num_inputs,
          m.avg_trust, m.min_clearance_m, m.planner_cycle_ms_p50, m.planner_cycle_ms_p99,
          (unsigned long long)m.planner_cycles, (unsigned long long)m.fallback_primitive,
          (unsigned long long)m.fallback_brake, wall_s, wall_s > 0 ? m.duration_s / wall_s : 0.0);
  return buf;
}

std::string flightsCsvHeader() {
  return "forest,method,pilot,seed,reached_goal,collisions,distance_m,duration_s,avg_velocity_mps,"
         "jerk_integral,num_inputs,avg_trust,min_clearance_m,planner_cycle_ms_p50,"
         "planner_cycle_ms_p99";
}

std::string flightsCsvRow(const FlightMetrics& m) {
  std::ostringstream o;
  o << m.id.forest << ',' << m.id.method << ',' << m.id.pilot << ',' << m.id.seed << ','
    << (m.reached_goal ? 1 : 0) << ',' << m.collisions << ',' << csvNum(m.distance_m, 9) << ','
    << csvNum(m.duration_s, 9) << ',' << csvNum(m.avg_velocity_mps, 9) << ','
    << csvNum(m.jerk_integral, 9) << ',' << m.num_inputs << ',' << csvNum(m.avg_trust, 9) << ','
    << csvNum(m.min_clearance_m, 9) << ',' << csvNum(m.planner_cycle_ms_p50) << ','
    << csvNum(m.planner_cycle_ms_p99);
  return o.str();
}

}  // namespace trustfly::mission
