// A type support that carries a topic's serialized payload untouched: the CDR bytes exactly as
// they arrived on the wire, the 4-byte encapsulation header included (what Foxglove's "cdr"
// encoding and MCAP's ros2 profile expect). It registers under the generated type's DDS name
// and maximum size, so it matches the same writers; no TypeObject is announced (the
// Participant turns type information off for every type, PLATFORM.md).
#pragma once

#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

namespace trustfly::bridge {

struct RawSample {
  std::vector<std::uint8_t> bytes;
};

class RawType : public eprosima::fastdds::dds::TopicDataType {
 public:
  RawType(const std::string& dds_type_name, std::uint32_t max_serialized_size) {
    setName(dds_type_name.c_str());
    m_typeSize = max_serialized_size;
    m_isGetKeyDefined = false;  // every ROS 2 message type is un-keyed
  }

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const auto* sample = static_cast<const RawSample*>(data);
    if (sample->bytes.size() < 4 || sample->bytes.size() > payload->max_size) return false;
    std::memcpy(payload->data, sample->bytes.data(), sample->bytes.size());
    payload->length = static_cast<std::uint32_t>(sample->bytes.size());
    payload->encapsulation = sample->bytes[1] == 0x01 ? CDR_LE : CDR_BE;
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    auto* sample = static_cast<RawSample*>(data);
    sample->bytes.assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
  }
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

}  // namespace trustfly::bridge
