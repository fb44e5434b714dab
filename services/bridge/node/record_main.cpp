// trustfly-record: an MCAP recording of a running mission's ROS-facing topics
// (services/bridge/README.md, "Recording").
//   trustfly-record --out DIR [--file NAME] [--domain D] [--compression zstd|lz4|none]
//                   [--queue-mib M] [--status-file PATH] [--status-period-s S]
// Writes DIR/NAME (default mission.mcap) and, on SIGINT/SIGTERM, closes it with its summary and
// writes DIR/metadata.yaml (rosbag2). Prints "trustfly-record: recording to PATH (domain D)",
// then "trustfly-record: ready".
// Exit codes (trustfly/common/service.hpp): 0 clean stop, 1 runtime failure (e.g. the disk
// filled), 2 bad flags, an unwritable folder or a DDS configuration error.
#include "recorder_node.hpp"

#include "trustfly/common/service.hpp"
#include "trustfly/dds/service_main.hpp"

#include <cstdio>
#include <stdexcept>
#include <string>

int main(int argc, char** argv) {
  namespace service = trustfly::service;
  namespace mcap = trustfly::mcap;
  trustfly::bridge::RecorderOptions options;
  service::Flags flags("trustfly-record",
                       "--out DIR [--file NAME] [--domain D] [--compression zstd|lz4|none] "
                       "[--queue-mib M]");
  flags.value("--out", "DIR", "bag folder: the recording and metadata.yaml (required)",
              [&](const std::string& v) { options.out_dir = v; });
  flags.value("--file", "NAME", "recording file name in DIR (default mission.mcap)",
              [&](const std::string& v) {
                if (v.empty() || v.find('/') != std::string::npos) {
                  throw std::invalid_argument("'" + v + "' is not a file name");
                }
                options.file_name = v;
              });
  flags.value("--domain", "D", "DDS domain id (default ROS_DOMAIN_ID, else 0)",
              [&](const std::string& v) {
                options.domain_id = static_cast<int>(service::parseInteger(v, 0, 232));
              });
  flags.value("--compression", "C", "chunk compression: zstd (default), lz4 or none",
              [&](const std::string& v) {
                if (v == "zstd") {
                  options.compression = mcap::Compression::kZstd;
                } else if (v == "lz4") {
                  options.compression = mcap::Compression::kLz4;
                } else if (v == "none") {
                  options.compression = mcap::Compression::kNone;
                } else {
                  throw std::invalid_argument("'" + v + "' is not one of zstd, lz4, none");
                }
              });
  flags.value("--queue-mib", "M",
              "samples waiting for the file, in MiB (default 256; the oldest dropped beyond)",
              [&](const std::string& v) {
                options.queue_max_bytes =
                    static_cast<std::size_t>(service::parseInteger(v, 1, 65536)) << 20;
              });
  if (const auto rc = flags.parse(argc, argv)) return *rc;
  if (options.out_dir.empty()) {
    std::fprintf(stderr, "trustfly-record: --out DIR is required\n");
    return 2;
  }

  service::installSignalHandlers();
  return trustfly::dds::runGuarded("trustfly-record", [&]() -> int {
    std::unique_ptr<trustfly::bridge::RecorderNode> node;
    try {
      node = std::make_unique<trustfly::bridge::RecorderNode>(options);
    } catch (const std::invalid_argument& e) {  // the folder or the file
      std::fprintf(stderr, "trustfly-record: %s\n", e.what());
      return 2;
    }
    std::printf("trustfly-record: recording to %s (domain %d)\n", node->path().c_str(),
                node->participant().domainId());
    std::fflush(stdout);
    service::NodeHooks hooks = trustfly::dds::nodeHooks(*node);
    hooks.health = [&node] {
      service::Health health = trustfly::dds::healthOf(node->summary(), node->participant());
      health.sim_time_s = node->simTimeS();
      return health;
    };
    const int rc = service::runNode(flags, hooks);
    node->stop();
    if (node->failed()) {
      std::fprintf(stderr, "trustfly-record: %s\n", node->failure().c_str());
      return rc == 0 ? 1 : rc;
    }
    return rc;
  });
}
