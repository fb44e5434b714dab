// The topic registry: every topic trustfly uses, declared once. ROS 2 name -> DDS name
// ("rt" + ROS name, ROS 2's DDS mapping), type (ROS 2 DDS type name from the generated type
// support), QoS intent (profiles "<intent>_writer" / "<intent>_reader" in
// orchestration/qos/profiles.xml), whether it travels zero-copy, and its nominal rate.
// The README's topic table is printed from this list by `trustfly-topics --markdown`.
#pragma once

#include "builtin_interfaces/msg/TimePubSubTypes.h"
#include "geometry_msgs/msg/TwistPubSubTypes.h"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"
#include "std_msgs/msg/Float64PubSubTypes.h"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"
#include "trustfly_msgs/msg/CollisionEventPubSubTypes.h"
#include "trustfly_msgs/msg/ForestWorldPubSubTypes.h"
#include "trustfly_msgs/msg/LocalEsdfPubSubTypes.h"
#include "trustfly_msgs/msg/OperatorInputPubSubTypes.h"
#include "trustfly_msgs/msg/PlannerStatusPubSubTypes.h"
#include "trustfly_msgs/msg/PointCloudPubSubTypes.h"
#include "trustfly_msgs/msg/TrajectoryPubSubTypes.h"
#include "trustfly_msgs/msg/TrustStatePubSubTypes.h"
#include "trustfly_msgs/msg/VehicleStatePubSubTypes.h"
#include "visualization_msgs/msg/MarkerArrayPubSubTypes.h"

#include <string>
#include <vector>

namespace trustfly::dds {

template <typename PubSubT>
struct TopicSpec {
  using Message = typename PubSubT::type;
  const char* ros_name;  // e.g. "/trustfly/vehicle_state"
  const char* intent;    // QoS intent: state_stream, command, status, latched, bulk_zero_copy, ros2_default
  bool zero_copy;        // loaned samples over data sharing (plain, un-keyed types only)
  const char* rate;      // nominal rate, for the docs
  const char* producer;  // publishing service
  std::string ddsName() const { return std::string("rt") + ros_name; }
};

namespace topics {
using namespace trustfly_msgs::msg;  // NOLINT: the registry names every message type

inline const TopicSpec<rosgraph_msgs::msg::ClockPubSubType> kClock{
    "/clock", "ros2_default", false, "100 Hz (every state tick)", "trustfly-sim"};
inline const TopicSpec<VehicleStatePubSubType> kVehicleState{
    "/trustfly/vehicle_state", "state_stream", false, "100 Hz", "trustfly-sim"};
inline const TopicSpec<PointCloudPubSubType> kDepthCloud{
    "/trustfly/depth_cloud", "bulk_zero_copy", true, "15 Hz", "trustfly-sim"};
inline const TopicSpec<CollisionEventPubSubType> kCollision{
    "/trustfly/collision", "status", false, "on contact", "trustfly-sim"};
inline const TopicSpec<ForestWorldPubSubType> kWorld{
    "/trustfly/world", "latched", false, "once (latched)", "trustfly-sim"};
inline const TopicSpec<LocalEsdfPubSubType> kLocalEsdf{
    "/trustfly/local_esdf", "bulk_zero_copy", true, "20 Hz", "trustfly-perception"};
inline const TopicSpec<sensor_msgs::msg::PointCloud2PubSubType> kOccupancy{
    "/trustfly/occupancy", "ros2_default", false, "2 Hz", "trustfly-perception"};
inline const TopicSpec<sensor_msgs::msg::PointCloud2PubSubType> kCloud{
    "/trustfly/cloud", "ros2_default", false, "5 Hz (sim time)", "trustfly-perception"};
inline const TopicSpec<sensor_msgs::msg::PointCloud2PubSubType> kEsdfSlice{
    "/trustfly/esdf_slice", "ros2_default", false, "5 Hz (sim time)", "trustfly-perception"};
inline const TopicSpec<TrustStatePubSubType> kTrustState{
    "/trustfly/trust_state", "state_stream", false, "20 Hz samples + 1 Hz updates",
    "trustfly-trust"};
inline const TopicSpec<std_msgs::msg::Float64PubSubType> kTrust{
    "/trustfly/trust", "ros2_default", false, "20 Hz", "trustfly-trust"};
inline const TopicSpec<TrajectoryPubSubType> kTrajectory{
    "/trustfly/trajectory", "command", false, "20 Hz", "trustfly-planner"};
inline const TopicSpec<PlannerStatusPubSubType> kPlannerStatus{
    "/trustfly/planner_status", "status", false, "20 Hz", "trustfly-planner"};
inline const TopicSpec<nav_msgs::msg::PathPubSubType> kPlannedPath{
    "/trustfly/planned_path", "ros2_default", false, "20 Hz", "trustfly-planner"};
inline const TopicSpec<visualization_msgs::msg::MarkerArrayPubSubType> kCandidatePaths{
    "/trustfly/candidate_paths", "ros2_default", false, "20 Hz", "trustfly-planner"};
inline const TopicSpec<OperatorInputPubSubType> kOperatorInput{
    "/trustfly/operator_input", "command", false, "20 Hz", "trustfly-operator"};
inline const TopicSpec<geometry_msgs::msg::TwistPubSubType> kCmdVel{
    "/cmd_vel", "ros2_default", false, "as sent", "ROS 2 teleop (consumed by trustfly-operator)"};
inline const TopicSpec<nav_msgs::msg::OdometryPubSubType> kOdom{
    "/trustfly/odom", "ros2_default", false, "100 Hz", "trustfly-sim"};
inline const TopicSpec<tf2_msgs::msg::TFMessagePubSubType> kTf{
    "/tf", "ros2_default", false, "100 Hz", "trustfly-sim"};
inline const TopicSpec<visualization_msgs::msg::MarkerArrayPubSubType> kForestMarkers{
    "/trustfly/forest", "latched", false, "once (latched)", "trustfly-sim"};
}  // namespace topics

struct TopicInfo {
  std::string ros_name, dds_name, type_name, intent, rate, producer;
  bool zero_copy;
};
// Every registered topic, in registry order.
std::vector<TopicInfo> allTopics();

}  // namespace trustfly::dds
