// trustfly-keyboard-demo: the keyboard teleop in a terminal (works over SSH). Prints the legend,
// then one line per command change: "cmd <seq> inputs=<n> v_x=... w=... v_z=...". Quit with q.
// The operator node later publishes the same command as OperatorInput.
#include <unistd.h>

#include <cstdio>

#include "trustfly/operator/input_counter.hpp"
#include "trustfly/operator/keyboard_teleop.hpp"
#include "trustfly/operator/raw_terminal.hpp"

int main() {
  using namespace trustfly::op;
  const KeyboardTeleop::Config config;
  KeyboardTeleop teleop(config);
  InputCounter counter(StickDeadBand{0.01, 0.01, 0.01});
  RawTerminal terminal(STDIN_FILENO);
  std::printf("%s", keyboardLegend(config).c_str());
  std::printf("ready %s\n", formatCommand(teleop.command()).c_str());
  std::fflush(stdout);
  KeyDecoder decoder;
  unsigned char buffer[64];
  unsigned long long sequence = 0;
  while (!teleop.quitRequested()) {
    const int n = terminal.read(buffer, sizeof(buffer), 100);
    if (n < 0) {
      break;  // end of input
    }
    if (n == 0) {
      decoder.flush();  // a lone ESC
      continue;
    }
    for (int i = 0; i < n && !teleop.quitRequested(); ++i) {
      const Key key = decoder.feed(buffer[i]);
      if (key == Key::kNone) {
        continue;
      }
      if (teleop.apply(key)) {
        counter.observe(teleop.command());
        std::printf("cmd %llu inputs=%llu %s\n", ++sequence,
                    static_cast<unsigned long long>(counter.count()),
                    formatCommand(teleop.command()).c_str());
        std::fflush(stdout);
      }
    }
  }
  std::printf("quit %s\n", formatCommand(teleop.command()).c_str());
  std::fflush(stdout);
  return 0;
}
