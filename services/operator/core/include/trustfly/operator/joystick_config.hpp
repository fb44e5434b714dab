// Settings of the joystick pilot (services/operator/config/joystick.yaml) and their loader (via
// ConfigReader: unknown, ill-typed and out-of-range keys throw ConfigError naming the key).
// Layout, every key optional (defaults = the struct's defaults = the shipped file):
//   joystick:
//     axes:
//       forward: {axis, inverted}   # axis: an SDL GameController axis name (leftx, lefty, rightx,
//       yaw:     {axis, inverted}   #       righty, lefttrigger, righttrigger)
//       climb:   {axis, inverted}
//     buttons: {deadman, turbo}     # SDL GameController button names (a, b, x, y, back, guide,
//                                   # start, leftstick, rightstick, leftshoulder, rightshoulder,
//                                   # dpup, dpdown, dpleft, dpright, misc1, paddle1..4,
//                                   # touchpad); turbo may be "none"
//     dead_zone_fraction, max_forward_mps, turbo_forward_scale, max_yaw_rate_radps,
//     max_vertical_mps
// The names are the layout of a standard (Xbox-style) controller, whatever the device: SDL's
// controller mapping translates the device's own axes and buttons to them.
#pragma once

#include <string>

#include "trustfly/common/config.hpp"

namespace trustfly::op {

struct JoystickAxisConfig {
  std::string axis;       // SDL GameController axis name
  bool inverted{false};   // true: the axis' positive direction commands the negative one
};

struct JoystickConfig {
  // Mode 2 (the usual drone layout) on an Xbox-layout pad. SDL reports a stick pushed away
  // from the pilot as negative y and a stick pushed right as positive x; omega > 0 turns left.
  JoystickAxisConfig forward{"righty", true};  // right stick pushed away: forward
  JoystickAxisConfig yaw{"leftx", true};       // left stick right: turn right (omega < 0)
  JoystickAxisConfig climb{"lefty", true};     // left stick pushed away: climb
  std::string deadman_button{"leftshoulder"};  // LB: no command unless held
  std::string turbo_button{"rightshoulder"};   // RB: forward speed x turbo_forward_scale; "none"
  // Fraction of full deflection around the centre read as zero; outside it the axis is rescaled
  // so the command rises continuously from zero at the dead zone's edge to full at full travel.
  double dead_zone_fraction{0.15};
  double max_forward_mps{1.0};      // full forward deflection without turbo
  double turbo_forward_scale{2.0};  // forward speed factor while turbo is held
  double max_yaw_rate_radps{1.0};   // full yaw deflection
  double max_vertical_mps{0.5};     // full climb deflection
};

// Throws ConfigError naming the key (prefix `path`, e.g. "joystick") when an axis or button name
// is unknown, two command axes share one controller axis, the deadman is "none" or equals the
// turbo button, or a number is out of range.
void validateJoystickConfig(const JoystickConfig& config, const std::string& path = "joystick");

// `reader` is positioned at the `joystick:` section. Throws ConfigError.
JoystickConfig loadJoystickConfig(ConfigReader& reader);
// Reads the `joystick:` section of a YAML file, which must be there (other top-level sections
// are ignored). Throws ConfigError naming the file or the key.
JoystickConfig loadJoystickConfigFile(const std::string& path);

}  // namespace trustfly::op
