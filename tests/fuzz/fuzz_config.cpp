// libFuzzer target: arbitrary bytes as a config file, given to every service's YAML loader the
// way its main() calls it. A ConfigError (naming the key or the file) is the only failure
// allowed: any other exception escaping, a crash, a hang or an ASan / UBSan report is a bug.
// The seed corpus (corpus/config) holds the repository's config files and broken variants, so
// every input reaches the loader it was made for past the unknown-section check.
#include "trustfly/common/config.hpp"
#include "trustfly/mission/mission.hpp"
#include "trustfly/operator/operator_config.hpp"
#include "trustfly/operator/pilot_profile.hpp"
#include "trustfly/perception/perception_config.hpp"
#include "trustfly/planner/planner_config.hpp"
#include "trustfly/simulator/simulator.hpp"
#include "trustfly/trust/trust_model.hpp"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

namespace {

template <typename F>
void load(F&& f) {
  try {
    f();
  } catch (const trustfly::ConfigError&) {
    // rejected with a message: fine
  }
}

const std::string& scratchFile() {
  static const std::string path =
      "/tmp/trustfly_fuzz_config_" + std::to_string(static_cast<long>(::getpid())) + ".yaml";
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = scratchFile();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return 0;
  if (size > 0) std::fwrite(data, 1, size, f);
  std::fclose(f);

  namespace simulator = trustfly::simulator;
  namespace perception = trustfly::perception;
  namespace trust = trustfly::trust;
  namespace planner = trustfly::planner;
  namespace op = trustfly::op;
  namespace mission = trustfly::mission;
  load([&] { (void)simulator::loadSimulatorConfig(path); });
  load([&] { (void)perception::loadPerceptionConfigFile(path); });
  load([&] { (void)trust::loadTrustConfigFile(path); });
  load([&] { planner::validatePlannerConfig(planner::loadPlannerConfig(path)); });
  load([&] { (void)op::loadOperatorConfigFile(path); });
  load([&] { (void)op::loadPilotProfiles(path); });
  load([&] { (void)mission::loadLoopConfig(path); });
  return 0;
}
