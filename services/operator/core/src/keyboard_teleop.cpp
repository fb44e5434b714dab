#include "trustfly/operator/keyboard_teleop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace trustfly::op {

const char* toString(Key key) {
  switch (key) {
    case Key::kNone:
      return "none";
    case Key::kForward:
      return "forward";
    case Key::kBackward:
      return "backward";
    case Key::kTurnLeft:
      return "turn_left";
    case Key::kTurnRight:
      return "turn_right";
    case Key::kClimb:
      return "climb";
    case Key::kDescend:
      return "descend";
    case Key::kStepUp:
      return "step_up";
    case Key::kStepDown:
      return "step_down";
    case Key::kStop:
      return "stop";
    case Key::kCentreTurn:
      return "centre_turn";
    case Key::kQuit:
      return "quit";
    case Key::kUnknown:
      return "unknown";
  }
  return "unknown";
}

namespace {

Key plainKey(unsigned char byte) {
  switch (byte) {
    case 'w':
    case 'W':
      return Key::kForward;
    case 's':
    case 'S':
      return Key::kBackward;
    case 'a':
    case 'A':
      return Key::kTurnLeft;
    case 'd':
    case 'D':
      return Key::kTurnRight;
    case 'r':
    case 'R':
      return Key::kClimb;
    case 'f':
    case 'F':
      return Key::kDescend;
    case '+':
    case '=':
      return Key::kStepUp;
    case '-':
    case '_':
      return Key::kStepDown;
    case ' ':
      return Key::kStop;
    case 'c':
    case 'C':
      return Key::kCentreTurn;
    case 'q':
    case 'Q':
    case 0x03 /* Ctrl-C */:
    case 0x04 /* Ctrl-D */:
      return Key::kQuit;
    default:
      return Key::kUnknown;
  }
}

Key arrowKey(unsigned char final_byte) {
  switch (final_byte) {
    case 'A':
      return Key::kForward;
    case 'B':
      return Key::kBackward;
    case 'C':
      return Key::kTurnRight;
    case 'D':
      return Key::kTurnLeft;
    default:
      return Key::kUnknown;
  }
}

}  // namespace

Key KeyDecoder::feed(unsigned char byte) {
  switch (state_) {
    case State::kIdle:
      if (byte == 0x1b) {
        state_ = State::kEscape;
        return Key::kNone;
      }
      return plainKey(byte);
    case State::kEscape:
      if (byte == '[') {
        state_ = State::kCsi;
        return Key::kNone;
      }
      if (byte == 'O') {
        state_ = State::kSs3;
        return Key::kNone;
      }
      if (byte == 0x1b) {
        return Key::kNone;  // ESC ESC: the first was a lone ESC, the second may start a sequence
      }
      // ESC followed by a plain key (Alt+key, or a lone ESC then a key): take the key.
      state_ = State::kIdle;
      return plainKey(byte);
    case State::kSs3:
      state_ = State::kIdle;
      return arrowKey(byte);
    case State::kCsi:
      if (byte >= '0' && byte <= '9') {
        param_ = static_cast<char>(byte);
        state_ = State::kCsiParam;
        return Key::kNone;
      }
      state_ = State::kIdle;
      return arrowKey(byte);
    case State::kCsiParam:
      if ((byte >= '0' && byte <= '9') || byte == ';') {
        return Key::kNone;  // longer parameter lists (modifiers): keep the first digit
      }
      state_ = State::kIdle;
      if (byte == '~') {
        if (param_ == '5') return Key::kClimb;    // Page Up
        if (param_ == '6') return Key::kDescend;  // Page Down
        return Key::kUnknown;
      }
      return arrowKey(byte);  // e.g. ESC [ 1 ; 5 A (Ctrl+Up)
  }
  state_ = State::kIdle;
  return Key::kUnknown;
}

KeyboardTeleop::KeyboardTeleop(const Config& config) : config_(config) {}

bool KeyboardTeleop::apply(Key key) {
  const StickCommand before = command_;
  // Steps snap the axis to a multiple of the step so repeated presses land on round values.
  auto stepAxis = [](double value, double step, int direction) {
    const double snapped = std::round(value / step) * step;
    return snapped + direction * step;
  };
  const double s = step_scale_;
  switch (key) {
    case Key::kForward:
      command_.forward_mps = stepAxis(command_.forward_mps, config_.forward_step_mps * s, +1);
      break;
    case Key::kBackward:
      command_.forward_mps = stepAxis(command_.forward_mps, config_.forward_step_mps * s, -1);
      break;
    case Key::kTurnLeft:  // positive omega = counter-clockwise = left
      command_.yaw_rate_radps =
          stepAxis(command_.yaw_rate_radps, config_.yaw_rate_step_radps * s, +1);
      break;
    case Key::kTurnRight:
      command_.yaw_rate_radps =
          stepAxis(command_.yaw_rate_radps, config_.yaw_rate_step_radps * s, -1);
      break;
    case Key::kClimb:
      command_.vertical_mps = stepAxis(command_.vertical_mps, config_.vertical_step_mps * s, +1);
      break;
    case Key::kDescend:
      command_.vertical_mps = stepAxis(command_.vertical_mps, config_.vertical_step_mps * s, -1);
      break;
    case Key::kStepUp:
      step_scale_ = std::min(step_scale_ * 2.0, config_.max_step_scale);
      break;
    case Key::kStepDown:
      step_scale_ = std::max(step_scale_ * 0.5, config_.min_step_scale);
      break;
    case Key::kStop:
      command_ = centredStick();
      break;
    case Key::kCentreTurn:
      command_.yaw_rate_radps = 0.0;
      command_.vertical_mps = 0.0;
      break;
    case Key::kQuit:
      quit_ = true;
      command_ = centredStick();  // leaving must never leave the vehicle flying a held command
      break;
    case Key::kNone:
    case Key::kUnknown:
      break;
  }
  StickCommand clamped;
  sanitizeCommand(command_, config_.limits, &clamped);
  command_ = clamped;
  return command_ != before;
}

std::string keyboardLegend(const KeyboardTeleop::Config& c) {
  char text[1024];
  std::snprintf(text, sizeof(text),
                "trustfly keyboard teleop  (latched: each press steps one axis)\n"
                "  Up    / w : faster      (+%.2f m/s, max %.2f)\n"
                "  Down  / s : slower      (-%.2f m/s, min %.2f)\n"
                "  Left  / a : turn left   (+%.2f rad/s, max %.2f)\n"
                "  Right / d : turn right  (-%.2f rad/s)\n"
                "  r / PgUp  : climb       (+%.2f m/s, max %.2f)\n"
                "  f / PgDn  : descend     (-%.2f m/s)\n"
                "  + / -     : double / halve the steps\n"
                "  c         : stop turning and climbing (keep speed)\n"
                "  space     : stop (all zero)\n"
                "  q         : quit (centres the stick)\n",
                c.forward_step_mps, c.limits.max_forward_mps, c.forward_step_mps,
                c.limits.min_forward_mps, c.yaw_rate_step_radps, c.limits.max_yaw_rate_radps,
                c.yaw_rate_step_radps, c.vertical_step_mps, c.limits.max_vertical_mps,
                c.vertical_step_mps);
  return text;
}

}  // namespace trustfly::op
