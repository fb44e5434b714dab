// trustfly-trust: the MPD trust service (README "DDS node"), or the replay CLI with --replay.
//   trustfly-trust [--lockstep] [--config trust.yaml] [--root REPO] [--set key=value ...]
//                  [--wait-timeout S] [--max-esdf-age S] [--status-file PATH]
//   trustfly-trust --replay IN.csv --out OUT.csv [--config trust.yaml] [--set key=value ...]
// Exit codes (trustfly/common/service.hpp): 0 clean stop, 1 runtime failure, 2 usage or config.
#include "trust_node.hpp"

#include "trustfly/common/config.hpp"
#include "trustfly/common/service.hpp"
#include "trustfly/dds/service_main.hpp"
#include "trustfly/mission/mission.hpp"
#include "trustfly/trust/replay.hpp"

#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace service = trustfly::service;

int main(int argc, char** argv) {
  if (const std::optional<int> rc = trustfly::trust::runTrustCli(argc, argv)) {
    return *rc;
  }
  std::string config_path, root = TRUSTFLY_SOURCE_ROOT;
  std::vector<std::string> overrides;
  trustfly::trust::TrustNodeConfig node_config;
  const double kMax = std::numeric_limits<double>::max();
  service::Flags flags("trustfly-trust",
                       "[--lockstep] [--config trust.yaml] [--root REPO] [--set key=value ...] "
                       "[--wait-timeout S] [--max-esdf-age S]\n"
                       "       trustfly-trust --replay IN.csv --out OUT.csv [--config trust.yaml] "
                       "[--set key=value ...]");
  flags.flag("--lockstep", "wait for VehicleState(n) and LocalEsdf(n) of each cycle tick",
             [&] { node_config.lockstep = true; });
  flags.value("--config", "PATH",
              std::string("trust model YAML (default ") + TRUSTFLY_DEFAULT_TRUST_CONFIG + ")",
              [&](const std::string& v) { config_path = v; });
  flags.value("--root", "REPO", "repository root for the loop config",
              [&](const std::string& v) { root = v; });
  flags.value("--set", "key=value", "override a trust key (relative to `trust:`), repeatable",
              [&](const std::string& v) { overrides.push_back(v); });
  flags.value("--wait-timeout", "S", "lockstep wait for LocalEsdf(n), wall-clock s (default 10)",
              [&](const std::string& v) {
                node_config.wait_timeout_s = service::parseNumber(v, 1e-6, kMax);
              });
  flags.value("--max-esdf-age", "S", "realtime: skip the sample on an older ESDF (default 0.5)",
              [&](const std::string& v) {
                node_config.max_esdf_age_s = service::parseNumber(v, 1e-6, kMax);
              });
  if (const auto rc = flags.parse(argc, argv)) return *rc;

  if (config_path.empty()) {
    // The trust file of the same tree as the loop config (= the compiled-in default file).
    config_path = root == TRUSTFLY_SOURCE_ROOT ? std::string(TRUSTFLY_DEFAULT_TRUST_CONFIG)
                                               : root + "/services/trust/config/trust.yaml";
  }
  try {
    const trustfly::mission::MissionConfigs configs = trustfly::mission::loadMissionConfigs(root);
    node_config.cycle_every_states = configs.loop.cycle_every_states;
    node_config.trust = trustfly::trust::loadTrustConfigFile(config_path, overrides);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-trust: config error: %s\n", e.what());
    return 2;
  }

  service::installSignalHandlers();
  return trustfly::dds::runGuarded("trustfly-trust", [&]() -> int {
    trustfly::trust::TrustNode node(node_config);
    std::fprintf(stderr, "trustfly-trust: %s mode, domain %d, cycle every %d states\n",
                 node_config.lockstep ? "lockstep" : "realtime", node.domainId(),
                 node_config.cycle_every_states);
    const service::NodeHooks hooks = trustfly::dds::nodeHooks(node);
    return service::runNode(flags, hooks);
  });
}
