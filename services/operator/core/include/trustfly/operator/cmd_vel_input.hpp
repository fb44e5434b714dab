// ROS 2 geometry_msgs/Twist on /cmd_vel as an operator input, pure logic: the
// node copies the DDS sample into TwistCommand and calls receive(); the service loop calls
// command() at its own rate. Mapping (REP 103, base frame = our level frame): linear.x -> v_x,
// angular.z -> omega, linear.z -> v_z; linear.y, angular.x/y have no meaning for u_h and are
// ignored (their magnitude still has to be finite for the message to be accepted).
#pragma once

#include <cstdint>

#include "trustfly/operator/input_counter.hpp"
#include "trustfly/operator/stick_command.hpp"

namespace trustfly::op {

struct TwistCommand {
  double linear_x{0.0}, linear_y{0.0}, linear_z{0.0};
  double angular_x{0.0}, angular_y{0.0}, angular_z{0.0};
};

StickCommand stickFromTwist(const TwistCommand& twist);

// Shared by every human source: sanitises, counts inputs and treats a silent source as "stick
// centred" after silence_timeout_s.
class HumanInputChannel {
 public:
  struct Config {
    CommandLimits limits;
    StickDeadBand dead_band;
    // teleop_twist_keyboard publishes only on key presses and teleop_twist_joy stops when the
    // joystick is released, so the timeout must exceed a human's pause between presses.
    double silence_timeout_s{0.5};
  };

  HumanInputChannel(const Config& config, InputSource source);

  // A new raw command stamped t_s [s, simulated time]. Returns false (and counts it) when rejected.
  bool receive(double t_s, const StickCommand& raw);

  // The command in force at t_s: the last accepted one, or the centred stick when nothing was
  // received for longer than silence_timeout_s (or ever). Non-const: it records a timeout once.
  StickCommand command(double t_s);
  bool isSilent(double t_s) const;

  // The sample to publish at t_s (sequence advances per call).
  OperatorInputSample sample(double t_s);

  std::uint64_t receivedCount() const { return received_; }
  std::uint64_t rejectedCount() const { return rejected_; }
  std::uint64_t clampedCount() const { return clamped_; }
  std::uint64_t timeoutCount() const { return timeouts_; }
  std::uint64_t inputCount() const { return counter_.count(); }
  const InputCounter& counter() const { return counter_; }

 private:
  Config config_;
  InputSource source_;
  InputCounter counter_;
  StickCommand last_;
  double last_stamp_s_{0.0};
  bool has_last_{false};
  bool timed_out_{true};
  std::uint64_t received_{0}, rejected_{0}, clamped_{0}, timeouts_{0}, sequence_{0};
  std::uint64_t published_count_{0};  // input count at the last sample()
};

// /cmd_vel subscriber logic.
class CmdVelInput {
 public:
  using Config = HumanInputChannel::Config;
  explicit CmdVelInput(const Config& config = Config{})
      : channel_(config, InputSource::kRos2CmdVel) {}

  bool receive(double t_s, const TwistCommand& twist);
  StickCommand command(double t_s) { return channel_.command(t_s); }
  HumanInputChannel& channel() { return channel_; }
  const HumanInputChannel& channel() const { return channel_; }

 private:
  HumanInputChannel channel_;
};

}  // namespace trustfly::op
