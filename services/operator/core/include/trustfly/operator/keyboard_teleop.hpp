// Terminal keyboard teleop core: byte stream -> keys -> command state machine.
// A terminal reports key presses only (no releases, autorepeat at the terminal's rate), so the
// command is latched: each press steps one axis and the command stays until changed, like
// teleop_twist_keyboard. Works over SSH because it only reads bytes from a tty.
#pragma once

#include <cstddef>
#include <string>

#include "trustfly/operator/stick_command.hpp"

namespace trustfly::op {

enum class Key {
  kNone,
  kForward,     // Up arrow, w
  kBackward,    // Down arrow, s
  kTurnLeft,    // Left arrow, a
  kTurnRight,   // Right arrow, d
  kClimb,       // r, Page Up
  kDescend,     // f, Page Down
  kStepUp,      // + or =  (larger speed steps)
  kStepDown,    // -       (smaller speed steps)
  kStop,        // space   (all axes to zero)
  kCentreTurn,  // c       (yaw rate and vertical speed to zero, keep forward speed)
  kQuit,        // q, Q, Ctrl-C, Ctrl-D
  kUnknown,
};
const char* toString(Key key);

// Incremental decoder of the bytes a terminal sends: plain keys, CSI/SS3 arrow sequences
// (ESC [ A, ESC O A), Page Up/Down (ESC [ 5 ~, ESC [ 6 ~). Sequences may arrive split across
// reads; an unfinished escape is kept until the next byte.
class KeyDecoder {
 public:
  // Feeds one byte; returns the completed key or kNone while a sequence is incomplete.
  Key feed(unsigned char byte);
  // A lone ESC with nothing after it (call after a read timeout) is discarded.
  void flush() { state_ = State::kIdle; }

 private:
  enum class State { kIdle, kEscape, kCsi, kCsiParam, kSs3 };
  State state_{State::kIdle};
  char param_{0};
};

struct KeyboardTeleopConfig {
  CommandLimits limits;
  double forward_step_mps{0.25};
  double yaw_rate_step_radps{0.25};
  double vertical_step_mps{0.25};
  double min_step_scale{0.5};  // kStepDown/kStepUp halve/double the steps within these bounds
  double max_step_scale{2.0};
};

class KeyboardTeleop {
 public:
  using Config = KeyboardTeleopConfig;

  explicit KeyboardTeleop(const Config& config = Config{});

  // Applies one key. Returns true when the command changed.
  bool apply(Key key);
  const StickCommand& command() const { return command_; }
  double stepScale() const { return step_scale_; }
  bool quitRequested() const { return quit_; }

 private:
  Config config_;
  StickCommand command_;
  double step_scale_{1.0};
  bool quit_{false};
};

// The on-screen legend printed by the keyboard teleop (plain ASCII, fits 80 columns).
std::string keyboardLegend(const KeyboardTeleop::Config& config);

}  // namespace trustfly::op
