// trustfly-bridge's node: a Foxglove WebSocket server (foxglove.websocket.v1) over the DDS
// side of trustfly.
//   - subscribes to every ROS-facing topic of the registry whose type has a ros2msg schema
//     (services/bridge/core ros2_schemas) and advertises each as a channel (encoding "cdr",
//     schemaEncoding "ros2msg"); each sample's serialized payload is forwarded untouched;
//   - Time frames from /clock; Message Data timestamps are the latest /clock time, or the wall
//     clock (ns since the epoch) until the first /clock sample arrives;
//   - clientPublish on /cmd_vel ("cdr" or "json"), written to DDS as geometry_msgs/Twist;
//   - plain HTTP GET on the same port: the pilot station's files (station_files.hpp), 404 for
//     anything else; the WebSocket upgrade is unchanged.
// Threads: DDS listener threads decode nothing but /clock and queue frames (BridgeCore); one
// socket thread runs the WebSocket server and moves queued frames to each client while that
// client's socket buffer stays below a bound, so a slow client only loses its own oldest data.
#pragma once

#include "trustfly/bridge/bridge_core.hpp"
#include "trustfly/dds/participant.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace trustfly::bridge {

struct BridgeNodeOptions {
  std::string address{"127.0.0.1"};  // listen address
  int port{8765};                    // first port tried
  int port_attempts{21};             // port, port + 1, ..., port + 20
  std::optional<int> domain_id;      // else ROS_DOMAIN_ID, else 0
  OutgoingQueueConfig queue;
  std::size_t socket_buffer_bytes{1u << 20};  // per client, before frames stay in the queue
  // false: no clientPublish capability, every client advertisement refused, no /cmd_vel writer
  // (a secured mission's bridge unless publishing is asked for).
  bool client_publish{true};
  // The pilot station (services/bridge/station) served over HTTP: the bundled folder (empty: no
  // page, every GET is 404) and a JSON file served as /station.json (empty: 404).
  std::string station_dir;
  std::string station_info;
};

class BridgeNode {
 public:
  // Creates the participant, the readers and the /cmd_vel writer, and binds the listening
  // socket (the first free port of the range). Throws std::runtime_error naming the address
  // and ports when none can be bound, DdsError on DDS failures.
  explicit BridgeNode(const BridgeNodeOptions& options);
  ~BridgeNode();
  BridgeNode(const BridgeNode&) = delete;
  BridgeNode& operator=(const BridgeNode&) = delete;

  void start();  // the socket thread
  void stop();   // closes every client (going away) and joins
  bool failed() const;
  std::string failure() const;
  std::string summary() const;
  dds::Participant& participant();
  double simTimeS() const;  // the latest /clock time in s, < 0 before the first one
  int port() const;  // the port bound
  std::string url() const;
  std::string stationUrl() const;  // "http://IP:PORT/", empty without a station folder

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trustfly::bridge
