#include <trustfly/planner/planner_config.hpp>

namespace trustfly::planner {

PlannerConfig plannerConfigFromYaml(const YAML::Node& planner_node) {
  PlannerConfig c;
  ConfigReader r(planner_node, "planner");
  std::string mode = "trust_aware";
  r.readChoice("mode", &mode, {"trust_aware", "trust_unaware"});
  c.mode = mode == "trust_aware" ? PlannerMode::kTrustAware : PlannerMode::kTrustUnaware;
  r.read("max_operator_velocity_mps", &c.max_operator_velocity_mps, 0.0, 10.0);
  r.read("human_primitive_duration_s", &c.human_primitive_duration_s, 0.1, 10.0);
  r.read("brake_duration_min_s", &c.brake_duration_min_s, 0.1, 10.0);
  r.read("emergency_brake", &c.emergency_brake);
  r.read("brakeable_within_s", &c.brakeable_within_s, 0.0, 10.0);
  double ground_z_m = 0.0;
  r.read("ground_z_m", &ground_z_m, -100.0, 100.0);
  c.optimizer.ground_z_m = ground_z_m;
  c.safety.ground_z_m = ground_z_m;

  ConfigReader e = r.child("escape");
  e.read("speed_mps", &c.escape.speed_mps, 0.0, 1.0);
  e.read("max_start_speed_mps", &c.escape.max_start_speed_mps, 0.0, 1.0);
  e.read("min_forward_command_mps", &c.escape.min_forward_command_mps, 0.0, 5.0);
  e.finish();

  ConfigReader s = r.child("safety");
  s.read("vehicle_radius_m", &c.safety.vehicle_radius_m, 0.0, 2.0);
  s.read("safety_margin_m", &c.safety.safety_margin_m, 0.0, 2.0);
  s.read("min_altitude_m", &c.safety.min_altitude_m, -10.0, 100.0);
  s.read("max_altitude_m", &c.safety.max_altitude_m, -10.0, 100.0);
  s.read("max_velocity_mps", &c.safety.max_velocity_mps, 0.1, 50.0);
  s.read("max_acceleration_mps2", &c.safety.max_acceleration_mps2, 0.1, 100.0);
  s.read("max_jerk_mps3", &c.safety.max_jerk_mps3, 0.1, 1000.0);
  s.read("local_map_half_extent_xy_m", &c.safety.local_map_half_extent_xy_m, 0.5, 100.0);
  s.read("check_dt_s", &c.safety.check_dt_s, 0.001, 1.0);
  s.read("check_dynamics", &c.safety.check_dynamics);
  s.finish();

  ConfigReader t = r.child("tree");
  t.read("yaw_rate_min_radps", &c.tree.yaw_rate_min_radps, -10.0, 10.0);
  t.read("yaw_rate_max_radps", &c.tree.yaw_rate_max_radps, -10.0, 10.0);
  t.read("yaw_rate_count", &c.tree.yaw_rate_count, 1, 101);
  t.read("vertical_velocity_min_mps", &c.tree.vertical_velocity_min_mps, -5.0, 5.0);
  t.read("vertical_velocity_max_mps", &c.tree.vertical_velocity_max_mps, -5.0, 5.0);
  t.read("vertical_velocity_count", &c.tree.vertical_velocity_count, 1, 21);
  t.read("duration_min_s", &c.tree.duration_min_s, 0.01, 10.0);
  t.read("duration_max_s", &c.tree.duration_max_s, 0.01, 10.0);
  t.read("duration_count", &c.tree.duration_count, 1, 21);
  t.read("expansion_children", &c.tree.expansion_children, 1, 64);
  t.read("max_nodes", &c.tree.max_nodes, 2, 100000);
  t.read("max_depth", &c.tree.max_depth, 1, 32);
  t.read("expansion_range_m", &c.tree.expansion_range_m, 0.1, 100.0);
  t.finish();

  ConfigReader sel = r.child("selection");
  sel.read("current_trajectory_weight_per_m", &c.selection.current_trajectory_weight_per_m, 0.0,
           1e6);
  sel.read("human_primitive_weight_per_m", &c.selection.human_primitive_weight_per_m, 0.0, 1e6);
  sel.read("trust_weight", &c.selection.trust_weight, 0.0, 1e6);
  sel.read("frechet_dt_s", &c.selection.frechet_dt_s, 0.01, 1.0);
  sel.read("current_trajectory_horizon_s", &c.selection.current_trajectory_horizon_s, 0.0, 20.0);
  sel.read("max_trust_evaluations", &c.selection.max_trust_evaluations, 1, 100000);
  sel.read("trust_sample_dt_s", &c.selection.trust_sample_dt_s, 0.01, 1.0);
  sel.finish();

  ConfigReader o = r.child("optimizer");
  o.read("enabled", &c.optimizer.enabled);
  o.read("pieces_per_primitive", &c.optimizer.pieces_per_primitive, 1, 16);
  o.read("samples_per_piece", &c.optimizer.samples_per_piece, 1, 100);
  o.read("obstacle_threshold_m", &c.optimizer.obstacle_threshold_m, 0.0, 10.0);
  o.read("energy_weight", &c.optimizer.energy_weight, 0.0, 1e9);
  o.read("feasibility_weight", &c.optimizer.feasibility_weight, 0.0, 1e12);
  o.read("altitude_weight", &c.optimizer.altitude_weight, 0.0, 1e12);
  o.read("altitude_margin_m", &c.optimizer.altitude_margin_m, 0.0, 5.0);
  o.read("ground_threshold_m", &c.optimizer.ground_threshold_m, 0.0, 10.0);
  o.read("feasibility_fraction", &c.optimizer.feasibility_fraction, 0.1, 1.0);
  o.read("max_iterations", &c.optimizer.max_iterations, 1, 10000);
  o.read("memory", &c.optimizer.memory, 1, 64);
  o.read("gradient_tolerance", &c.optimizer.gradient_tolerance, 0.0, 1.0);
  o.finish();

  ConfigReader w = r.child("trust_weights");
  w.read("time_weight_base", &c.trust_weights.time_weight_base, 0.0, 1e12);
  w.read("time_weight_gain", &c.trust_weights.time_weight_gain, 0.0, 1e12);
  w.read("time_weight_slope", &c.trust_weights.time_weight_slope, 0.0, 1e6);
  w.read("obstacle_weight_base", &c.trust_weights.obstacle_weight_base, 0.0, 1e12);
  w.read("obstacle_weight_gain", &c.trust_weights.obstacle_weight_gain, 0.0, 1e12);
  w.read("obstacle_weight_slope", &c.trust_weights.obstacle_weight_slope, 0.0, 1e6);
  w.read("trust_low", &c.trust_weights.trust_low, 0.0, 10.0);
  w.read("trust_high", &c.trust_weights.trust_high, 0.0, 10.0);
  w.read("safety_distance_gain_m", &c.trust_weights.safety_distance_gain_m, 0.0, 5.0);
  w.finish();

  r.finish();
  validatePlannerConfig(c);
  return c;
}

PlannerConfig loadPlannerConfig(const std::string& path) {
  const YAML::Node root = loadYamlFile(path);
  ConfigReader top(root, "");
  if (!top.has("planner")) {
    throw ConfigError(path + ": missing section 'planner'");
  }
  return plannerConfigFromYaml(root["planner"]);
}

}  // namespace trustfly::planner
