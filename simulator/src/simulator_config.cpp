// The simulator's one config loader (STYLE: the only place the simulator reads YAML).
#include "trustfly/common/config.hpp"
#include "trustfly/simulator/simulator.hpp"

#include <limits>

namespace trustfly::simulator {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void readVector3(ConfigReader& reader, const std::string& key, Eigen::Vector3d* value,
                 double min = -kInf, double max = kInf) {
  if (!reader.has(key)) return;
  std::vector<double> v;
  reader.read(key, &v);
  if (v.size() != 3) {
    throw ConfigError(reader.fullKey(key) + ": expected a list of 3 numbers, got " +
                      std::to_string(v.size()));
  }
  for (size_t i = 0; i < 3; ++i) {
    if (v[i] < min || v[i] > max) {
      throw ConfigError(reader.fullKey(key) + "[" + std::to_string(i) + "]: value " +
                        std::to_string(v[i]) + " is out of range [" + std::to_string(min) + ", " +
                        std::to_string(max) + "]");
    }
  }
  *value = Eigen::Vector3d(v[0], v[1], v[2]);
}

void readQuadrotor(ConfigReader r, QuadrotorParams* q) {
  r.read("mass_kg", &q->mass_kg, 0.05, 50.0);
  readVector3(r, "inertia_kgm2", &q->inertia_kgm2, 1e-6, 10.0);
  r.read("arm_length_m", &q->arm_length_m, 0.02, 2.0);
  r.read("thrust_coeff_n_per_radps2", &q->thrust_coeff, 1e-10, 1e-2);
  r.read("torque_coeff_nm_per_radps2", &q->torque_coeff, 1e-12, 1e-3);
  r.read("motor_time_constant_s", &q->motor_time_constant_s, 1e-3, 1.0);
  r.read("min_rotor_speed_radps", &q->min_rotor_speed_radps, 0.0, 1e5);
  r.read("max_rotor_speed_radps", &q->max_rotor_speed_radps, 1.0, 1e5);
  r.read("linear_drag_nspm", &q->linear_drag_nspm, 0.0, 100.0);
  r.read("body_radius_m", &q->body_radius_m, 0.01, 2.0);
  r.read("gravity_mps2", &q->gravity_mps2, 0.0, 100.0);
  r.finish();
  if (q->min_rotor_speed_radps >= q->max_rotor_speed_radps) {
    throw ConfigError(r.fullKey("min_rotor_speed_radps") + ": must be below max_rotor_speed_radps");
  }
  if (q->hoverRotorSpeed() >= q->max_rotor_speed_radps) {
    throw ConfigError(r.fullKey("max_rotor_speed_radps") +
                      ": the vehicle cannot hover (hover speed " +
                      std::to_string(q->hoverRotorSpeed()) + " rad/s)");
  }
}

void readController(ConfigReader r, ControllerConfig* c) {
  r.read("position_gain_per_s2", &c->position_gain_per_s2, 0.0, 1e4);
  r.read("velocity_gain_per_s", &c->velocity_gain_per_s, 0.0, 1e3);
  r.read("attitude_gain_per_s2", &c->attitude_gain_per_s2, 0.0, 1e6);
  r.read("rate_gain_per_s", &c->rate_gain_per_s, 0.0, 1e4);
  r.read("yaw_gain_per_s2", &c->yaw_gain_per_s2, 0.0, 1e6);
  r.read("yaw_rate_gain_per_s", &c->yaw_rate_gain_per_s, 0.0, 1e4);
  r.read("yaw_follow_min_speed_mps", &c->yaw_follow_min_speed_mps, 0.0, 10.0);
  r.read("hover_yaw_follows_operator", &c->hover_yaw_follows_operator);
  r.read("max_tilt_rad", &c->max_tilt_rad, 0.05, 1.5);
  r.read("drag_feedforward", &c->drag_feedforward);
  r.finish();
}

void readFailsafe(ConfigReader r, FollowerConfig* f) {
  r.read("brake_max_deceleration_mps2", &f->brake_max_deceleration_mps2, 0.1, 20.0);
  r.read("brake_max_jerk_mps3", &f->brake_max_jerk_mps3, 0.1, 500.0);
  r.read("brake_velocity_gain_per_s", &f->brake_velocity_gain_per_s, 0.1, 50.0);
  r.read("brake_acceleration_gain_per_s", &f->brake_acceleration_gain_per_s, 0.1, 200.0);
  r.read("settle_speed_mps", &f->settle_speed_mps, 0.0, 1.0);
  r.read("settle_acceleration_mps2", &f->settle_acceleration_mps2, 0.0, 5.0);
  r.finish();
}

void readDepthSensor(ConfigReader r, DepthSensorConfig* d) {
  r.read("horizontal_fov_deg", &d->horizontal_fov_deg, 1.0, 170.0);
  r.read("vertical_fov_deg", &d->vertical_fov_deg, 1.0, 170.0);
  r.read("width_px", &d->width_px, 1, 4096);
  r.read("height_px", &d->height_px, 1, 4096);
  r.read("max_range_m", &d->max_range_m, 0.1, 1000.0);
  r.read("rate_hz", &d->rate_hz, 0.1, 1000.0);
  r.read("noise_stddev_m", &d->noise_stddev_m, 0.0, 1.0);
  int seed = static_cast<int>(d->noise_seed);
  r.read("noise_seed", &seed, 0);
  d->noise_seed = static_cast<std::uint64_t>(seed);
  readVector3(r, "offset_m", &d->offset_B, -2.0, 2.0);
  r.read("follow_body_tilt", &d->follow_body_tilt);
  r.finish();
}

}  // namespace

SimulatorConfig parseSimulatorConfig(const YAML::Node& root_node) {
  ConfigReader root(root_node, "");
  SimulatorConfig config;
  ConfigReader r = root.child("simulator");
  r.read("physics_rate_hz", &config.physics_rate_hz, 500.0, 100000.0);
  readVector3(r, "start_position_m", &config.start_position_W, -1e4, 1e4);
  r.read("start_yaw_rad", &config.start_yaw_rad, -10.0, 10.0);
  r.read("check_ground_contact", &config.check_ground_contact);
  readQuadrotor(r.child("quadrotor"), &config.quadrotor);
  readController(r.child("controller"), &config.controller);
  readFailsafe(r.child("failsafe"), &config.failsafe);
  readDepthSensor(r.child("depth_sensor"), &config.depth_sensor);
  r.finish();
  root.finish();
  return config;
}

SimulatorConfig loadSimulatorConfig(const std::string& yaml_path) {
  return parseSimulatorConfig(loadYamlFile(yaml_path));
}

}  // namespace trustfly::simulator
