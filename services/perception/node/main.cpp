// trustfly-perception: depth clouds in, local ESDF + occupied voxels out, OctoMap saved on exit.
//   trustfly-perception [--config PATH] [--root REPO] [--octomap PATH] [--lockstep]
//                       [--cloud-period-s S] [--esdf-slice-period-s S]
//                       [--status-file PATH] [--help]
// Exit codes (trustfly/common/service.hpp): 0 clean stop, 1 runtime failure (incl. the OctoMap
// not saved), 2 bad flags or config.
#include "perception_node.hpp"

#include "trustfly/common/config.hpp"
#include "trustfly/common/service.hpp"
#include "trustfly/dds/service_main.hpp"
#include "trustfly/mission/mission.hpp"

#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <thread>

namespace service = trustfly::service;

int main(int argc, char** argv) {
  std::string config_path;
  std::string root = TRUSTFLY_SOURCE_ROOT;
  std::string octomap_path;
  trustfly::perception::PerceptionNodeOptions options;
  service::Flags flags("trustfly-perception",
                       "[--config PATH] [--root REPO] [--octomap PATH] [--lockstep]\n"
                       "                    [--cloud-period-s S] [--esdf-slice-period-s S]");
  flags.value("--config", "PATH",
              std::string("perception config (default: from --root, i.e. ") +
                  TRUSTFLY_PERCEPTION_DEFAULT_CONFIG + ")",
              [&](const std::string& v) { config_path = v; });
  flags.value("--root", "REPO", "repository root for the mission configs",
              [&](const std::string& v) { root = v; });
  flags.value("--octomap", "PATH",
              "save the global OctoMap (.bt) here on exit (overrides the config)",
              [&](const std::string& v) { octomap_path = v; });
  constexpr double kMaxPeriod_s = 3600.0;
  flags.value("--cloud-period-s", "S",
              "display period of /trustfly/cloud [s, sim time] (default 0.2; 0: every cloud)",
              [&](const std::string& v) {
                options.cloud_display_period_s = service::parseNumber(v, 0.0, kMaxPeriod_s);
              });
  flags.value("--esdf-slice-period-s", "S",
              "display period of /trustfly/esdf_slice [s, sim time] (default 0.2; 0: every ESDF)",
              [&](const std::string& v) {
                options.esdf_slice_period_s = service::parseNumber(v, 0.0, kMaxPeriod_s);
              });
  flags.flag("--lockstep", "accepted for launch files; the node is purely reactive",
             [&] { options.lockstep = true; });
  if (const auto rc = flags.parse(argc, argv)) return *rc;

  try {
    options.config = config_path.empty()
                         ? trustfly::mission::loadMissionConfigs(root).perception
                         : trustfly::perception::loadPerceptionConfigFile(config_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-perception: config error: %s\n", e.what());
    return 2;
  }
  if (octomap_path.empty() && options.config.save_octomap_on_exit) {
    octomap_path = options.config.octomap_save_path;
  }

  service::installSignalHandlers();
  return trustfly::dds::runGuarded("trustfly-perception", [&]() -> int {
    trustfly::dds::Participant participant(
        trustfly::dds::ParticipantOptions::named("trustfly-perception"));
    trustfly::perception::PerceptionNode node(participant, options);
    std::fprintf(stderr, "trustfly-perception: domain %d, %s\n", participant.domainId(),
                 participant.transportSummary().c_str());
    service::NodeHooks hooks;
    hooks.run = [&](const std::atomic<bool>& stop) {
      node.start();
      while (!stop.load() && !node.failed()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      node.stop();
      int code = 0;
      if (!octomap_path.empty()) {
        std::string error;
        if (node.saveOctomap(octomap_path, &error)) {
          std::printf("trustfly-perception: octomap saved to %s\n", octomap_path.c_str());
        } else {
          std::fprintf(stderr, "trustfly-perception: cannot save octomap to %s: %s\n",
                       octomap_path.c_str(), error.c_str());
          code = 1;
        }
      }
      return code;
    };
    hooks.failed = [&] { return node.failed(); };
    hooks.failure = [&] { return "runtime failure: " + node.failure(); };
    hooks.summary = [&] { return node.summary(); };
    hooks.health = [&] { return trustfly::dds::healthOf(node.summary(), participant); };
    return service::runNode(flags, hooks);
  });
}
