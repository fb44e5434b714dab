// rosbag2 metadata.yaml: the keys and nesting rosbag2_storage reads (BagMetadata version 8).
#include "trustfly/mcap/bag_metadata.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>

namespace trustfly::mcap {
namespace {

void emitStartingTime(YAML::Emitter& out, std::uint64_t ns) {
  out << YAML::Key << "starting_time" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "nanoseconds_since_epoch" << YAML::Value << ns;
  out << YAML::EndMap;
}

void emitDuration(YAML::Emitter& out, std::uint64_t ns) {
  out << YAML::Key << "duration" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "nanoseconds" << YAML::Value << ns;
  out << YAML::EndMap;
}

std::string metadataValue(const ChannelInfo& channel, const std::string& key) {
  const auto it = channel.metadata.find(key);
  return it == channel.metadata.end() ? std::string() : it->second;
}

}  // namespace

BagMetadata bagMetadataFor(const Writer& writer, const std::string& relative_file_path) {
  const std::vector<SchemaInfo> schemas = writer.schemas();
  const WriterStats stats = writer.stats();
  BagMetadata m;
  m.starting_time_ns = stats.message_start_time_ns;
  m.duration_ns = stats.message_end_time_ns - stats.message_start_time_ns;
  m.message_count = stats.message_count;
  for (const ChannelInfo& channel : writer.channels()) {
    auto same_topic = [&](const BagTopic& t) { return t.name == channel.topic; };
    auto it = std::find_if(m.topics.begin(), m.topics.end(), same_topic);
    if (it == m.topics.end()) {
      BagTopic topic;
      topic.name = channel.topic;
      if (channel.schema_id != 0 && channel.schema_id <= schemas.size()) {
        topic.type = schemas[channel.schema_id - 1].name;
      }
      topic.serialization_format = channel.message_encoding;
      topic.offered_qos_profiles = metadataValue(channel, kOfferedQosProfilesKey);
      topic.type_description_hash = metadataValue(channel, "type_description_hash");
      m.topics.push_back(std::move(topic));
      it = m.topics.end() - 1;
    }
    it->message_count += channel.message_count;
  }
  m.relative_file_paths = {relative_file_path};
  BagFile file;
  file.path = relative_file_path;
  file.starting_time_ns = m.starting_time_ns;
  file.duration_ns = m.duration_ns;
  file.message_count = m.message_count;
  m.files = {file};
  return m;
}

std::optional<std::string> writeBagMetadata(const std::string& path, const BagMetadata& m) {
  try {
    YAML::Emitter out;
    out << YAML::BeginMap << YAML::Key << "rosbag2_bagfile_information" << YAML::Value
        << YAML::BeginMap;
    out << YAML::Key << "version" << YAML::Value << m.version;
    out << YAML::Key << "storage_identifier" << YAML::Value << m.storage_identifier;
    emitDuration(out, m.duration_ns);
    emitStartingTime(out, m.starting_time_ns);
    out << YAML::Key << "message_count" << YAML::Value << m.message_count;
    out << YAML::Key << "topics_with_message_count" << YAML::Value << YAML::BeginSeq;
    for (const BagTopic& t : m.topics) {
      out << YAML::BeginMap;
      out << YAML::Key << "topic_metadata" << YAML::Value << YAML::BeginMap;
      out << YAML::Key << "name" << YAML::Value << t.name;
      out << YAML::Key << "type" << YAML::Value << t.type;
      out << YAML::Key << "serialization_format" << YAML::Value << t.serialization_format;
      out << YAML::Key << "offered_qos_profiles" << YAML::Value << t.offered_qos_profiles;
      out << YAML::Key << "type_description_hash" << YAML::Value << t.type_description_hash;
      out << YAML::EndMap;
      out << YAML::Key << "message_count" << YAML::Value << t.message_count;
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
    out << YAML::Key << "compression_format" << YAML::Value << m.compression_format;
    out << YAML::Key << "compression_mode" << YAML::Value << m.compression_mode;
    out << YAML::Key << "relative_file_paths" << YAML::Value << YAML::BeginSeq;
    for (const std::string& p : m.relative_file_paths) out << p;
    out << YAML::EndSeq;
    out << YAML::Key << "files" << YAML::Value << YAML::BeginSeq;
    for (const BagFile& f : m.files) {
      out << YAML::BeginMap;
      out << YAML::Key << "path" << YAML::Value << f.path;
      emitStartingTime(out, f.starting_time_ns);
      emitDuration(out, f.duration_ns);
      out << YAML::Key << "message_count" << YAML::Value << f.message_count;
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
    out << YAML::Key << "custom_data" << YAML::Value << YAML::BeginMap;
    for (const auto& [key, value] : m.custom_data) out << YAML::Key << key << YAML::Value << value;
    out << YAML::EndMap;
    out << YAML::Key << "ros_distro" << YAML::Value << m.ros_distro;
    out << YAML::EndMap << YAML::EndMap;
    if (!out.good()) return "metadata for '" + path + "': " + out.GetLastError();

    // Written beside and renamed: a reader never sees half a file.
    const std::string tmp = path + ".tmp";
    {
      std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
      if (!f) return "cannot open '" + tmp + "' for writing: " + std::strerror(errno);
      f << out.c_str() << '\n';
      f.close();
      if (!f) return "writing '" + tmp + "' failed: " + std::strerror(errno);
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
      const std::string reason = std::strerror(errno);
      std::remove(tmp.c_str());
      return "cannot rename '" + tmp + "' to '" + path + "': " + reason;
    }
  } catch (const std::exception& e) {
    return "metadata for '" + path + "': " + e.what();
  }
  return std::nullopt;
}

}  // namespace trustfly::mcap
