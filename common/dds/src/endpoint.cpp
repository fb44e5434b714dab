#include "trustfly/dds/endpoint.hpp"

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
