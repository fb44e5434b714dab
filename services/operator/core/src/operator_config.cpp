#include "trustfly/operator/operator_config.hpp"

#include <string>

namespace trustfly::op {

namespace {

void readLimits(ConfigReader reader, CommandLimits* limits) {
  reader.read("min_forward_mps", &limits->min_forward_mps, 0.0, 2.0);
  reader.read("max_forward_mps", &limits->max_forward_mps, 0.0, 2.0);  // SPEC 3.5: v_x <= 2
  reader.read("max_yaw_rate_radps", &limits->max_yaw_rate_radps, 0.0, 3.0);
  reader.read("max_vertical_mps", &limits->max_vertical_mps, 0.0, 2.0);
  reader.finish();
  if (limits->min_forward_mps > limits->max_forward_mps) {
    throw ConfigError(reader.fullKey("min_forward_mps") + ": exceeds max_forward_mps");
  }
}

void readDeadBand(ConfigReader reader, StickDeadBand* band) {
  reader.read("forward_mps", &band->forward_mps, 0.0, 1.0);
  reader.read("yaw_rate_radps", &band->yaw_rate_radps, 0.0, 1.0);
  reader.read("vertical_mps", &band->vertical_mps, 0.0, 1.0);
  reader.finish();
}

void readPilot(ConfigReader reader, PilotConfig* c, std::string* profiles_file) {
  reader.read("profiles_file", profiles_file);
  std::string style = toString(c->style);
  reader.readChoice("style", &style, {"gap", "assistive"});
  c->style = parsePilotStyle(style);
  readLimits(reader.child("limits"), &c->limits);
  reader.read("camera_horizontal_fov_rad", &c->camera_horizontal_fov_rad, 0.1, 3.1);
  reader.read("camera_range_m", &c->camera_range_m, 1.0, 100.0);
  reader.read("occlusion", &c->occlusion);
  reader.read("memory_s", &c->memory_s, 0.0, 30.0);
  reader.read("memory_range_m", &c->memory_range_m, 0.0, 20.0);
  reader.read("path_step_m", &c->path_step_m, 0.01, 2.0);
  reader.read("vehicle_radius_m", &c->vehicle_radius_m, 0.0, 2.0);
  reader.read("heading_search_rad", &c->heading_search_rad, 0.1, 3.1);
  reader.read("heading_candidates", &c->heading_candidates, 2, 721);
  reader.read("unseen_free_m", &c->unseen_free_m, 0.0, 100.0);
  reader.read("goal_weight", &c->goal_weight, 0.0, 10.0);
  reader.read("keep_weight", &c->keep_weight, 0.0, 10.0);
  reader.read("switch_margin", &c->switch_margin, 0.0, 10.0);
  reader.read("centre_pull_radpm", &c->centre_pull_radpm, 0.0, 1.0);
  reader.read("edge_margin_m", &c->edge_margin_m, 0.0, 10.0);
  reader.read("settle_time_s", &c->settle_time_s, 0.0, 10.0);
  reader.read("blocked_half_width_rad", &c->blocked_half_width_rad, 0.0, 3.2);
  reader.read("blocked_memory_s", &c->blocked_memory_s, 0.0, 600.0);
  reader.read("risk_release_factor", &c->risk_release_factor, 1.0, 10.0);
  reader.read("vertical_gain_per_s", &c->vertical_gain_per_s, 0.0, 10.0);
  reader.read("delay_compensation", &c->delay_compensation, 0.0, 1.0);
  reader.read("yaw_rate_window_s", &c->yaw_rate_window_s, 0.01, 2.0);
  reader.read("turn_commit_rad", &c->turn_commit_rad, 0.0, 3.1);
  reader.read("trust_coupling", &c->trust_coupling, 0.0, 10.0);
  reader.read("nominal_trust", &c->nominal_trust, 0.01, 10.0);
  reader.read("min_tolerance_scale", &c->min_tolerance_scale, 0.01, 1.0);
  reader.read("max_tolerance_scale", &c->max_tolerance_scale, 1.0, 10.0);
  reader.read("delay_line_capacity", &c->delay_line_capacity, 2, 100000);
  ConfigReader trust_reader = reader.child("trust");
  c->trust = trust::loadTrustConfig(trust_reader);
  reader.finish();
}

}  // namespace

OperatorConfig loadOperatorConfig(ConfigReader& reader) {
  OperatorConfig c;
  readLimits(reader.child("limits"), &c.human.limits);
  readDeadBand(reader.child("dead_band"), &c.human.dead_band);
  {
    ConfigReader r = reader.child("cmd_vel");
    r.read("silence_timeout_s", &c.human.silence_timeout_s, 0.01, 60.0);
    r.finish();
  }
  {
    ConfigReader r = reader.child("keyboard");
    r.read("forward_step_mps", &c.keyboard.forward_step_mps, 0.01, 2.0);
    r.read("yaw_rate_step_radps", &c.keyboard.yaw_rate_step_radps, 0.01, 3.0);
    r.read("vertical_step_mps", &c.keyboard.vertical_step_mps, 0.01, 2.0);
    r.read("min_step_scale", &c.keyboard.min_step_scale, 0.01, 1.0);
    r.read("max_step_scale", &c.keyboard.max_step_scale, 1.0, 100.0);
    r.finish();
  }
  c.keyboard.limits = c.human.limits;
  readPilot(reader.child("synthetic_pilot"), &c.pilot, &c.profiles_file);
  reader.finish();
  return c;
}

OperatorConfig loadOperatorConfigFile(const std::string& path) {
  const YAML::Node root = loadYamlFile(path);
  ConfigReader reader(root && root.IsMap() && root["operator"] ? root["operator"] : YAML::Node(),
                      "operator");
  return loadOperatorConfig(reader);
}

}  // namespace trustfly::op
