// trustfly-sim: the simulator service (SPEC 3.2, docs/loop.md). See services/sim/README.md.
// Exit codes (trustfly/common/service.hpp): 0 mission ended or clean stop, 1 runtime failure
// (subscribers missing, physics failed, reports not written), 2 bad flags or config.
#include "sim_node.hpp"

#include "trustfly/common/config.hpp"
#include "trustfly/common/service.hpp"
#include "trustfly/dds/service_main.hpp"
#include "trustfly/simulator/forest_generator.hpp"

#include <chrono>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

namespace service = trustfly::service;

int main(int argc, char** argv) {
  trustfly::sim::SimNodeOptions options;
  options.id.forest = "dense";
  std::string root = TRUSTFLY_SOURCE_ROOT, config_path;
  const double kMax = std::numeric_limits<double>::max();
  service::Flags flags("trustfly-sim",
                       "[--forest sparse|medium|dense] [--seed S] [--speed lockstep|realtime|N]\n"
                       "                    [--lockstep] [--timeout-s T] [--out DIR] [--root REPO]\n"
                       "                    [--config SIMULATOR_YAML] [--method NAME] [--pilot N]\n"
                       "                    [--wait-subscribers K] [--wait-timeout-s W]\n"
                       "                    [--checkpoint PATH] [--plan-watchdog-s S]");
  flags.value("--forest", "F", "sparse | medium | dense (default dense)", [&](const std::string& v) {
    trustfly::simulator::parseDensity(v);
    options.id.forest = v;
  });
  flags.value("--seed", "S", "forest seed", [&](const std::string& v) {
    options.id.seed =
        static_cast<std::uint64_t>(service::parseInteger(v, 0, std::numeric_limits<long long>::max()));
  });
  flags.value("--method", "NAME", "method recorded in metrics.json", [&](const std::string& v) {
    trustfly::mission::parseMethod(v);
    options.id.method = v;
  });
  flags.value("--pilot", "N", "pilot recorded in metrics.json (N of synthetic:N; 0: keyboard, ros2)",
              [&](const std::string& v) {
    options.id.pilot = static_cast<int>(service::parseInteger(v, 0, 1000000));
  });
  flags.value("--out", "DIR", "write metrics.json and timeline.csv there on exit",
              [&](const std::string& v) { options.out_dir = v; });
  flags.value("--root", "REPO", "repository root for the mission configs",
              [&](const std::string& v) { root = v; });
  flags.value("--config", "PATH", "simulator YAML (default: from --root)",
              [&](const std::string& v) { config_path = v; });
  flags.value("--timeout-s", "T", "end the flight after T s of sim time (0: config)",
              [&](const std::string& v) { options.timeout_s = service::parseNumber(v, 0.0, kMax); });
  flags.value("--wait-subscribers", "K", "wait for K subscribers of the state before flying",
              [&](const std::string& v) {
                options.wait_subscribers = static_cast<int>(service::parseInteger(v, 0, 1000));
              });
  flags.value("--wait-timeout-s", "W", "lockstep wait per cycle before proceeding (> 0)",
              [&](const std::string& v) {
                options.lockstep_wait_timeout_s = service::parseNumber(v, 1e-6, kMax);
              });
  flags.value("--checkpoint", "PATH",
              "journal the flight there every cycle tick; if PATH holds this flight's journal, "
              "resume it (a restarted sim continues the flight)",
              [&](const std::string& v) { options.checkpoint_path = v; });
  flags.value("--plan-watchdog-s", "S",
              "brake to a hover when no planner status came for S s of sim time (0: off, "
              "default 0.5)",
              [&](const std::string& v) { options.plan_watchdog_s = service::parseNumber(v, 0.0, kMax); });
  flags.flag("--lockstep", "same as --speed lockstep", [&] { options.lockstep = true; });
  flags.value("--speed", "V", "lockstep | realtime | N (N x real time, N > 0)",
              [&](const std::string& v) {
                options.lockstep = v == "lockstep";
                options.speed_factor = (v == "lockstep" || v == "realtime")
                                           ? 1.0
                                           : service::parseNumber(v, 1e-6, 1e6);
              });
  if (const auto rc = flags.parse(argc, argv)) return *rc;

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

  service::installSignalHandlers();
  return trustfly::dds::runGuarded("trustfly-sim", [&]() -> int {
    trustfly::sim::SimNode node(configs, options);
    std::string why;
    if (!node.openCheckpoint(&why)) {
      std::fprintf(stderr, "trustfly-sim: checkpoint: %s\n", why.c_str());
      return 2;
    }
    service::NodeHooks hooks;
    hooks.run = [&](const std::atomic<bool>& stop) {
      const auto t0 = std::chrono::steady_clock::now();
      const trustfly::sim::RunOutcome outcome = node.run(stop);
      const double wall_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      int code = 0;
      if (outcome == trustfly::sim::RunOutcome::kNoSubscribers) {
        std::fprintf(stderr, "trustfly-sim: subscribers missing %s\n", node.failure().c_str());
        return 1;
      }
      if (outcome == trustfly::sim::RunOutcome::kSimulatorFailed) {
        std::fprintf(stderr, "trustfly-sim: %s\n", node.failure().c_str());
        code = 1;
      }
      if (!node.writeReports()) code = 1;
      std::fputs(trustfly::mission::formatSummary(node.metrics(), wall_s).c_str(), stdout);
      return code;
    };
    hooks.summary = [&] { return node.counters().line(); };
    hooks.health = [&] {
      service::Health h = trustfly::dds::healthOf(node.counters().line(), node.participant());
      h.sim_time_s = node.simTime();
      return h;
    };
    return service::runNode(flags, hooks);
  });
}
