// trustfly-record's node: an MCAP recording (MCAP's ros2 profile, common/mcap) of the ROS-facing
// topics of a running mission, as the DDS samples arrive.
//   - one channel per topic of rosFacingSources() (schema encoding "ros2msg", message encoding
//     "cdr", channel metadata "offered_qos_profiles" in rosbag2's form for the topic's QoS);
//   - each message's bytes are the sample's serialized payload untouched (the raw type support,
//     encapsulation header included);
//   - log and publish times are sim time: the latest /clock sample (0 before the first one), as
//     rosbag2 records a system that runs on /clock;
//   - on stop the file is closed with its summary and indexes, and rosbag2's metadata.yaml is
//     written beside it, so the folder is a bag for `ros2 bag info` / `ros2 bag play`.
// Threads: DDS listener threads only queue samples (bounded in bytes; the oldest are dropped
// and counted when the writer falls behind); one writer thread owns the MCAP file. Samples a
// publisher dropped from its history before the recorder had them (a recorder descheduled
// while a lockstep mission runs many times real time) are counted as lost.
#pragma once

#include "trustfly/dds/participant.hpp"
#include "trustfly/mcap/writer.hpp"

#include <cstddef>
#include <memory>
#include <optional>
#include <string>

namespace trustfly::bridge {

struct RecorderOptions {
  std::string out_dir;                    // the bag folder (created when missing)
  std::string file_name{"mission.mcap"};  // the recording inside it
  std::optional<int> domain_id;           // else ROS_DOMAIN_ID, else 0
  mcap::Compression compression{mcap::Compression::kZstd};
  std::size_t queue_max_bytes{256u << 20};  // samples waiting for the writer thread
};

// The rosbag2 QoS profile (offered_qos_profiles YAML) of a QoS intent of the registry.
std::string offeredQosProfiles(const std::string& intent);

class RecorderNode {
 public:
  // Opens the file and creates the readers. Throws std::invalid_argument naming the path when
  // the folder or the file cannot be made, DdsError on DDS failures.
  explicit RecorderNode(const RecorderOptions& options);
  ~RecorderNode();
  RecorderNode(const RecorderNode&) = delete;
  RecorderNode& operator=(const RecorderNode&) = delete;

  void start();  // the writer thread
  // No sample after this: the readers go, the queue is written out, the file closed and
  // metadata.yaml written. A failure there is reported by failed() / failure().
  void stop();
  bool failed() const;
  std::string failure() const;
  std::string summary() const;
  dds::Participant& participant();
  double simTimeS() const;  // the latest /clock time in s, < 0 before the first one
  std::string path() const;  // the .mcap file

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trustfly::bridge
