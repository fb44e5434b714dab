// trustfly-planner: the planning service over DDS (docs/loop.md step 5).
//   trustfly-planner [--config PATH] [--root REPO] [--method trust-aware|trust-unaware]
//                    [--lockstep] [--wait-timeout-s S] [--status-file PATH] [--help]
// Exit codes (trustfly/common/service.hpp): 0 clean stop, 1 runtime failure, 2 bad flags/config.
#include "planner_node.hpp"

#include "trustfly/common/config.hpp"
#include "trustfly/common/service.hpp"
#include "trustfly/dds/service_main.hpp"
#include "trustfly/planner/planner_config.hpp"

#include <cstdio>
#include <stdexcept>
#include <string>

namespace service = trustfly::service;

int main(int argc, char** argv) {
  std::string config_path = TRUSTFLY_PLANNER_DEFAULT_CONFIG;
  std::string root = TRUSTFLY_SOURCE_ROOT;
  std::string method;
  trustfly::planner_node::PlannerNodeOptions options;
  service::Flags flags("trustfly-planner",
                       "[--config PATH] [--root REPO] [--method trust-aware|trust-unaware] "
                       "[--lockstep] [--wait-timeout-s S]");
  flags.value("--config", "PATH", std::string("planner YAML (default ") +
                                      TRUSTFLY_PLANNER_DEFAULT_CONFIG + ")",
              [&](const std::string& v) { config_path = v; });
  flags.value("--root", "REPO", "repository for the other configs",
              [&](const std::string& v) { root = v; });
  flags.value("--method", "M", "trust-aware | trust-unaware (default: the config's `mode`)",
              [&](const std::string& v) { method = v; });
  flags.flag("--lockstep", "wait for the inputs of tick n by sequence number (docs/loop.md)",
             [&] { options.lockstep = true; });
  flags.value("--wait-timeout-s", "S", "lockstep wait per input before proceeding (0, 3600]",
              [&](const std::string& v) {
                options.wait_timeout_s = service::parseNumber(v, 1e-3, 3600.0);
              });
  flags.value("--operator-timeout-s", "S",
              "realtime: an operator input older than this counts as a centred stick (0, 60]",
              [&](const std::string& v) {
                options.operator_timeout_s = service::parseNumber(v, 1e-3, 60.0);
              });
  if (const auto rc = flags.parse(argc, argv)) return *rc;

  trustfly::mission::MissionConfigs configs;
  try {
    configs = trustfly::mission::loadMissionConfigs(root);
    configs.planner = trustfly::planner::loadPlannerConfig(config_path);
    if (!method.empty()) {
      try {
        configs.planner.mode = trustfly::mission::parseMethod(method);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "trustfly-planner: bad value for --method: %s\n", e.what());
        return 2;
      }
    }
    trustfly::planner::validatePlannerConfig(configs.planner);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-planner: config error: %s\n", e.what());
    return 2;
  }

  service::installSignalHandlers();
  return trustfly::dds::runGuarded("trustfly-planner", [&]() -> int {
    trustfly::planner_node::PlannerNode node(configs, options);
    const service::NodeHooks hooks = trustfly::dds::nodeHooks(node);
    return service::runNode(flags, hooks);
  });
}
