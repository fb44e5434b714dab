#include "trustfly/operator/joystick_config.hpp"

#include <SDL.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace trustfly::op {

namespace {

// SDL's own names (SDL_GameControllerGetStringForAxis/Button): the strings of its mapping
// format. Looked up, not parsed: SDL's parsers also accept case variants and +/- prefixes.
std::vector<std::string> axisNames() {
  std::vector<std::string> names;
  for (int a = 0; a < SDL_CONTROLLER_AXIS_MAX; ++a) {
    if (const char* n = SDL_GameControllerGetStringForAxis(static_cast<SDL_GameControllerAxis>(a))) {
      names.emplace_back(n);
    }
  }
  return names;
}

std::vector<std::string> buttonNames() {
  std::vector<std::string> names;
  for (int b = 0; b < SDL_CONTROLLER_BUTTON_MAX; ++b) {
    if (const char* n =
            SDL_GameControllerGetStringForButton(static_cast<SDL_GameControllerButton>(b))) {
      names.emplace_back(n);
    }
  }
  return names;
}

std::string listOf(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& n : names) {
    list += (list.empty() ? "" : ", ") + n;
  }
  return list;
}

bool contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

void checkName(const std::string& key, const std::string& value,
               const std::vector<std::string>& allowed) {
  if (!contains(allowed, value)) {
    throw ConfigError(key + ": '" + value + "' is not one of {" + listOf(allowed) + "}");
  }
}

void checkRange(const std::string& key, double value, double min, double max) {
  if (!(std::isfinite(value) && value >= min && value <= max)) {
    std::ostringstream s;
    s << key << ": value " << value << " is out of range [" << min << ", " << max << "]";
    throw ConfigError(s.str());
  }
}

// The numeric keys with their ranges, read and validated from this one table. operator.yaml's
// limits clamp the command afterwards; these bound the mapping itself.
struct NumberKey {
  const char* key;
  double JoystickConfig::*field;
  double min, max;
};
const NumberKey kNumberKeys[] = {
    {"dead_zone_fraction", &JoystickConfig::dead_zone_fraction, 0.0, 0.9},
    {"max_forward_mps", &JoystickConfig::max_forward_mps, 0.0, 2.0},
    {"turbo_forward_scale", &JoystickConfig::turbo_forward_scale, 1.0, 10.0},
    {"max_yaw_rate_radps", &JoystickConfig::max_yaw_rate_radps, 0.0, 3.0},
    {"max_vertical_mps", &JoystickConfig::max_vertical_mps, 0.0, 2.0},
};

void readAxis(ConfigReader reader, JoystickAxisConfig* axis, const std::vector<std::string>& names) {
  reader.readChoice("axis", &axis->axis, names);
  reader.read("inverted", &axis->inverted);
  reader.finish();
}

using KeyName = std::function<std::string(const std::string&)>;  // "axes.yaw.axis" -> full key

// Every rule of the section, on the values after reading (a constructed config is checked the
// same way as a loaded one).
void validate(const JoystickConfig& c, const KeyName& key) {
  const std::vector<std::string> axis_names = axisNames();
  checkName(key("axes.forward.axis"), c.forward.axis, axis_names);
  checkName(key("axes.yaw.axis"), c.yaw.axis, axis_names);
  checkName(key("axes.climb.axis"), c.climb.axis, axis_names);
  // One controller axis driving two command axes would couple them (push forward, climb too).
  if (c.yaw.axis == c.forward.axis) {
    throw ConfigError(key("axes.yaw.axis") + ": '" + c.yaw.axis + "' is already the forward axis");
  }
  if (c.climb.axis == c.forward.axis || c.climb.axis == c.yaw.axis) {
    throw ConfigError(key("axes.climb.axis") + ": '" + c.climb.axis + "' is already the " +
                      (c.climb.axis == c.forward.axis ? "forward" : "yaw") + " axis");
  }
  const std::vector<std::string> button_names = buttonNames();
  checkName(key("buttons.deadman"), c.deadman_button, button_names);
  std::vector<std::string> turbo_names = button_names;
  turbo_names.emplace_back("none");
  checkName(key("buttons.turbo"), c.turbo_button, turbo_names);
  if (c.turbo_button == c.deadman_button) {
    throw ConfigError(key("buttons.turbo") + ": '" + c.turbo_button +
                      "' is already the deadman button");
  }
  for (const NumberKey& n : kNumberKeys) {
    checkRange(key(n.key), c.*n.field, n.min, n.max);
  }
}

}  // namespace

void validateJoystickConfig(const JoystickConfig& c, const std::string& path) {
  validate(c, [&](const std::string& k) { return path.empty() ? k : path + "." + k; });
}

JoystickConfig loadJoystickConfig(ConfigReader& reader) {
  JoystickConfig c;
  {
    const std::vector<std::string> names = axisNames();
    ConfigReader axes = reader.child("axes");
    readAxis(axes.child("forward"), &c.forward, names);
    readAxis(axes.child("yaw"), &c.yaw, names);
    readAxis(axes.child("climb"), &c.climb, names);
    axes.finish();
  }
  {
    ConfigReader buttons = reader.child("buttons");
    std::vector<std::string> names = buttonNames();
    buttons.readChoice("deadman", &c.deadman_button, names);
    names.emplace_back("none");
    buttons.readChoice("turbo", &c.turbo_button, names);
    buttons.finish();
  }
  for (const NumberKey& n : kNumberKeys) {
    reader.read(n.key, &(c.*n.field), n.min, n.max);
  }
  reader.finish();
  // The rules between keys (distinct axes, deadman != turbo).
  validate(c, [&](const std::string& k) { return reader.fullKey(k); });
  return c;
}

JoystickConfig loadJoystickConfigFile(const std::string& path) {
  const YAML::Node root = loadYamlFile(path);
  if (!root || !root.IsMap() || !root["joystick"]) {
    throw ConfigError(path + ": joystick: required section is missing");
  }
  ConfigReader reader(root["joystick"], "joystick");
  return loadJoystickConfig(reader);
}

}  // namespace trustfly::op
