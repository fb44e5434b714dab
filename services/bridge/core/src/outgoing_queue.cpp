#include "trustfly/bridge/outgoing_queue.hpp"

#include <algorithm>
#include <utility>

namespace trustfly::bridge {

OutgoingQueue::OutgoingQueue(OutgoingQueueConfig config) : config_(config) {
  config_.max_frames = std::max<std::size_t>(config_.max_frames, 1);
}

std::size_t OutgoingQueue::push(OutgoingFrame frame) {
  if (frame.bytes.size() > config_.max_bytes) {
    ++dropped_;
    if (frame.data) ++dropped_data_;
    return 1;
  }
  std::size_t dropped = 0;
  while (!frames_.empty() && (frames_.size() + 1 > config_.max_frames ||
                              bytes_ + frame.bytes.size() > config_.max_bytes)) {
    dropOne();
    ++dropped;
  }
  bytes_ += frame.bytes.size();
  frames_.push_back(std::move(frame));
  return dropped;
}

std::optional<OutgoingFrame> OutgoingQueue::pop() {
  if (frames_.empty()) return std::nullopt;
  OutgoingFrame f = std::move(frames_.front());
  frames_.pop_front();
  bytes_ -= f.bytes.size();
  return f;
}

bool OutgoingQueue::dropOne() {
  if (frames_.empty()) return false;
  auto it = std::find_if(frames_.begin(), frames_.end(), [](const OutgoingFrame& f) { return f.data; });
  if (it == frames_.end()) {
    it = frames_.begin();
  } else {
    ++dropped_data_;
  }
  ++dropped_;
  bytes_ -= it->bytes.size();
  frames_.erase(it);
  return true;
}

}  // namespace trustfly::bridge
