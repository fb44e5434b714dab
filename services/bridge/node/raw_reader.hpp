// RawReader: one DDS topic read as raw payloads (RawType): the listener hands each sample's
// serialized bytes, encapsulation header included, to a callback, on a Fast DDS listener thread,
// and, when given one, reports samples the reader knows it lost (a reliable writer that dropped
// them from its history before this reader had them) to a second callback.
// Used by trustfly-bridge and trustfly-record.
#pragma once

#include "raw_type.hpp"
#include "trustfly/dds/endpoint.hpp"
#include "trustfly/dds/participant.hpp"

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace trustfly::bridge {

namespace fdds = eprosima::fastdds::dds;

class RawReader : public fdds::DataReaderListener {
 public:
  using Callback = std::function<void(const std::vector<std::uint8_t>&)>;
  using LostCallback = std::function<void(std::int32_t lost)>;

  RawReader(dds::Participant& participant, const std::string& dds_topic,
            const std::string& dds_type, std::uint32_t max_size, const std::string& profile,
            Callback on_sample, LostCallback on_lost = {})
      : on_sample_(std::move(on_sample)), on_lost_(std::move(on_lost)) {
    fdds::Topic* topic = participant.topic(dds_topic, new RawType(dds_type, max_size));
    fdds::DataReaderQos qos = participant.readerQos(profile);
    // Payloads of unbounded types (clouds, marker arrays) grow past the preallocated size.
    qos.endpoint().history_memory_policy =
        eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    subscriber_ = participant.subscriber();
    fdds::StatusMask mask = fdds::StatusMask::data_available();
    if (on_lost_) mask << fdds::StatusMask::sample_lost();
    reader_ = subscriber_->create_datareader(topic, qos, this, mask);
    if (reader_ == nullptr) {
      throw dds::DdsError("cannot create raw reader on '" + dds_topic + "' (" + profile + ")");
    }
  }
  ~RawReader() override {
    reader_->set_listener(nullptr);
    subscriber_->delete_datareader(reader_);
  }
  RawReader(const RawReader&) = delete;
  RawReader& operator=(const RawReader&) = delete;

  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&scratch_, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) on_sample_(scratch_.bytes);
    }
  }
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& status) override {
    if (on_lost_ && status.total_count_change > 0) on_lost_(status.total_count_change);
  }

 private:
  Callback on_sample_;
  LostCallback on_lost_;
  RawSample scratch_;
  fdds::Subscriber* subscriber_{nullptr};
  fdds::DataReader* reader_{nullptr};
};

}  // namespace trustfly::bridge
