// metadata.yaml as rosbag2_storage reads it (BagMetadata version 8): every key present, with
// the nesting and types its decoder expects.
#include "test_files.hpp"
#include "trustfly/mcap/bag_metadata.hpp"
#include "trustfly/mcap/writer.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>

namespace trustfly::mcap {
namespace {

std::filesystem::path tempDir(const std::string& name) {
  return std::filesystem::path(testPath(name + "/metadata.yaml")).parent_path();
}

const std::string kQos =
    "- history: 1\n  depth: 10\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: "
    "9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false\n";

TEST(BagMetadata, WriterSummaryIsWrittenWithRosbag2FieldNames) {
  // GIVEN a recording with two channels on /cmd_vel (two publishers) and one on /chatter
  const auto dir = tempDir("bag");
  Writer w;
  ASSERT_EQ(w.open((dir / "bag_0.mcap").string(), {}), std::nullopt);
  const std::uint16_t twist = w.addSchema("geometry_msgs/msg/Twist", "ros2msg", "");
  const std::uint16_t str = w.addSchema("std_msgs/msg/String", "ros2msg", "string data\n");
  const std::uint16_t a = w.addChannel(twist, "/cmd_vel", "cdr", {{kOfferedQosProfilesKey, kQos}});
  const std::uint16_t b =
      w.addChannel(twist, "/cmd_vel", "cdr", {{kOfferedQosProfilesKey, kQos}, {"publisher", "2"}});
  const std::uint16_t c =
      w.addChannel(str, "/chatter", "cdr",
                   {{kOfferedQosProfilesKey, ""}, {"type_description_hash", "RIHS01_abc"}});
  ASSERT_NE(a, b);
  w.writeNext(a, 1'000'000'000, 1'000'000'000, "x", 1);
  w.writeNext(b, 1'500'000'000, 1'500'000'000, "x", 1);
  w.writeNext(c, 3'000'000'000, 3'000'000'000, "x", 1);
  w.writeNext(a, 2'000'000'000, 2'000'000'000, "x", 1);
  ASSERT_EQ(w.close(), std::nullopt);

  // WHEN its metadata is written beside it
  BagMetadata meta = bagMetadataFor(w, "bag_0.mcap");
  meta.ros_distro = "humble";
  const std::string path = (dir / "metadata.yaml").string();
  ASSERT_EQ(writeBagMetadata(path, meta), std::nullopt);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));

  // THEN it parses with every key rosbag2 decodes, of the types it decodes them as
  const YAML::Node root = YAML::LoadFile(path);
  const YAML::Node info = root["rosbag2_bagfile_information"];
  ASSERT_TRUE(info.IsMap());
  EXPECT_EQ(info["version"].as<int>(), 8);
  EXPECT_EQ(info["storage_identifier"].as<std::string>(), "mcap");
  EXPECT_EQ(info["duration"]["nanoseconds"].as<std::uint64_t>(), 2'000'000'000u);
  EXPECT_EQ(info["starting_time"]["nanoseconds_since_epoch"].as<std::uint64_t>(), 1'000'000'000u);
  EXPECT_EQ(info["message_count"].as<std::uint64_t>(), 4u);
  const YAML::Node topics = info["topics_with_message_count"];
  ASSERT_TRUE(topics.IsSequence());
  ASSERT_EQ(topics.size(), 2u) << "one entry per topic";
  EXPECT_EQ(topics[0]["topic_metadata"]["name"].as<std::string>(), "/cmd_vel");
  EXPECT_EQ(topics[0]["topic_metadata"]["type"].as<std::string>(), "geometry_msgs/msg/Twist");
  EXPECT_EQ(topics[0]["topic_metadata"]["serialization_format"].as<std::string>(), "cdr");
  EXPECT_EQ(topics[0]["topic_metadata"]["offered_qos_profiles"].as<std::string>(), kQos);
  EXPECT_EQ(topics[0]["topic_metadata"]["type_description_hash"].as<std::string>(), "");
  EXPECT_EQ(topics[0]["message_count"].as<std::uint64_t>(), 3u);
  EXPECT_EQ(topics[1]["topic_metadata"]["name"].as<std::string>(), "/chatter");
  EXPECT_EQ(topics[1]["topic_metadata"]["type"].as<std::string>(), "std_msgs/msg/String");
  EXPECT_EQ(topics[1]["topic_metadata"]["offered_qos_profiles"].as<std::string>(), "");
  EXPECT_EQ(topics[1]["topic_metadata"]["type_description_hash"].as<std::string>(), "RIHS01_abc");
  EXPECT_EQ(topics[1]["message_count"].as<std::uint64_t>(), 1u);
  EXPECT_EQ(info["compression_format"].as<std::string>(), "");
  EXPECT_EQ(info["compression_mode"].as<std::string>(), "");
  ASSERT_TRUE(info["relative_file_paths"].IsSequence());
  EXPECT_EQ(info["relative_file_paths"][0].as<std::string>(), "bag_0.mcap");
  const YAML::Node files = info["files"];
  ASSERT_TRUE(files.IsSequence());
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0]["path"].as<std::string>(), "bag_0.mcap");
  EXPECT_EQ(files[0]["starting_time"]["nanoseconds_since_epoch"].as<std::uint64_t>(),
            1'000'000'000u);
  EXPECT_EQ(files[0]["duration"]["nanoseconds"].as<std::uint64_t>(), 2'000'000'000u);
  EXPECT_EQ(files[0]["message_count"].as<std::uint64_t>(), 4u);
  EXPECT_TRUE(info["custom_data"].IsMap());
  EXPECT_EQ(info["custom_data"].size(), 0u);
  EXPECT_EQ(info["ros_distro"].as<std::string>(), "humble");
}

TEST(BagMetadata, EmptyRecordingAndCustomData) {
  const auto dir = tempDir("empty");
  Writer w;
  ASSERT_EQ(w.open((dir / "e.mcap").string(), {}), std::nullopt);
  ASSERT_EQ(w.close(), std::nullopt);
  BagMetadata meta = bagMetadataFor(w, "e.mcap");
  meta.custom_data["mission"] = "dense: trust-aware";
  const std::string path = (dir / "metadata.yaml").string();
  ASSERT_EQ(writeBagMetadata(path, meta), std::nullopt);
  const YAML::Node info = YAML::LoadFile(path)["rosbag2_bagfile_information"];
  EXPECT_EQ(info["message_count"].as<std::uint64_t>(), 0u);
  EXPECT_EQ(info["duration"]["nanoseconds"].as<std::uint64_t>(), 0u);
  EXPECT_TRUE(info["topics_with_message_count"].IsSequence());
  EXPECT_EQ(info["topics_with_message_count"].size(), 0u);
  EXPECT_EQ(info["custom_data"]["mission"].as<std::string>(), "dense: trust-aware");
}

TEST(BagMetadata, UnwritablePathIsAnError) {
  const auto error = writeBagMetadata("/nonexistent-trustfly-dir/metadata.yaml", BagMetadata{});
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("/nonexistent-trustfly-dir/metadata.yaml"), std::string::npos) << *error;
}

}  // namespace
}  // namespace trustfly::mcap
