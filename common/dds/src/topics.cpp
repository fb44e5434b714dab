#include "trustfly/dds/topics.hpp"

namespace trustfly::dds {

namespace {
template <typename PubSubT>
TopicInfo info(const TopicSpec<PubSubT>& spec) {
  PubSubT type;
  return {spec.ros_name, spec.ddsName(), type.getName(), spec.intent, spec.rate, spec.producer,
          spec.zero_copy};
}
}  // namespace

std::vector<TopicInfo> allTopics() {
  using namespace topics;  // NOLINT
  return {info(kClock),        info(kVehicleState), info(kDepthCloud),   info(kCollision),
          info(kWorld),        info(kLocalEsdf),    info(kOccupancy),    info(kCloud),
          info(kEsdfSlice),    info(kTrustState),
          info(kTrust),        info(kTrajectory),   info(kPlannerStatus), info(kPlannedPath),
          info(kCandidatePaths), info(kOperatorInput), info(kCmdVel),   info(kOdom),
          info(kTf),           info(kForestMarkers)};
}

}  // namespace trustfly::dds
