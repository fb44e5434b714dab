// trustfly-mission: one batch flight (all cores in this process, deterministic).
//   trustfly-mission [--forest sparse|medium|dense] [--method trust-aware|trust-unaware]
//                    [--pilot N] [--seed S] [--pilot-style gap|assistive]
//                    [--pilot-trust-coupling X] [--script FILE] [--trust-pin T] [--goal-x M]
//                    [--planner-config FILE] [--out DIR] [--root REPO] [--no-timeline] [--quiet]
// Writes DIR/metrics.json, DIR/timeline.csv, DIR/forest.csv and prints a one-screen summary.
#include "trustfly/common/config.hpp"
#include "trustfly/mission/mission.hpp"

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

namespace {

void usage() {
  std::fprintf(stderr,
               "usage: trustfly-mission [--forest sparse|medium|dense] "
               "[--method trust-aware|trust-unaware] [--pilot N] [--seed S] [--out DIR] "
               "[--root REPO] [--no-timeline] [--quiet]\n"
               "  --pilot-style gap|assistive   synthetic pilot archetype (default gap)\n"
               "  --pilot-trust-coupling X      how strongly its tolerances follow its own trust\n"
               "                                (default 1; 0 = trust-blind)\n"
               "  --script FILE                 scripted commands (CSV t_s,forward_mps,\n"
               "                                yaw_rate_radps,vertical_mps) instead of a pilot\n"
               "  --trust-pin T                 the planner's trust input held at T\n"
               "  --goal-x M                    goal line at x = M (default: the forest's end)\n"
               "  --planner-config FILE         planner.yaml to use instead of the root's\n");
}

bool makeDirs(const std::string& path) {
  std::string partial;
  for (size_t i = 0; i <= path.size(); ++i) {
    if (i == path.size() || path[i] == '/') {
      if (!partial.empty()) mkdir(partial.c_str(), 0755);
    }
    if (i < path.size()) partial += path[i];
  }
  struct stat st {};
  return stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

}  // namespace

int main(int argc, char** argv) {
  trustfly::mission::MissionSetup setup;
  std::string out, root = TRUSTFLY_SOURCE_ROOT, script, planner_config;
  bool quiet = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "trustfly-mission: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--forest") setup.id.forest = value();
      else if (a == "--method") setup.id.method = value();
      else if (a == "--pilot") setup.id.pilot = std::stoi(value());
      else if (a == "--seed") setup.id.seed = std::stoull(value());
      else if (a == "--pilot-style") setup.id.pilot_style = value();
      else if (a == "--pilot-trust-coupling") setup.id.pilot_trust_coupling = std::stod(value());
      else if (a == "--script") script = value();
      else if (a == "--trust-pin") setup.trust_pin = std::stod(value());
      else if (a == "--goal-x") setup.goal_x_m = std::stod(value());
      else if (a == "--planner-config") planner_config = value();
      else if (a == "--out") out = value();
      else if (a == "--root") root = value();
      else if (a == "--no-timeline") setup.keep_timeline = false;
      else if (a == "--quiet") quiet = true;
      else if (a == "--help" || a == "-h") { usage(); return 0; }
      else { std::fprintf(stderr, "trustfly-mission: unknown argument '%s'\n", a.c_str()); usage(); return 2; }
    } catch (const std::exception&) {
      std::fprintf(stderr, "trustfly-mission: bad value for %s\n", a.c_str());
      return 2;
    }
  }
  auto badFlag = [](const char* flag, const std::string& why) {
    std::fprintf(stderr, "trustfly-mission: %s %s\n", flag, why.c_str());
    return 2;
  };
  if (!(setup.id.pilot_trust_coupling >= 0.0 && setup.id.pilot_trust_coupling <= 10.0)) {
    return badFlag("--pilot-trust-coupling", "must be in [0, 10]");
  }
  if (!std::isnan(setup.trust_pin) && !(setup.trust_pin >= 0.0 && setup.trust_pin <= 10.0)) {
    return badFlag("--trust-pin", "must be in [0, 10]");
  }
  if (!(setup.goal_x_m >= 0.0 && setup.goal_x_m <= 1e4)) {
    return badFlag("--goal-x", "must be in (0, 10000] m");
  }
  try {
    trustfly::op::parsePilotStyle(setup.id.pilot_style);
  } catch (const std::exception& e) {
    return badFlag("--pilot-style", e.what());
  }
  try {
    trustfly::mission::parseMethod(setup.id.method);
    if (!script.empty()) setup.script = trustfly::mission::loadCommandScript(script);
    trustfly::mission::MissionConfigs configs = trustfly::mission::loadMissionConfigs(root);
    if (!planner_config.empty()) {
      configs.planner = trustfly::planner::loadPlannerConfig(planner_config);
    }
    const auto t0 = std::chrono::steady_clock::now();
    const trustfly::mission::MissionResult r = trustfly::mission::runBatchMission(setup, configs);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!out.empty()) {
      if (!makeDirs(out)) {
        std::fprintf(stderr, "trustfly-mission: cannot create %s\n", out.c_str());
        return 1;
      }
      trustfly::mission::writeMetricsJson(out + "/metrics.json", r.metrics);
      trustfly::mission::writeForestCsv(out + "/forest.csv", r.world);
      if (setup.keep_timeline) trustfly::mission::writeTimelineCsv(out + "/timeline.csv", r.timeline);
    }
    const auto& m = r.metrics;
    if (!quiet) {
      std::fputs(trustfly::mission::formatSummary(m, wall_s).c_str(), stdout);
    }
    return 0;
  } catch (const trustfly::ConfigError& e) {
    std::fprintf(stderr, "trustfly-mission: config error: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "trustfly-mission: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-mission: %s\n", e.what());
    return 1;
  }
}
