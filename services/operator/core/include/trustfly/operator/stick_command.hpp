// The operator command u_h = (v_x, omega, v_z) in the level (yaw) frame (SPEC 3.5), its limits and
// the sanitising every input source goes through (SPEC 6: non-finite input is rejected,
// out-of-range input is clamped, never propagated).
#pragma once

#include <cstdint>
#include <string>

namespace trustfly::op {

struct StickCommand {
  double forward_mps{0.0};     // v_x, level frame, forward along the vehicle's yaw
  double yaw_rate_radps{0.0};  // omega, positive = turn left (counter-clockwise seen from above)
  double vertical_mps{0.0};    // v_z, world up

  bool isFinite() const;
  bool operator==(const StickCommand& other) const;
  bool operator!=(const StickCommand& other) const { return !(*this == other); }
};

// The stick at rest: no forward speed, no turn, no climb.
inline StickCommand centredStick() { return StickCommand{}; }

struct CommandLimits {
  double min_forward_mps{0.0};  // the planner's primitives fly forward only
  double max_forward_mps{2.0};  // paper sec. 6.1: maximum operator linear velocity
  double max_yaw_rate_radps{1.0};
  double max_vertical_mps{0.75};
};

// Per-axis dead band of the held command: a change smaller than this on every axis is not a new
// stick deflection (not an input).
struct StickDeadBand {
  double forward_mps{0.1};
  double yaw_rate_radps{0.05};
  double vertical_mps{0.05};
};

enum class SanitizeResult { kAccepted, kClamped, kRejectedNonFinite };

// Clamps `raw` into `limits` and writes it to *out. Non-finite input leaves *out untouched and
// returns kRejectedNonFinite. Never throws.
SanitizeResult sanitizeCommand(const StickCommand& raw, const CommandLimits& limits,
                               StickCommand* out);

// Where an operator input came from (carried in OperatorInput.source; kJoystick has no
// OperatorInput constant yet and goes on the wire as kKeyboard, another human device at this
// machine: trustfly-operator's publish() says so).
enum class InputSource : std::uint8_t {
  kSynthetic = 0,
  kKeyboard = 1,
  kRos2CmdVel = 2,
  kJoystick = 3,
};
const char* toString(InputSource source);

// "v_x=+1.50 m/s  w=-0.25 rad/s  v_z=+0.00 m/s": one fixed-width line for logs and the demo.
std::string formatCommand(const StickCommand& command);

}  // namespace trustfly::op
