// trustfly-play's node: an MCAP recording (common/mcap Reader) published back over DDS, every
// channel of it, the payloads untouched.
//   - one DDS writer per recorded topic: topic "rt" + the topic name, type the ROS 2 DDS name of
//     the channel's schema ("nav_msgs/msg/Odometry" -> "nav_msgs::msg::dds_::Odometry_") with the
//     raw type support (raw_type.hpp), so it matches the generated types of any subscriber;
//     QoS "<intent>_writer" of the registry's topic when the topic is one of rosFacingSources()
//     (e.g. /trustfly/forest: latched), else ros2_default_writer;
//   - a channel whose message encoding is not "cdr", or whose schema is not a ROS 2 message type,
//     is left out (named in warnings());
//   - messages go out in log-time order, message i at start + (log_time_i - log_time_0) / rate
//     (rate 0: as fast as possible; then a reader slower than the player can lose samples
//     beyond its writer's history depth, as with any KEEP_LAST writer); /clock goes out as
//     recorded, like every other topic;
//   - before the first message the node waits until every writer has matched a reader, at most
//     delay_s, so the subscribers already running are discovered first.
// Threads: run() publishes on the caller's thread; no DDS callback is used.
#pragma once

#include "trustfly/dds/participant.hpp"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace trustfly::bridge {

struct PlayerOptions {
  std::string path;              // the .mcap file
  double rate{1.0};              // log time per wall time; 0: as fast as possible
  std::optional<int> domain_id;  // else ROS_DOMAIN_ID, else 0
  bool loop{false};              // start over at the end, until stopped
  double delay_s{1.0};           // longest wait for the writers to match, before the first message
};

// The ROS 2 DDS type name of a ROS message type: "pkg/msg/Name" or "pkg/Name" ->
// "pkg::msg::dds_::Name_"; nullopt when it is neither (empty parts, other characters than
// letters, digits and '_', or another interface kind than msg).
std::optional<std::string> ddsTypeFromRosType(const std::string& ros_type);

// When a message is due: first_wall + (log_time_ns - first_log_ns) / rate; first_wall itself for
// rate 0 (or a log time before the first).
std::chrono::steady_clock::time_point playDueTime(std::chrono::steady_clock::time_point first_wall,
                                                  std::uint64_t first_log_ns,
                                                  std::uint64_t log_time_ns, double rate);

class PlayerNode {
 public:
  // Opens the recording and creates a writer per playable topic. Throws std::invalid_argument
  // with the reason when the file cannot be read (missing, not MCAP, corrupt summary) or holds
  // nothing playable; DdsError on DDS failures.
  explicit PlayerNode(const PlayerOptions& options);
  ~PlayerNode();
  PlayerNode(const PlayerNode&) = delete;
  PlayerNode& operator=(const PlayerNode&) = delete;

  // Plays the recording (again and again with loop) until its end or until stop is set; at the
  // end it waits (at most 5 s) for the reliable readers to acknowledge. 0 at the end or when
  // stopped; 2 when the file turns out corrupt on the way (the reason in failure(), the
  // messages before it published); 1 on a DDS failure.
  int run(const std::atomic<bool>& stop);

  std::string failure() const;
  // Notes on what is not played (channels left out, a truncated file); one line each.
  std::vector<std::string> warnings() const;
  // "trustfly-play: done N messages" after a whole play, "trustfly-play: stopped after N
  // messages" when stopped early.
  std::string summary() const;
  // key=value counters for the status file: played, write_failed, skipped, passes.
  std::string counters() const;
  std::uint64_t played() const;
  std::size_t topicCount() const;
  std::optional<std::uint64_t> recordedMessages() const;  // from the file, when known
  dds::Participant& participant();
  double simTimeS() const;  // the latest /clock published, in s; < 0 before the first

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trustfly::bridge
