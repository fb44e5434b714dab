#include "trustfly/operator/cmd_vel_input.hpp"

#include <cmath>

namespace trustfly::op {

StickCommand stickFromTwist(const TwistCommand& twist) {
  StickCommand command;
  command.forward_mps = twist.linear_x;
  command.yaw_rate_radps = twist.angular_z;
  command.vertical_mps = twist.linear_z;
  return command;
}

HumanInputChannel::HumanInputChannel(const Config& config, InputSource source)
    : config_(config), source_(source), counter_(config.dead_band) {}

bool HumanInputChannel::receive(double t_s, const StickCommand& raw) {
  ++received_;
  StickCommand clean;
  const SanitizeResult result = std::isfinite(t_s) ? sanitizeCommand(raw, config_.limits, &clean)
                                                   : SanitizeResult::kRejectedNonFinite;
  if (result == SanitizeResult::kRejectedNonFinite) {
    ++rejected_;
    return false;
  }
  if (result == SanitizeResult::kClamped) {
    ++clamped_;
  }
  last_ = clean;
  last_stamp_s_ = t_s;
  has_last_ = true;
  timed_out_ = false;
  counter_.observe(clean);
  return true;
}

bool HumanInputChannel::isSilent(double t_s) const {
  return !has_last_ || !(t_s - last_stamp_s_ <= config_.silence_timeout_s);
}

StickCommand HumanInputChannel::command(double t_s) {
  if (isSilent(t_s)) {
    if (!timed_out_) {
      // The human let go (or the link died): centre the stick. Not counted as an input.
      timed_out_ = true;
      ++timeouts_;
      counter_.resetHeld(centredStick());
    }
    return centredStick();
  }
  return last_;
}

OperatorInputSample HumanInputChannel::sample(double t_s) {
  OperatorInputSample out;
  out.stamp_s = t_s;
  out.sequence = ++sequence_;
  out.source = source_;
  out.command = command(t_s);
  out.input_count = counter_.count();
  out.is_new_input = out.input_count > published_count_;
  published_count_ = out.input_count;
  return out;
}

bool CmdVelInput::receive(double t_s, const TwistCommand& twist) {
  // Any non-finite field makes the whole message suspect: reject it.
  const double all[] = {twist.linear_x,  twist.linear_y,  twist.linear_z,
                        twist.angular_x, twist.angular_y, twist.angular_z};
  for (double v : all) {
    if (!std::isfinite(v)) {
      StickCommand poison;
      poison.forward_mps = std::nan("");
      return channel_.receive(t_s, poison);  // counted as received + rejected
    }
  }
  return channel_.receive(t_s, stickFromTwist(twist));
}

}  // namespace trustfly::op
