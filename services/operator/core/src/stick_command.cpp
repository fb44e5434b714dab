#include "trustfly/operator/stick_command.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace trustfly::op {

bool StickCommand::isFinite() const {
  return std::isfinite(forward_mps) && std::isfinite(yaw_rate_radps) && std::isfinite(vertical_mps);
}

bool StickCommand::operator==(const StickCommand& other) const {
  return forward_mps == other.forward_mps && yaw_rate_radps == other.yaw_rate_radps &&
         vertical_mps == other.vertical_mps;
}

SanitizeResult sanitizeCommand(const StickCommand& raw, const CommandLimits& limits,
                               StickCommand* out) {
  if (!raw.isFinite()) {
    return SanitizeResult::kRejectedNonFinite;
  }
  StickCommand clamped;
  clamped.forward_mps = std::clamp(raw.forward_mps, limits.min_forward_mps, limits.max_forward_mps);
  clamped.yaw_rate_radps =
      std::clamp(raw.yaw_rate_radps, -limits.max_yaw_rate_radps, limits.max_yaw_rate_radps);
  clamped.vertical_mps =
      std::clamp(raw.vertical_mps, -limits.max_vertical_mps, limits.max_vertical_mps);
  *out = clamped;
  return clamped == raw ? SanitizeResult::kAccepted : SanitizeResult::kClamped;
}

const char* toString(InputSource source) {
  switch (source) {
    case InputSource::kSynthetic:
      return "synthetic";
    case InputSource::kKeyboard:
      return "keyboard";
    case InputSource::kRos2CmdVel:
      return "ros2";
    case InputSource::kJoystick:
      return "joystick";
  }
  return "unknown";
}

std::string formatCommand(const StickCommand& command) {
  char line[96];
  // +0.0 instead of -0.0 so equal commands print equally.
  auto tidy = [](double v) { return v == 0.0 ? 0.0 : v; };
  std::snprintf(line, sizeof(line), "v_x=%+.2f m/s  w=%+.2f rad/s  v_z=%+.2f m/s",
                tidy(command.forward_mps), tidy(command.yaw_rate_radps),
                tidy(command.vertical_mps));
  return line;
}

}  // namespace trustfly::op
