// YAML loader of the operator service's settings (one loader per component, via ConfigReader:
// unknown, ill-typed and out-of-range keys throw ConfigError naming the key). Layout, all
// sections optional (defaults = the structs' defaults):
//   operator:
//     limits: {min_forward_mps, max_forward_mps, max_yaw_rate_radps, max_vertical_mps}
//     dead_band: {forward_mps, yaw_rate_radps, vertical_mps}       # human sources
//     cmd_vel: {silence_timeout_s}
//     keyboard: {forward_step_mps, yaw_rate_step_radps, vertical_step_mps,
//                min_step_scale, max_step_scale}
//     synthetic_pilot: {profiles_file, style: gap|assistive, limits: {...},
//                       camera_horizontal_fov_rad, ..., trust_coupling, nominal_trust, ...,
//                       trust: {<trustfly::trust `trust:` section>}}
// The synthetic pilot's human.* trust parameters always come from its profile.
#pragma once

#include <string>

#include "trustfly/common/config.hpp"
#include "trustfly/operator/cmd_vel_input.hpp"
#include "trustfly/operator/keyboard_teleop.hpp"
#include "trustfly/operator/synthetic_pilot.hpp"

namespace trustfly::op {

struct OperatorConfig {
  HumanInputChannel::Config human;  // limits, dead band, silence timeout (keyboard and /cmd_vel)
  KeyboardTeleopConfig keyboard;    // keyboard.limits = human.limits
  PilotConfig pilot;
  std::string profiles_file{"services/operator/config/pilots.yaml"};
};

// `reader` is positioned at the `operator:` section. Throws ConfigError.
OperatorConfig loadOperatorConfig(ConfigReader& reader);
// Reads the `operator:` section of a YAML file (other top-level sections are ignored).
OperatorConfig loadOperatorConfigFile(const std::string& path);

}  // namespace trustfly::op
