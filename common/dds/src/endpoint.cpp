#include "trustfly/dds/endpoint.hpp"

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>

#include <algorithm>

namespace trustfly::dds::detail {

void checkZeroCopyCapable(const std::string& topic, eprosima::fastdds::dds::TopicDataType* type) {
  const std::string name = type->getName();
  if (type->m_isGetKeyDefined) {
    delete type;
    throw DdsError("topic '" + topic + "': zero-copy needs an un-keyed type, but " + name +
                   " has a key (Fast DDS would silently copy)");
  }
  if (!type->is_plain()) {
    delete type;
    throw DdsError("topic '" + topic + "': zero-copy needs a plain (fixed-size) type, but " +
                   name + " is not plain");
  }
}

bool waitUntil(const std::function<bool()>& done, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

}  // namespace trustfly::dds::detail

namespace trustfly::dds {

std::vector<std::pair<std::string, std::uint64_t>> matchedEndpoints(const Participant& participant) {
  std::vector<std::pair<std::string, std::uint64_t>> out;
  std::vector<eprosima::fastdds::dds::DataWriter*> writers;
  if (participant.publisher() != nullptr && participant.publisher()->get_datawriters(writers)) {
    for (eprosima::fastdds::dds::DataWriter* w : writers) {
      eprosima::fastdds::dds::PublicationMatchedStatus status;
      w->get_publication_matched_status(status);
      out.emplace_back("pub " + w->get_topic()->get_name(),
                       static_cast<std::uint64_t>(status.current_count));
    }
  }
  std::vector<eprosima::fastdds::dds::DataReader*> readers;
  if (participant.subscriber() != nullptr &&
      participant.subscriber()->get_datareaders(readers) == ReturnCode_t::RETCODE_OK) {
    for (eprosima::fastdds::dds::DataReader* r : readers) {
      eprosima::fastdds::dds::SubscriptionMatchedStatus status;
      r->get_subscription_matched_status(status);
      out.emplace_back("sub " + r->get_topicdescription()->get_name(),
                       static_cast<std::uint64_t>(status.current_count));
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace trustfly::dds
