// trustfly-planner: the planning service over DDS (docs/loop.md step 5).
//   trustfly-planner [--config PATH] [--root REPO] [--method trust-aware|trust-unaware]
//                    [--lockstep] [--wait-timeout-s S] [--help]
// Exit codes: 0 clean stop (SIGINT/SIGTERM), 1 runtime failure, 2 bad flags or config.
#include "planner_node.hpp"

#include "trustfly/common/config.hpp"
#include "trustfly/planner/planner_config.hpp"

#include <atomic>
#include <chrono>
#include <csignal>
#include <signal.h>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <thread>

namespace {

std::atomic<bool> g_stop{false};

extern "C" void onSignal(int) { g_stop.store(true); }

void usage(std::FILE* out) {
  std::fprintf(out,
               "usage: trustfly-planner [--config PATH] [--root REPO] "
               "[--method trust-aware|trust-unaware] [--lockstep] [--wait-timeout-s S] [--help]\n"
               "  --config PATH       planner YAML (default %s)\n"
               "  --root REPO         repository for the other configs (default %s)\n"
               "  --method M          planner mode (default: the config's `mode`)\n"
               "  --lockstep          wait for VehicleState/OperatorInput/TrustState/LocalEsdf of\n"
               "                      tick n by sequence number (docs/loop.md)\n"
               "  --wait-timeout-s S  lockstep wait per input before proceeding (default 10)\n",
               TRUSTFLY_PLANNER_DEFAULT_CONFIG, TRUSTFLY_SOURCE_ROOT);
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path = TRUSTFLY_PLANNER_DEFAULT_CONFIG;
  std::string root = TRUSTFLY_SOURCE_ROOT;
  std::string method;
  trustfly::planner_node::PlannerNodeOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "trustfly-planner: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--config") config_path = value();
      else if (a == "--root") root = value();
      else if (a == "--method") method = value();
      else if (a == "--lockstep") options.lockstep = true;
      else if (a == "--wait-timeout-s") options.wait_timeout_s = std::stod(value());
      else if (a == "--help" || a == "-h") { usage(stdout); return 0; }
      else {
        std::fprintf(stderr, "trustfly-planner: unknown argument '%s'\n", a.c_str());
        usage(stderr);
        return 2;
      }
    } catch (const std::exception&) {
      std::fprintf(stderr, "trustfly-planner: bad value for %s\n", a.c_str());
      return 2;
    }
  }
  if (!(options.wait_timeout_s > 0.0 && options.wait_timeout_s <= 3600.0)) {
    std::fprintf(stderr, "trustfly-planner: --wait-timeout-s must be in (0, 3600]\n");
    return 2;
  }

  trustfly::mission::MissionConfigs configs;
  try {
    configs = trustfly::mission::loadMissionConfigs(root);
    configs.planner = trustfly::planner::loadPlannerConfig(config_path);
    if (!method.empty()) {
      configs.planner.mode = trustfly::mission::parseMethod(method);
    }
    trustfly::planner::validatePlannerConfig(configs.planner);
  } catch (const trustfly::ConfigError& e) {
    std::fprintf(stderr, "trustfly-planner: config error: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "trustfly-planner: --method: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-planner: config error: %s\n", e.what());
    return 2;
  }

  struct sigaction action {};
  action.sa_handler = onSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  try {
    trustfly::planner_node::PlannerNode node(configs, options);
    std::printf("trustfly-planner: ready\n");
    std::fflush(stdout);
    node.start();
    while (!g_stop.load() && !node.failed()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    node.stop();
    std::printf("trustfly-planner: %s\n", node.summary().c_str());
    std::fflush(stdout);
    if (node.failed()) {
      std::fprintf(stderr, "trustfly-planner: %s\n", node.failure().c_str());
      return 1;
    }
    return 0;
  } catch (const trustfly::ConfigError& e) {
    std::fprintf(stderr, "trustfly-planner: config error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-planner: %s\n", e.what());
    return 1;
  }
}
