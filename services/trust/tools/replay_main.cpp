// trustfly-trust-replay: the replay mode of trustfly-trust without DDS (for tests and offline use).
#include <iostream>

#include "trustfly/trust/replay.hpp"

int main(int argc, char** argv) {
  const std::optional<int> rc = trustfly::trust::runTrustCli(argc, argv);
  if (!rc) {
    std::cerr << "usage: trustfly-trust-replay --replay IN.csv --out OUT.csv"
                 " [--config trust.yaml] [--set key=value ...]\n";
    return 2;
  }
  return *rc;
}
