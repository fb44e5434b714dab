#include "trustfly/operator/operator_config.hpp"
#include "trustfly/operator/synthetic_pilot.hpp"

#include <gtest/gtest.h>

namespace trustfly::op {
namespace {

std::string errorOf(const std::string& yaml) {
  try {
    ConfigReader reader(YAML::Load(yaml), "operator");
    loadOperatorConfig(reader);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(OperatorConfig, EmptySectionGivesDefaults) {
  ConfigReader reader(YAML::Node(), "operator");
  const OperatorConfig c = loadOperatorConfig(reader);
  EXPECT_DOUBLE_EQ(c.human.limits.max_forward_mps, 2.0);
  EXPECT_DOUBLE_EQ(c.human.silence_timeout_s, 0.5);
  EXPECT_DOUBLE_EQ(c.pilot.camera_range_m, 10.0);
  EXPECT_DOUBLE_EQ(c.pilot.trust.sample_period_s, 0.05);
}

TEST(OperatorConfig, ReadsNestedValues) {
  ConfigReader reader(YAML::Load("limits: {max_yaw_rate_radps: 0.8}\n"
                                 "cmd_vel: {silence_timeout_s: 1.5}\n"
                                 "keyboard: {forward_step_mps: 0.5}\n"
                                 "synthetic_pilot: {camera_range_m: 8, occlusion: false,\n"
                                 "  trust: {sampling: {window_samples: 10}}}\n"),
                      "operator");
  const OperatorConfig c = loadOperatorConfig(reader);
  EXPECT_DOUBLE_EQ(c.human.limits.max_yaw_rate_radps, 0.8);
  EXPECT_DOUBLE_EQ(c.keyboard.limits.max_yaw_rate_radps, 0.8);
  EXPECT_DOUBLE_EQ(c.human.silence_timeout_s, 1.5);
  EXPECT_DOUBLE_EQ(c.keyboard.forward_step_mps, 0.5);
  EXPECT_DOUBLE_EQ(c.pilot.camera_range_m, 8.0);
  EXPECT_FALSE(c.pilot.occlusion);
  EXPECT_EQ(c.pilot.trust.window_samples, 10);
}

TEST(OperatorConfig, ErrorsNameTheKey) {
  EXPECT_NE(errorOf("limits: {max_forward_mps: 3}").find("operator.limits.max_forward_mps"),
            std::string::npos);
  EXPECT_NE(
      errorOf("cmd_vel: {silence_timeout_ms: 500}").find("operator.cmd_vel.silence_timeout_ms"),
      std::string::npos);
  EXPECT_NE(errorOf("synthetic_pilot: {camera_range_m: -1}")
                .find("operator.synthetic_pilot.camera_range_m"),
            std::string::npos);
  EXPECT_NE(errorOf("bogus: 1").find("operator.bogus"), std::string::npos);
}

TEST(OperatorConfig, ReadsPilotStyleAndTrustCouplingAndNamesTheKeyOnErrors) {
  ConfigReader reader(YAML::Load("synthetic_pilot: {style: assistive, trust_coupling: 2.5}"),
                      "operator");
  const OperatorConfig c = loadOperatorConfig(reader);
  EXPECT_EQ(c.pilot.style, PilotStyle::kAssistive);
  EXPECT_DOUBLE_EQ(c.pilot.trust_coupling, 2.5);
  ConfigReader empty(YAML::Node(), "operator");
  const OperatorConfig d = loadOperatorConfig(empty);
  EXPECT_EQ(d.pilot.style, PilotStyle::kGapChoosing);
  EXPECT_EQ(d.pilot.trust_coupling, 1.0);

  const std::string coupling = errorOf("synthetic_pilot: {trust_coupling: -1}");
  EXPECT_NE(coupling.find("operator.synthetic_pilot.trust_coupling"), std::string::npos)
      << coupling;
  const std::string style = errorOf("synthetic_pilot: {style: zigzag}");
  EXPECT_NE(style.find("operator.synthetic_pilot.style"), std::string::npos) << style;
  EXPECT_NE(style.find("zigzag"), std::string::npos) << style;
}

}  // namespace
}  // namespace trustfly::op
