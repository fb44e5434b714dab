// A client's bounded outgoing queue: the DDS side pushes frames without ever waiting for the
// socket; the socket side pops them as fast as the client reads. When a push would exceed the
// frame or byte bound, the oldest data frames (Message Data, Time) are dropped first, then the
// oldest control frames (JSON), and every drop is counted. Not thread-safe: BridgeCore locks.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>

namespace trustfly::bridge {

struct OutgoingFrame {
  bool binary{false};  // WebSocket opcode: binary (true) or text
  bool data{false};    // Message Data / Time: dropped before control frames
  std::string bytes;
};

struct OutgoingQueueConfig {
  std::size_t max_frames{1024};
  std::size_t max_bytes{16u << 20};  // 16 MiB
};

class OutgoingQueue {
 public:
  explicit OutgoingQueue(OutgoingQueueConfig config = {});

  // Queues the frame, dropping the oldest frames as needed (a frame larger than max_bytes
  // alone is dropped itself). Returns the number of frames dropped by this push.
  std::size_t push(OutgoingFrame frame);
  std::optional<OutgoingFrame> pop();

  std::size_t size() const { return frames_.size(); }
  std::size_t bytes() const { return bytes_; }
  std::uint64_t dropped() const { return dropped_; }
  std::uint64_t droppedData() const { return dropped_data_; }
  std::uint64_t droppedControl() const { return dropped_ - dropped_data_; }

 private:
  bool dropOne();  // the oldest data frame, else the oldest frame; false when empty

  OutgoingQueueConfig config_;
  std::deque<OutgoingFrame> frames_;
  std::size_t bytes_{0};
  std::uint64_t dropped_{0};
  std::uint64_t dropped_data_{0};
};

}  // namespace trustfly::bridge
