// rosbag2's metadata.yaml beside an .mcap file, so `ros2 bag info` / `ros2 bag play` open the
// folder as a bag. Field names and nesting are rosbag2_storage's (BagMetadata, version 8):
//
//   rosbag2_bagfile_information:
//     version: 8
//     storage_identifier: mcap
//     duration: {nanoseconds: N}
//     starting_time: {nanoseconds_since_epoch: N}
//     message_count: N
//     topics_with_message_count:
//       - topic_metadata: {name, type, serialization_format, offered_qos_profiles,
//                          type_description_hash}
//         message_count: N
//     compression_format: ""          (file-level compression; MCAP chunk compression is not it)
//     compression_mode: ""
//     relative_file_paths: [recording.mcap]
//     files:
//       - {path, starting_time: {nanoseconds_since_epoch}, duration: {nanoseconds}, message_count}
//     custom_data: {}
//     ros_distro: ""
#pragma once

#include "trustfly/mcap/writer.hpp"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace trustfly::mcap {

struct BagTopic {
  std::string name;  // topic, e.g. "/cmd_vel"
  std::string type;  // e.g. "geometry_msgs/msg/Twist"
  std::string serialization_format = "cdr";
  std::string offered_qos_profiles;   // as in the channel metadata
  std::string type_description_hash;  // "" when unknown (RIHS01_... in newer distros)
  std::uint64_t message_count = 0;
};

struct BagFile {
  std::string path;  // relative to the bag folder
  std::uint64_t starting_time_ns = 0;
  std::uint64_t duration_ns = 0;
  std::uint64_t message_count = 0;
};

struct BagMetadata {
  int version = 8;
  std::string storage_identifier = "mcap";
  std::uint64_t starting_time_ns = 0;  // earliest log time
  std::uint64_t duration_ns = 0;       // latest - earliest log time
  std::uint64_t message_count = 0;
  std::vector<BagTopic> topics;
  std::string compression_format;
  std::string compression_mode;
  std::vector<std::string> relative_file_paths;
  std::vector<BagFile> files;
  std::map<std::string, std::string> custom_data;
  std::string ros_distro;  // e.g. "humble"; "" when not a ROS installation
};

// The metadata of one .mcap file from its writer (open or closed): one topic per distinct
// channel topic (counts summed over its channels), type = the channel's schema name,
// serialization_format = its message encoding, offered_qos_profiles and type_description_hash
// from its metadata keys of those names. relative_file_path names the .mcap in the bag folder.
BagMetadata bagMetadataFor(const Writer& writer, const std::string& relative_file_path);

// Writes metadata to path (normally <bag folder>/metadata.yaml). std::nullopt on success,
// else a message naming the path.
std::optional<std::string> writeBagMetadata(const std::string& path, const BagMetadata& metadata);

}  // namespace trustfly::mcap
