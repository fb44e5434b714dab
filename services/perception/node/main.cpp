// trustfly-perception: depth clouds in, local ESDF + occupied voxels out, OctoMap saved on exit.
//   trustfly-perception [--config PATH] [--root REPO] [--octomap PATH] [--lockstep] [--help]
// Exit codes: 0 clean stop (SIGINT/SIGTERM), 1 runtime failure, 2 bad flags or config.
#include "perception_node.hpp"

#include "trustfly/common/config.hpp"
#include "trustfly/mission/mission.hpp"

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <thread>

namespace {

std::atomic<bool> g_stop{false};

extern "C" void onSignal(int) { g_stop.store(true); }

void usage(std::FILE* out) {
  std::fprintf(out,
               "usage: trustfly-perception [--config PATH] [--root REPO] [--octomap PATH] "
               "[--lockstep] [--help]\n"
               "  --config PATH   perception config (default: loaded with every mission config "
               "from --root, i.e. %s)\n"
               "  --root REPO     repository root for the mission configs (default %s)\n"
               "  --octomap PATH  save the global OctoMap (.bt) here on exit (overrides "
               "perception.octomap_save_path and save_octomap_on_exit)\n"
               "  --lockstep      accepted for the launch files; the node is purely reactive "
               "(one ESDF per cloud)\n",
               TRUSTFLY_PERCEPTION_DEFAULT_CONFIG, TRUSTFLY_SOURCE_ROOT);
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path;
  std::string root = TRUSTFLY_SOURCE_ROOT;
  std::string octomap_path;
  trustfly::perception::PerceptionNodeOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "trustfly-perception: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--config") config_path = value();
    else if (a == "--root") root = value();
    else if (a == "--octomap") octomap_path = value();
    else if (a == "--lockstep") options.lockstep = true;
    else if (a == "--help" || a == "-h") { usage(stdout); return 0; }
    else {
      std::fprintf(stderr, "trustfly-perception: unknown argument '%s'\n", a.c_str());
      usage(stderr);
      return 2;
    }
  }

  try {
    options.config = config_path.empty()
                         ? trustfly::mission::loadMissionConfigs(root).perception
                         : trustfly::perception::loadPerceptionConfigFile(config_path);
  } catch (const trustfly::ConfigError& e) {
    std::fprintf(stderr, "trustfly-perception: config error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-perception: cannot load config: %s\n", e.what());
    return 2;
  }
  if (octomap_path.empty() && options.config.save_octomap_on_exit) {
    octomap_path = options.config.octomap_save_path;
  }

  struct sigaction action {};
  action.sa_handler = onSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  int code = 0;
  try {
    trustfly::dds::Participant participant(
        trustfly::dds::ParticipantOptions::named("trustfly-perception"));
    trustfly::perception::PerceptionNode node(participant, options);
    std::fprintf(stderr, "trustfly-perception: domain %d, %s\n", participant.domainId(),
                 participant.transportSummary().c_str());
    std::printf("trustfly-perception: ready\n");
    std::fflush(stdout);
    node.start();
    while (!g_stop.load() && !node.failed()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    node.stop();
    if (node.failed()) {
      std::fprintf(stderr, "trustfly-perception: runtime failure: %s\n", node.failure().c_str());
      code = 1;
    }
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
    std::printf("trustfly-perception: %s\n", node.summary().c_str());
    std::fflush(stdout);
  } catch (const trustfly::ConfigError& e) {
    std::fprintf(stderr, "trustfly-perception: config error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-perception: %s\n", e.what());
    return 1;
  }
  return code;
}
