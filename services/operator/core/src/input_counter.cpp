#include "trustfly/operator/input_counter.hpp"

#include <cmath>

namespace trustfly::op {

InputCounter::InputCounter(const StickDeadBand& dead_band, const StickCommand& initial)
    : dead_band_(dead_band), held_(initial) {}

bool InputCounter::exceedsDeadBand(const StickCommand& a, const StickCommand& b) const {
  return std::abs(a.forward_mps - b.forward_mps) > dead_band_.forward_mps ||
         std::abs(a.yaw_rate_radps - b.yaw_rate_radps) > dead_band_.yaw_rate_radps ||
         std::abs(a.vertical_mps - b.vertical_mps) > dead_band_.vertical_mps;
}

bool InputCounter::observe(const StickCommand& command) {
  if (!command.isFinite()) {
    return false;
  }
  ++sequence_;
  if (!exceedsDeadBand(command, held_)) {
    return false;
  }
  held_ = command;
  ++count_;
  return true;
}

}  // namespace trustfly::op
