// trustfly-sim: the simulator service (SPEC 3.2, docs/loop.md). See services/sim/README.md.
#include "sim_node.hpp"

#include "trustfly/common/config.hpp"
#include "trustfly/simulator/forest_generator.hpp"

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop.store(true); }

void usage(std::FILE* to) {
  std::fprintf(to,
               "usage: trustfly-sim [--forest sparse|medium|dense] [--seed S]\n"
               "                    [--speed lockstep|realtime|N] [--lockstep] [--timeout-s T]\n"
               "                    [--out DIR] [--root REPO] [--config SIMULATOR_YAML]\n"
               "                    [--method NAME] [--pilot N] [--wait-subscribers K]\n"
               "                    [--wait-timeout-s W]\n");
}

}  // namespace

int main(int argc, char** argv) {
  trustfly::sim::SimNodeOptions options;
  options.id.forest = "dense";
  std::string root = TRUSTFLY_SOURCE_ROOT, config_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "trustfly-sim: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--forest") options.id.forest = value();
      else if (a == "--seed") options.id.seed = std::stoull(value());
      else if (a == "--method") options.id.method = value();
      else if (a == "--pilot") options.id.pilot = std::stoi(value());
      else if (a == "--out") options.out_dir = value();
      else if (a == "--root") root = value();
      else if (a == "--config") config_path = value();
      else if (a == "--timeout-s") options.timeout_s = std::stod(value());
      else if (a == "--wait-subscribers") options.wait_subscribers = std::stoi(value());
      else if (a == "--wait-timeout-s") options.lockstep_wait_timeout_s = std::stod(value());
      else if (a == "--lockstep") options.lockstep = true;
      else if (a == "--speed") {
        const std::string s = value();
        options.lockstep = s == "lockstep";
        options.speed_factor = (s == "lockstep" || s == "realtime") ? 1.0 : std::stod(s);
      } else if (a == "--help" || a == "-h") {
        usage(stdout);
        return 0;
      } else {
        std::fprintf(stderr, "trustfly-sim: unknown argument '%s'\n", a.c_str());
        usage(stderr);
        return 2;
      }
    } catch (const std::exception&) {
      std::fprintf(stderr, "trustfly-sim: bad value for %s\n", a.c_str());
      return 2;
    }
  }
  if (!(options.speed_factor > 0.0) || options.wait_subscribers < 0 || options.id.pilot < 1 ||
      options.timeout_s < 0.0 || !(options.lockstep_wait_timeout_s > 0.0)) {
    std::fprintf(stderr, "trustfly-sim: --speed N needs N > 0, --wait-subscribers K >= 0, "
                         "--pilot N >= 1, --timeout-s T >= 0, --wait-timeout-s W > 0\n");
    return 2;
  }
  try {
    trustfly::simulator::parseDensity(options.id.forest);
    trustfly::mission::parseMethod(options.id.method);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "trustfly-sim: %s\n", e.what());
    return 2;
  }
  trustfly::mission::MissionConfigs configs;
  try {
    configs = trustfly::mission::loadMissionConfigs(root);
    if (!config_path.empty()) {
      configs.simulator = trustfly::simulator::loadSimulatorConfig(config_path);
    }
  } catch (const trustfly::ConfigError& e) {
    std::fprintf(stderr, "trustfly-sim: config error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-sim: cannot load the configs under %s: %s\n", root.c_str(),
                 e.what());
    return 2;
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  try {
    trustfly::sim::SimNode node(configs, options);
    std::printf("trustfly-sim: ready\n");
    std::fflush(stdout);
    const auto t0 = std::chrono::steady_clock::now();
    const trustfly::sim::RunOutcome outcome = node.run(g_stop);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    int code = 0;
    if (outcome == trustfly::sim::RunOutcome::kNoSubscribers) {
      std::fprintf(stderr, "trustfly-sim: subscribers missing %s\n", node.failure().c_str());
      code = 1;
    } else {
      if (outcome == trustfly::sim::RunOutcome::kSimulatorFailed) {
        std::fprintf(stderr, "trustfly-sim: %s\n", node.failure().c_str());
        code = 1;
      }
      if (!node.writeReports()) code = 1;
      const trustfly::mission::FlightMetrics m = node.metrics();
      std::fputs(trustfly::mission::formatSummary(m, wall_s).c_str(), stdout);
    }
    std::printf("%s\n", node.counters().line().c_str());
    std::fflush(stdout);
    return code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-sim: %s\n", e.what());
    return 1;
  }
}
