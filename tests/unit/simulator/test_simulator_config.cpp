#include "trustfly/common/config.hpp"
#include "trustfly/simulator/simulator.hpp"

#include <gtest/gtest.h>

#include <string>

namespace trustfly::simulator {
namespace {

std::string errorOf(const std::string& yaml) {
  try {
    parseSimulatorConfig(YAML::Load(yaml));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(SimConfig, DefaultFileLoadsAndMatchesTheHeaderDefaults) {
  // GIVEN the shipped simulator.yaml, THEN it parses and equals the struct defaults
  const SimulatorConfig file = loadSimulatorConfig(TRUSTFLY_SIMULATOR_DEFAULT_CONFIG);
  const SimulatorConfig def;
  EXPECT_EQ(file.physics_rate_hz, def.physics_rate_hz);
  EXPECT_EQ(file.start_position_W, def.start_position_W);
  EXPECT_EQ(file.quadrotor.mass_kg, def.quadrotor.mass_kg);
  EXPECT_EQ(file.quadrotor.inertia_kgm2, def.quadrotor.inertia_kgm2);
  EXPECT_EQ(file.quadrotor.thrust_coeff, def.quadrotor.thrust_coeff);
  EXPECT_EQ(file.quadrotor.torque_coeff, def.quadrotor.torque_coeff);
  EXPECT_EQ(file.quadrotor.body_radius_m, def.quadrotor.body_radius_m);
  EXPECT_EQ(file.controller.position_gain_per_s2, def.controller.position_gain_per_s2);
  EXPECT_EQ(file.controller.yaw_gain_per_s2, def.controller.yaw_gain_per_s2);
  EXPECT_EQ(file.failsafe.brake_max_deceleration_mps2, def.failsafe.brake_max_deceleration_mps2);
  EXPECT_EQ(file.depth_sensor.width_px, def.depth_sensor.width_px);
  EXPECT_EQ(file.depth_sensor.offset_B, def.depth_sensor.offset_B);
  EXPECT_EQ(file.depth_sensor.noise_stddev_m, def.depth_sensor.noise_stddev_m);
}

TEST(SimConfig, UnknownKeyIsAnErrorNamingIt) {
  const std::string e = errorOf("simulator:\n  quadrotor:\n    mass_kgg: 1.0\n");
  EXPECT_NE(e.find("simulator.quadrotor.mass_kgg"), std::string::npos) << e;
  const std::string top = errorOf("simulatr:\n  physics_rate_hz: 1000\n");
  EXPECT_NE(top.find("simulatr"), std::string::npos) << top;
}

TEST(SimConfig, OutOfRangeValueIsAnErrorNamingTheKey) {
  const std::string rate = errorOf("simulator:\n  physics_rate_hz: 200\n");
  EXPECT_NE(rate.find("simulator.physics_rate_hz"), std::string::npos) << rate;
  const std::string noise = errorOf("simulator:\n  depth_sensor:\n    noise_stddev_m: -0.1\n");
  EXPECT_NE(noise.find("simulator.depth_sensor.noise_stddev_m"), std::string::npos) << noise;
  const std::string vec = errorOf("simulator:\n  quadrotor:\n    inertia_kgm2: [0.01, 0.01]\n");
  EXPECT_NE(vec.find("simulator.quadrotor.inertia_kgm2"), std::string::npos) << vec;
  const std::string hover = errorOf("simulator:\n  quadrotor:\n    mass_kg: 5.0\n");  // T/W < 1
  EXPECT_NE(hover.find("max_rotor_speed_radps"), std::string::npos) << hover;
  const std::string type = errorOf("simulator:\n  controller:\n    drag_feedforward: maybe\n");
  EXPECT_NE(type.find("simulator.controller.drag_feedforward"), std::string::npos) << type;
}

TEST(SimConfig, ValuesAreApplied) {
  const SimulatorConfig c = parseSimulatorConfig(
      YAML::Load("simulator:\n  physics_rate_hz: 500\n  start_position_m: [2.0, 1.0, 1.5]\n"
                 "  depth_sensor:\n    width_px: 64\n    follow_body_tilt: true\n"));
  EXPECT_EQ(c.physics_rate_hz, 500.0);
  EXPECT_EQ(c.start_position_W, Eigen::Vector3d(2.0, 1.0, 1.5));
  EXPECT_EQ(c.depth_sensor.width_px, 64);
  EXPECT_TRUE(c.depth_sensor.follow_body_tilt);
  // AND a missing file is a ConfigError too
  EXPECT_THROW(loadSimulatorConfig("/nonexistent/simulator.yaml"), ConfigError);
}

}  // namespace
}  // namespace trustfly::simulator
