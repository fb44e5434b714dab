// trustfly-operator: publishes the pilot's stick command as OperatorInput at every cycle tick.
//   trustfly-operator --pilot synthetic:N|keyboard|ros2 [--seed S] [--config PATH] [--root REPO]
//                     [--lockstep] [--trace PATH] [--world-timeout SECONDS] [--help]
// Exit: 0 on a clean stop (SIGINT/SIGTERM, or q in keyboard mode), 1 on a runtime failure,
// 2 on bad flags or config.
#include "operator_node.hpp"

#include "trustfly/common/config.hpp"
#include "trustfly/dds/participant.hpp"
#include "trustfly/operator/raw_terminal.hpp"

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

namespace {

volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

void usage(std::FILE* out) {
  std::fprintf(out,
               "usage: trustfly-operator --pilot synthetic:N|keyboard|ros2 [--seed S]\n"
               "                         [--config PATH] [--root REPO] [--lockstep]\n"
               "                         [--trace PATH] [--world-timeout SECONDS]\n"
               "  --pilot synthetic:N  synthetic pilot N (1-based, services/operator/config/"
               "pilots.yaml)\n"
               "          keyboard     keyboard teleop on this terminal (stdin must be a tty)\n"
               "          ros2         geometry_msgs/Twist on /cmd_vel (teleop_twist_*)\n"
               "  --seed S             mission seed of the synthetic pilot (default: the "
               "ForestWorld's seed)\n"
               "  --config PATH        operator config (default %s)\n"
               "  --root REPO          repository root for the mission configs (default %s)\n"
               "  --lockstep           act on every cycle tick in order (docs/loop.md)\n"
               "  --trace PATH         synthetic: per-cycle CSV incl. the pilot's own trust\n"
               "  --world-timeout S    synthetic: wait this long for ForestWorld (default 30)\n",
               TRUSTFLY_OPERATOR_CONFIG, TRUSTFLY_SOURCE_ROOT);
}

bool parsePilot(const std::string& v, trustfly::op::OperatorNodeOptions* o) {
  using trustfly::op::PilotKind;
  if (v == "keyboard") {
    o->kind = PilotKind::kKeyboard;
  } else if (v == "ros2") {
    o->kind = PilotKind::kRos2;
  } else if (v.rfind("synthetic:", 0) == 0) {
    o->kind = PilotKind::kSynthetic;
    const std::string n = v.substr(10);
    if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos) return false;
    o->synthetic_pilot = std::stoi(n);
  } else {
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace trustfly;
  op::OperatorNodeOptions options;
  std::string config_path = TRUSTFLY_OPERATOR_CONFIG;
  std::string root = TRUSTFLY_SOURCE_ROOT;
  bool have_pilot = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "trustfly-operator: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--pilot") {
        const std::string v = value();
        if (!parsePilot(v, &options)) {
          std::fprintf(stderr, "trustfly-operator: --pilot '%s' is not synthetic:N, keyboard or ros2\n",
                       v.c_str());
          return 2;
        }
        have_pilot = true;
      } else if (a == "--seed") {
        options.seed = std::stoull(value());
      } else if (a == "--config") {
        config_path = value();
      } else if (a == "--root") {
        root = value();
      } else if (a == "--lockstep") {
        options.lockstep = true;
      } else if (a == "--trace") {
        options.trace_path = value();
      } else if (a == "--world-timeout") {
        options.world_timeout_s = std::stod(value());
        if (!(options.world_timeout_s > 0.0)) throw std::invalid_argument("timeout");
      } else if (a == "--help" || a == "-h") {
        usage(stdout);
        return 0;
      } else {
        std::fprintf(stderr, "trustfly-operator: unknown argument '%s'\n", a.c_str());
        usage(stderr);
        return 2;
      }
    } catch (const std::exception&) {
      std::fprintf(stderr, "trustfly-operator: bad value for %s\n", a.c_str());
      return 2;
    }
  }
  if (!have_pilot) {
    std::fprintf(stderr, "trustfly-operator: --pilot is required\n");
    usage(stderr);
    return 2;
  }
  if (options.kind == op::PilotKind::kKeyboard && ::isatty(STDIN_FILENO) != 1) {
    std::fprintf(stderr,
                 "trustfly-operator: --pilot keyboard needs a terminal on stdin (run it in an "
                 "interactive shell or over ssh -t; use --pilot ros2 for piped/remote teleop)\n");
    return 2;
  }

  mission::MissionConfigs mission;
  op::OperatorConfig config;
  try {
    mission = mission::loadMissionConfigs(root);
    // The loader treats an absent section as "all defaults"; a node given the wrong file must
    // say so instead of flying with defaults.
    const YAML::Node file = loadYamlFile(config_path);
    if (!file || !file.IsMap() || !file["operator"]) {
      throw ConfigError(config_path + ": operator: required section is missing");
    }
    config = op::loadOperatorConfigFile(config_path);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "trustfly-operator: config error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-operator: config error: %s\n", e.what());
    return 2;
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  try {
    trustfly::dds::Participant participant(
        trustfly::dds::ParticipantOptions::named("trustfly_operator"));
    std::unique_ptr<op::OperatorNode> node;
    try {
      node = std::make_unique<op::OperatorNode>(participant, options, mission, config);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "trustfly-operator: %s\n", e.what());
      return 2;
    }
    node->start();
    std::printf("trustfly-operator: ready\n");
    std::fflush(stdout);

    if (options.kind == op::PilotKind::kKeyboard) {
      // The raw-terminal loop runs here; the node thread publishes at the cycle ticks.
      op::RawTerminal terminal(STDIN_FILENO);
      std::fprintf(stderr, "%s", op::keyboardLegend(config.keyboard).c_str());
      op::KeyDecoder decoder;
      unsigned char buffer[64];
      while (g_stop == 0 && !node->failed() && !node->quitRequested()) {
        const int n = terminal.read(buffer, sizeof(buffer), 100);
        if (n < 0) break;  // end of input: the terminal went away
        if (n == 0) {
          decoder.flush();  // a lone ESC
          continue;
        }
        for (int k = 0; k < n && !node->quitRequested(); ++k) {
          node->onKey(decoder.feed(buffer[k]));
        }
      }
      std::fprintf(stderr, "\n");
    } else {
      while (g_stop == 0 && !node->failed()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
    node->stop();
    const bool failed = node->failed();
    if (failed) {
      std::fprintf(stderr, "trustfly-operator: %s\n", node->failure().c_str());
    }
    std::printf("%s\n", node->summary().c_str());
    std::fflush(stdout);
    return failed ? 1 : 0;
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "trustfly-operator: config error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-operator: %s\n", e.what());
    return 1;
  }
}
