// The DDS side of a service's main() (trustfly/common/service.hpp is the DDS-free part):
//   runGuarded(program, body)  runs the body that builds and runs the node and maps what escapes
//                              to the exit codes: ConfigError and DdsConfigError (bad config,
//                              unknown QoS profile, bad ROS_DOMAIN_ID, ...) -> 2, anything
//                              else -> 1, with the message on stderr;
//   nodeHooks(node)            the runner's hooks for a node with start/stop/failed/failure/
//                              summary/participant (its status: the summary's counters and the
//                              participant's matched endpoints).
#pragma once

#include "trustfly/common/config.hpp"
#include "trustfly/common/service.hpp"
#include "trustfly/dds/endpoint.hpp"
#include "trustfly/dds/participant.hpp"

#include <cstdio>
#include <exception>
#include <string>

namespace trustfly::dds {

template <typename Body>
int runGuarded(const std::string& program, Body&& body) {
  try {
    return body();
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s: config error: %s\n", program.c_str(), e.what());
    return 2;
  } catch (const DdsConfigError& e) {
    std::fprintf(stderr, "%s: config error: %s\n", program.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program.c_str(), e.what());
    return 1;
  }
}

// Status of a node: its summary's counters, its participant's matched endpoints.
inline service::Health healthOf(const std::string& summary, const Participant& participant) {
  service::Health h;
  h.counters = service::countersFromSummary(summary);
  h.matched = matchedEndpoints(participant);
  return h;
}

template <typename Node>
service::NodeHooks nodeHooks(Node& node) {
  service::NodeHooks hooks;
  hooks.start = [&node] { node.start(); };
  hooks.stop = [&node] { node.stop(); };
  hooks.failed = [&node] { return node.failed(); };
  hooks.failure = [&node] { return std::string(node.failure()); };
  hooks.summary = [&node] { return node.summary(); };
  hooks.health = [&node] { return healthOf(node.summary(), node.participant()); };
  return hooks;
}

}  // namespace trustfly::dds
