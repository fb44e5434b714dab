// trustfly-pilot-profiles [--count N] [--seed S]: prints the generated pilot profiles as YAML.
// services/operator/config/pilots.yaml is this program's default output.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "trustfly/operator/pilot_profile.hpp"

int main(int argc, char** argv) {
  int count = trustfly::op::kDefaultPilotCount;
  unsigned long long seed = trustfly::op::kDefaultPilotGeneratorSeed;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--count") == 0 && i + 1 < argc) {
      count = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--seed") == 0 && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else {
      std::fprintf(stderr, "usage: %s [--count N] [--seed S]\n", argv[0]);
      return 2;
    }
  }
  if (count < 1 || count > 1000) {
    std::fprintf(stderr, "--count must be in [1, 1000]\n");
    return 2;
  }
  const std::string yaml =
      trustfly::op::pilotProfilesToYaml(trustfly::op::generatePilotProfiles(count, seed), seed);
  std::fwrite(yaml.data(), 1, yaml.size(), stdout);
  return 0;
}
