// Operator input counting (paper sec. 6.1 "number of operator inputs").
// One input = a change of the held command beyond the dead band, i.e. a new stick deflection.
// The reference is the command held at the last counted input, not the previous sample, so a slow
// drift inside the dead band accumulates until it is a real new deflection (counted once), and
// sensor-level jitter inside the band never counts. Every source (synthetic pilot, keyboard,
// /cmd_vel) goes through this class so the metric means the same thing for all of them.
#pragma once

#include <cstdint>

#include "trustfly/operator/stick_command.hpp"

namespace trustfly::op {

class InputCounter {
 public:
  explicit InputCounter(const StickDeadBand& dead_band = StickDeadBand{},
                        const StickCommand& initial = centredStick());

  // Feeds one sampled command. Returns true when it is a new input (then it becomes the held
  // command). Every call advances sequence(). Non-finite commands are ignored (return false,
  // no sequence advance); sources reject them before this point.
  bool observe(const StickCommand& command);

  // Replaces the held command without counting an input (e.g. a silent source treated as
  // "stick centred": the machine did that, not the human).
  void resetHeld(const StickCommand& command) { held_ = command; }

  bool exceedsDeadBand(const StickCommand& a, const StickCommand& b) const;

  const StickCommand& held() const { return held_; }
  std::uint64_t count() const { return count_; }        // inputs so far
  std::uint64_t sequence() const { return sequence_; }  // commands observed so far
  const StickDeadBand& deadBand() const { return dead_band_; }

 private:
  StickDeadBand dead_band_;
  StickCommand held_;
  std::uint64_t count_{0};
  std::uint64_t sequence_{0};
};

// What the operator service publishes per command (mirrors the OperatorInput message; the node
// copies it onto the wire).
struct OperatorInputSample {
  double stamp_s{0.0};
  std::uint64_t sequence{0};
  InputSource source{InputSource::kSynthetic};
  std::uint64_t input_count{0};
  bool is_new_input{false};
  StickCommand command;
};

}  // namespace trustfly::op
