// trustfly-play: an MCAP recording published back over DDS (services/bridge/README.md,
// "Replay").
//   trustfly-play FILE [--rate R] [--domain D] [--loop] [--delay-s S]
//                 [--status-file PATH] [--status-period-s S]
// Prints "trustfly-play: playing FILE (N messages, T topics, domain D)", then "trustfly-play:
// ready", plays, and prints "trustfly-play: done N messages" (or "stopped after N messages" on
// SIGINT/SIGTERM).
// Exit codes (trustfly/common/service.hpp): 0 at the end of the recording or on a signal, 1 on a
// DDS failure, 2 on bad flags or a bad file (missing, not MCAP, corrupt; a corruption found
// while playing ends the play with 2 after the messages before it).
#include "player_node.hpp"

#include "trustfly/common/service.hpp"
#include "trustfly/dds/service_main.hpp"

#include <atomic>
#include <cstdio>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  namespace service = trustfly::service;
  trustfly::bridge::PlayerOptions options;
  service::Flags flags("trustfly-play", "FILE [--rate R] [--domain D] [--loop] [--delay-s S]");
  flags.value("--rate", "R",
              "log time per wall time (default 1: as recorded; 0: as fast as possible)",
              [&](const std::string& v) { options.rate = service::parseNumber(v, 0.0, 1000.0); });
  flags.value("--domain", "D", "DDS domain id (default ROS_DOMAIN_ID, else 0)",
              [&](const std::string& v) {
                options.domain_id = static_cast<int>(service::parseInteger(v, 0, 232));
              });
  flags.flag("--loop", "start over at the end, until stopped", [&] { options.loop = true; });
  flags.value("--delay-s", "S",
              "longest wait for subscribers to match before the first message (default 1)",
              [&](const std::string& v) { options.delay_s = service::parseNumber(v, 0.0, 600.0); });

  // FILE is the one argument that is neither a flag nor a flag's value.
  const std::set<std::string> takes_value = {"--rate", "--domain", "--delay-s", "--status-file",
                                             "--status-period-s"};
  std::vector<const char*> flag_args = {argv[0]};
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("-", 0) == 0) {
      flag_args.push_back(argv[i]);
      if (takes_value.count(a) && i + 1 < argc) flag_args.push_back(argv[++i]);
    } else {
      files.push_back(a);
    }
  }
  if (const auto rc = flags.parse(static_cast<int>(flag_args.size()), flag_args.data())) {
    return *rc;
  }
  if (files.size() != 1) {
    std::fprintf(stderr, "trustfly-play: %s\n",
                 files.empty() ? "a recording FILE is required"
                               : "one recording FILE expected, got several");
    flags.usage(stderr);
    return 2;
  }
  options.path = files.front();

  service::installSignalHandlers();
  return trustfly::dds::runGuarded("trustfly-play", [&]() -> int {
    std::unique_ptr<trustfly::bridge::PlayerNode> node;
    try {
      node = std::make_unique<trustfly::bridge::PlayerNode>(options);
    } catch (const std::invalid_argument& e) {  // the file
      std::fprintf(stderr, "trustfly-play: %s\n", e.what());
      return 2;
    }
    for (const std::string& w : node->warnings()) {
      std::fprintf(stderr, "trustfly-play: warning: %s\n", w.c_str());
    }
    const auto recorded = node->recordedMessages();
    std::printf("trustfly-play: playing %s (%s messages, %zu topics, domain %d, rate %g%s)\n",
                options.path.c_str(), recorded ? std::to_string(*recorded).c_str() : "?",
                node->topicCount(), node->participant().domainId(), options.rate,
                options.loop ? ", loop" : "");
    std::fflush(stdout);
    service::NodeHooks hooks;
    hooks.run = [&node](const std::atomic<bool>& stop) {
      const int rc = node->run(stop);
      if (rc != 0) std::fprintf(stderr, "trustfly-play: %s\n", node->failure().c_str());
      return rc;
    };
    hooks.summary = [&node] { return node->summary(); };
    hooks.health = [&node] {
      service::Health health = trustfly::dds::healthOf(node->counters(), node->participant());
      health.sim_time_s = node->simTimeS();
      return health;
    };
    return service::runNode(flags, hooks);
  });
}
