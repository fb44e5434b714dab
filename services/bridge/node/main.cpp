// trustfly-bridge: the Foxglove WebSocket server (foxglove.websocket.v1) for trustfly's
// ROS-facing topics (services/bridge/README.md).
//   trustfly-bridge [--address IP] [--port N] [--domain D] [--queue-frames N] [--queue-mib M]
//                   [--no-client-publish] [--station-dir DIR] [--station-info FILE]
//                   [--status-file PATH] [--status-period-s S]
// Prints "trustfly-bridge: listening on ws://IP:PORT" once the socket is bound (the first free
// port of PORT .. PORT + 20), "trustfly-bridge: pilot station on http://IP:PORT/" when it
// serves the station's page, then "trustfly-bridge: ready".
// Exit codes (trustfly/common/service.hpp): 0 clean stop (SIGINT/SIGTERM), 1 runtime failure
// (e.g. no free port), 2 bad flags or DDS configuration.
#include "bridge_node.hpp"

#include "trustfly/common/service.hpp"
#include "trustfly/dds/service_main.hpp"

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace {

// The pilot station's bundle in the build tree (target trustfly_station), when it was built.
std::string defaultStationDir() {
#ifdef TRUSTFLY_STATION_DIR
  std::error_code ec;
  if (std::filesystem::is_regular_file(std::filesystem::path(TRUSTFLY_STATION_DIR) / "index.html",
                                       ec)) {
    return TRUSTFLY_STATION_DIR;
  }
#endif
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  namespace service = trustfly::service;
  trustfly::bridge::BridgeNodeOptions options;
  options.station_dir = defaultStationDir();
  service::Flags flags("trustfly-bridge",
                       "[--address IP] [--port N] [--domain D] [--queue-frames N] [--queue-mib M]");
  flags.value("--address", "IP", "listen address (default 127.0.0.1: this machine only)",
              [&](const std::string& v) { options.address = v; });
  flags.value("--port", "N",
              "first TCP port tried (default 8765); when taken, the next ones up to N + 20",
              [&](const std::string& v) {
                options.port = static_cast<int>(service::parseInteger(v, 1, 65535));
              });
  flags.value("--domain", "D", "DDS domain id (default ROS_DOMAIN_ID, else 0)",
              [&](const std::string& v) {
                options.domain_id = static_cast<int>(service::parseInteger(v, 0, 232));
              });
  flags.value("--queue-frames", "N",
              "per-client outgoing queue bound in frames (default 1024; oldest data dropped)",
              [&](const std::string& v) {
                options.queue.max_frames =
                    static_cast<std::size_t>(service::parseInteger(v, 1, 1'000'000));
              });
  flags.value("--queue-mib", "M", "per-client outgoing queue bound in MiB (default 16)",
              [&](const std::string& v) {
                options.queue.max_bytes =
                    static_cast<std::size_t>(service::parseInteger(v, 1, 4096)) << 20;
              });
  flags.flag("--no-client-publish",
             "refuse client publishing: no clientPublish capability, no /cmd_vel writer "
             "(default: clients may publish /cmd_vel)",
             [&] { options.client_publish = false; });
  flags.value("--station-dir", "DIR",
              "serve the pilot station from DIR over HTTP on the same port (default: the bundle "
              "in the build tree when it was built; docs/pilot_station.md)",
              [&](const std::string& v) {
                std::error_code ec;
                if (!std::filesystem::is_regular_file(std::filesystem::path(v) / "index.html", ec)) {
                  throw std::invalid_argument("'" + v + "' is not a folder with an index.html");
                }
                options.station_dir = v;
              });
  flags.value("--station-info", "FILE",
              "serve FILE as /station.json (the mission's method and camera for the station)",
              [&](const std::string& v) {
                std::error_code ec;
                if (!std::filesystem::is_regular_file(v, ec)) {
                  throw std::invalid_argument("'" + v + "' is not a file");
                }
                options.station_info = v;
              });
  if (const auto rc = flags.parse(argc, argv)) return *rc;

  service::installSignalHandlers();
  return trustfly::dds::runGuarded("trustfly-bridge", [&]() -> int {
    std::unique_ptr<trustfly::bridge::BridgeNode> node;
    try {
      node = std::make_unique<trustfly::bridge::BridgeNode>(options);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "trustfly-bridge: %s\n", e.what());
      return 2;
    }
    std::printf("trustfly-bridge: listening on %s (domain %d)\n", node->url().c_str(),
                node->participant().domainId());
    if (!node->stationUrl().empty()) {
      std::printf("trustfly-bridge: pilot station on %s (%s)\n", node->stationUrl().c_str(),
                  options.station_dir.c_str());
    }
    std::fflush(stdout);
    service::NodeHooks hooks = trustfly::dds::nodeHooks(*node);
    hooks.health = [&node] {
      service::Health health = trustfly::dds::healthOf(node->summary(), node->participant());
      health.sim_time_s = node->simTimeS();
      return health;
    };
    return service::runNode(flags, hooks);
  });
}
