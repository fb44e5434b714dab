// trustfly-trust: the MPD trust service (README "DDS node"), or the replay CLI with --replay.
//   trustfly-trust [--lockstep] [--config trust.yaml] [--root REPO] [--set key=value ...]
//                  [--wait-timeout S] [--max-esdf-age S]
//   trustfly-trust --replay IN.csv --out OUT.csv [--config trust.yaml] [--set key=value ...]
// Exit: 0 clean stop (SIGINT/SIGTERM), 1 runtime failure, 2 usage or config error.
#include "trust_node.hpp"

#include "trustfly/common/config.hpp"
#include "trustfly/mission/mission.hpp"
#include "trustfly/trust/replay.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <signal.h>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

void onSignal(int) { g_stop.store(true); }

void usage(std::FILE* out) {
  std::fprintf(out,
               "usage: trustfly-trust [--lockstep] [--config trust.yaml] [--root REPO]\n"
               "                      [--set key=value ...] [--wait-timeout S] [--max-esdf-age S]\n"
               "       trustfly-trust --replay IN.csv --out OUT.csv [--config trust.yaml] "
               "[--set key=value ...]\n"
               "  --lockstep         wait for VehicleState(n) and LocalEsdf(n) of each cycle tick\n"
               "  --config PATH      trust model YAML (default: %s)\n"
               "  --root REPO        repository root for the loop config (default: %s)\n"
               "  --set key=value    override a trust key (relative to `trust:`)\n"
               "  --wait-timeout S   lockstep wait for LocalEsdf(n), wall-clock s (default 10)\n"
               "  --max-esdf-age S   realtime: skip the sample on an older ESDF, sim s (default 0.5)\n",
               TRUSTFLY_DEFAULT_TRUST_CONFIG, TRUSTFLY_SOURCE_ROOT);
}

bool parsePositive(const std::string& text, double* value) {
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v) || !(v > 0.0)) {
      return false;
    }
    *value = v;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (const std::optional<int> rc = trustfly::trust::runTrustCli(argc, argv)) {
    return *rc;
  }
  std::string config_path, root = TRUSTFLY_SOURCE_ROOT;
  std::vector<std::string> overrides;
  trustfly::trust::TrustNodeConfig node_config;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool takes_value = a == "--config" || a == "--root" || a == "--set" ||
                             a == "--wait-timeout" || a == "--max-esdf-age";
    if (takes_value && i + 1 >= argc) {
      std::fprintf(stderr, "trustfly-trust: %s needs a value\n", a.c_str());
      usage(stderr);
      return 2;
    }
    if (a == "--lockstep") {
      node_config.lockstep = true;
    } else if (a == "--config") {
      config_path = argv[++i];
    } else if (a == "--root") {
      root = argv[++i];
    } else if (a == "--set") {
      overrides.emplace_back(argv[++i]);
    } else if (a == "--wait-timeout" || a == "--max-esdf-age") {
      double* target =
          a == "--wait-timeout" ? &node_config.wait_timeout_s : &node_config.max_esdf_age_s;
      if (!parsePositive(argv[++i], target)) {
        std::fprintf(stderr, "trustfly-trust: %s needs a positive number of seconds, got '%s'\n",
                     a.c_str(), argv[i]);
        return 2;
      }
    } else if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "trustfly-trust: unknown argument '%s'\n", a.c_str());
      usage(stderr);
      return 2;
    }
  }
  if (config_path.empty()) {
    // The trust file of the same tree as the loop config (= the compiled-in default file).
    config_path = root == TRUSTFLY_SOURCE_ROOT ? std::string(TRUSTFLY_DEFAULT_TRUST_CONFIG)
                                               : root + "/services/trust/config/trust.yaml";
  }
  try {
    const trustfly::mission::MissionConfigs configs = trustfly::mission::loadMissionConfigs(root);
    node_config.cycle_every_states = configs.loop.cycle_every_states;
    node_config.trust = trustfly::trust::loadTrustConfigFile(config_path, overrides);
  } catch (const trustfly::ConfigError& e) {
    std::fprintf(stderr, "trustfly-trust: config error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-trust: config error: %s\n", e.what());
    return 2;
  }

  struct sigaction action {};
  action.sa_handler = onSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  try {
    trustfly::trust::TrustNode node(node_config);
    node.start();
    std::fprintf(stderr, "trustfly-trust: %s mode, domain %d, cycle every %d states\n",
                 node_config.lockstep ? "lockstep" : "realtime", node.domainId(),
                 node_config.cycle_every_states);
    std::printf("trustfly-trust: ready\n");
    std::fflush(stdout);
    while (!g_stop.load() && !node.failed()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    node.stop();
    std::printf("%s\n", node.summary().c_str());
    std::fflush(stdout);
    if (node.failed()) {
      std::fprintf(stderr, "trustfly-trust: %s\n", node.failure().c_str());
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-trust: %s\n", e.what());
    return 1;
  }
}
