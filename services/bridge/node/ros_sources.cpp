#include "ros_sources.hpp"

#include "trustfly/bridge/ros2_schemas.hpp"
#include "trustfly/dds/topics.hpp"

#include <stdexcept>

namespace trustfly::bridge {

namespace {

template <typename PubSubT>
void add(std::vector<RosSource>* sources, const dds::TopicSpec<PubSubT>& spec) {
  PubSubT type;
  RosSource s;
  s.ros_name = spec.ros_name;
  s.dds_name = spec.ddsName();
  s.dds_type = type.getName();
  s.intent = spec.intent;
  s.max_size = type.m_typeSize;
  const auto ros_type = rosTypeFromDdsName(s.dds_type);
  const auto schema = ros_type ? ros2MsgSchema(*ros_type) : std::nullopt;
  if (!schema) {
    throw std::logic_error("no ros2msg schema for " + s.dds_type);
  }
  s.ros_type = *ros_type;
  s.schema = *schema;
  sources->push_back(std::move(s));
}

}  // namespace

std::vector<RosSource> rosFacingSources() {
  namespace t = dds::topics;
  std::vector<RosSource> sources;
  add(&sources, t::kClock);
  add(&sources, t::kTf);
  add(&sources, t::kOdom);
  add(&sources, t::kTrust);
  add(&sources, t::kPlannedPath);
  add(&sources, t::kCandidatePaths);
  add(&sources, t::kForestMarkers);
  add(&sources, t::kOccupancy);
  add(&sources, t::kCloud);
  add(&sources, t::kEsdfSlice);
  return sources;
}

}  // namespace trustfly::bridge
