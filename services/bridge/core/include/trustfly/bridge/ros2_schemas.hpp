// ROS 2 message definitions (.msg text, schema encoding "ros2msg") of every standard type
// trustfly publishes or accepts on its ROS-facing topics, and the concatenated form MCAP's ros2
// profile and Foxglove expect: the type's own definition, then each message type it depends on
// (recursively, each once, depth-first in field order) as a line of 80 '=' followed by
// "MSG: pkg/Name" and that type's definition.
//
// The definitions are those of ros2/common_interfaces, ros2/rcl_interfaces and ros2/geometry2
// (Humble and Jazzy agree), without comments; nested types are written fully qualified
// ("geometry_msgs/Pose"), which every ros2msg parser resolves. idl/ holds the same types as IDL;
// a unit test checks the field names against it.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace trustfly::bridge {

// "pkg/msg/Name" or "pkg/Name" -> "pkg/Name"; nullopt when it is neither.
std::optional<std::string> shortTypeName(const std::string& type);
// ROS 2 DDS type name "pkg::msg::dds_::Name_" -> "pkg/msg/Name"; nullopt when it is not one.
std::optional<std::string> rosTypeFromDdsName(const std::string& dds_type);

// The type's own definition (no dependencies), or nullopt for a type this table lacks.
std::optional<std::string> ros2MsgDefinition(const std::string& type);
// The message types a definition refers to, in field order, each once ("pkg/Name").
std::vector<std::string> ros2MsgFieldTypes(const std::string& definition);
// The full ros2msg schema (own definition + dependencies), or nullopt if the type or one of
// its dependencies is missing from the table.
std::optional<std::string> ros2MsgSchema(const std::string& type);
// Every type in the table ("pkg/Name"), sorted.
std::vector<std::string> ros2MsgTypes();

}  // namespace trustfly::bridge
