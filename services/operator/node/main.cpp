// trustfly-operator: publishes the pilot's stick command as OperatorInput at every cycle tick.
//   trustfly-operator --pilot synthetic:N|keyboard|ros2|joystick [--seed S] [--config PATH]
//                     [--joystick-config PATH] [--root REPO] [--lockstep] [--trace PATH]
//                     [--world-timeout SECONDS] [--help] [--status-file PATH]
// Exit codes (trustfly/common/service.hpp): 0 on a clean stop (SIGINT/SIGTERM, or q in keyboard
// mode), 1 on a runtime failure (also: SDL cannot start in joystick mode), 2 on bad flags or
// config.
#include "operator_node.hpp"

#include "trustfly/common/config.hpp"
#include "trustfly/common/service.hpp"
#include "trustfly/dds/service_main.hpp"
#include "trustfly/dds/participant.hpp"
#include "trustfly/operator/joystick_config.hpp"
#include "trustfly/operator/joystick_input.hpp"
#include "trustfly/operator/raw_terminal.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

namespace {

namespace service = trustfly::service;

bool parsePilot(const std::string& v, trustfly::op::OperatorNodeOptions* o) {
  using trustfly::op::PilotKind;
  if (v == "keyboard") {
    o->kind = PilotKind::kKeyboard;
  } else if (v == "ros2") {
    o->kind = PilotKind::kRos2;
  } else if (v == "joystick") {
    o->kind = PilotKind::kJoystick;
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

// --pilot joystick: polls the controller at 100 Hz on this thread (SDL's events are pumped on
// the thread that started its subsystem) and hands each state to the node, which publishes it.
void runJoystick(trustfly::op::JoystickInput& joystick, trustfly::op::OperatorNode& node,
                 const std::atomic<bool>& stop) {
  std::uint64_t connects = 0, disconnects = 0;
  bool first = true;
  while (!stop.load() && !node.failed()) {
    joystick.poll();
    const trustfly::op::JoystickStatus& s = joystick.status();
    if (s.disconnects != disconnects) {
      disconnects = s.disconnects;
      std::fprintf(stderr, "trustfly-operator: joystick: controller removed: stick centred\n");
    }
    if (s.connects != connects) {
      connects = s.connects;
      std::fprintf(stderr, "trustfly-operator: joystick: opened '%s'\n",
                   joystick.controllerName().c_str());
    }
    if (first && !s.connected) {
      std::fprintf(stderr,
                   "trustfly-operator: joystick: no game controller: stick centred until one is "
                   "plugged in\n");
    }
    first = false;
    node.onJoystick(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace trustfly;
  op::OperatorNodeOptions options;
  std::string config_path = TRUSTFLY_OPERATOR_CONFIG;
  std::string joystick_config_path = TRUSTFLY_JOYSTICK_CONFIG;
  std::string root = TRUSTFLY_SOURCE_ROOT;
  bool have_pilot = false;
  service::Flags flags("trustfly-operator",
                       "--pilot synthetic:N|keyboard|ros2|joystick [--seed S] [--config PATH] "
                       "[--joystick-config PATH] [--root REPO] [--lockstep] [--trace PATH] "
                       "[--world-timeout SECONDS]");
  flags.value("--pilot", "P",
              "synthetic:N (services/operator/config/pilots.yaml), keyboard (this terminal), "
              "ros2 (geometry_msgs/Twist on /cmd_vel) or joystick (a game controller on this "
              "machine)",
              [&](const std::string& v) {
                if (!parsePilot(v, &options)) {
                  throw std::invalid_argument("'" + v +
                                              "' is not synthetic:N, keyboard, ros2 or joystick");
                }
                have_pilot = true;
              });
  flags.value("--seed", "S", "mission seed of the synthetic pilot (default: the ForestWorld's)",
              [&](const std::string& v) {
                options.seed = static_cast<std::uint64_t>(service::parseInteger(
                    v, 0, std::numeric_limits<long long>::max()));
              });
  flags.value("--config", "PATH",
              std::string("operator config (default ") + TRUSTFLY_OPERATOR_CONFIG + ")",
              [&](const std::string& v) { config_path = v; });
  flags.value("--joystick-config", "PATH",
              std::string("joystick: axis map, buttons, scales (default ") +
                  TRUSTFLY_JOYSTICK_CONFIG + ")",
              [&](const std::string& v) { joystick_config_path = v; });
  flags.value("--root", "REPO", "repository root for the mission configs",
              [&](const std::string& v) { root = v; });
  flags.flag("--lockstep", "act on every cycle tick in order (docs/loop.md)",
             [&] { options.lockstep = true; });
  flags.value("--trace", "PATH", "synthetic: per-cycle CSV incl. the pilot's own trust",
              [&](const std::string& v) { options.trace_path = v; });
  flags.value("--world-timeout", "S", "synthetic: wait this long for ForestWorld (default 30)",
              [&](const std::string& v) {
                options.world_timeout_s = service::parseNumber(v, 1e-3, 1e6);
              });
  if (const auto rc = flags.parse(argc, argv)) return *rc;
  if (!have_pilot) {
    std::fprintf(stderr, "trustfly-operator: --pilot is required\n");
    flags.usage(stderr);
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
  op::JoystickConfig joystick_config;
  try {
    mission = mission::loadMissionConfigs(root);
    // The loader treats an absent section as "all defaults"; a node given the wrong file must
    // say so instead of flying with defaults.
    const YAML::Node file = loadYamlFile(config_path);
    if (!file || !file.IsMap() || !file["operator"]) {
      throw ConfigError(config_path + ": operator: required section is missing");
    }
    config = op::loadOperatorConfigFile(config_path);
    if (options.kind == op::PilotKind::kJoystick) {
      joystick_config = op::loadJoystickConfigFile(joystick_config_path);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-operator: config error: %s\n", e.what());
    return 2;
  }

  service::installSignalHandlers();
  return trustfly::dds::runGuarded("trustfly-operator", [&]() -> int {
    trustfly::dds::Participant participant(
        trustfly::dds::ParticipantOptions::named("trustfly-operator"));
    std::unique_ptr<op::OperatorNode> node;
    try {
      node = std::make_unique<op::OperatorNode>(participant, options, mission, config);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "trustfly-operator: %s\n", e.what());
      return 2;
    }
    std::unique_ptr<op::JoystickInput> joystick;
    if (options.kind == op::PilotKind::kJoystick) {
      // SDL starts before "ready": a service that cannot read a controller is not ready.
      joystick = std::make_unique<op::JoystickInput>(joystick_config, config.human.limits,
                                                     config.human.dead_band);
      std::fprintf(stderr,
                   "trustfly-operator: joystick: hold %s to fly, %s for turbo (%s)\n",
                   joystick_config.deadman_button.c_str(), joystick_config.turbo_button.c_str(),
                   joystick_config_path.c_str());
    }
    service::NodeHooks hooks;
    hooks.run = [&](const std::atomic<bool>& stop) {
      node->start();
      if (options.kind == op::PilotKind::kJoystick) {
        runJoystick(*joystick, *node, stop);
      } else if (options.kind == op::PilotKind::kKeyboard) {
        // The raw-terminal loop runs here; the node thread publishes at the cycle ticks.
        op::RawTerminal terminal(STDIN_FILENO);
        std::fprintf(stderr, "%s", op::keyboardLegend(config.keyboard).c_str());
        op::KeyDecoder decoder;
        unsigned char buffer[64];
        while (!stop.load() && !node->failed() && !node->quitRequested()) {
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
        while (!stop.load() && !node->failed()) {
          std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
      }
      node->stop();
      return 0;
    };
    hooks.failed = [&] { return node->failed(); };
    hooks.failure = [&] { return node->failure(); };
    hooks.summary = [&] { return node->summary(); };
    hooks.health = [&] { return trustfly::dds::healthOf(node->summary(), participant); };
    return service::runNode(flags, hooks);
  });
}
