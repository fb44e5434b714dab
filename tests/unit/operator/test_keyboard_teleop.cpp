#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <sstream>
#include <string>
#include <vector>

#include "trustfly/operator/keyboard_teleop.hpp"
#include "trustfly/operator/raw_terminal.hpp"

namespace trustfly::op {
namespace {

std::vector<Key> decodeAll(KeyDecoder* decoder, const std::string& bytes) {
  std::vector<Key> keys;
  for (unsigned char b : bytes) {
    const Key k = decoder->feed(b);
    if (k != Key::kNone) keys.push_back(k);
  }
  return keys;
}

TEST(KeyDecoder, DecodesArrowsWasdAndControlKeys) {
  KeyDecoder d;
  EXPECT_EQ(decodeAll(&d, "\x1b[A\x1b[B\x1b[C\x1b[D"),
            (std::vector<Key>{Key::kForward, Key::kBackward, Key::kTurnRight, Key::kTurnLeft}));
  EXPECT_EQ(decodeAll(&d, "\x1bOA\x1bOD"), (std::vector<Key>{Key::kForward, Key::kTurnLeft}));
  EXPECT_EQ(decodeAll(&d, "wasd rf+-cq"),
            (std::vector<Key>{Key::kForward, Key::kTurnLeft, Key::kBackward, Key::kTurnRight,
                              Key::kStop, Key::kClimb, Key::kDescend, Key::kStepUp, Key::kStepDown,
                              Key::kCentreTurn, Key::kQuit}));
  EXPECT_EQ(decodeAll(&d, "\x1b[5~\x1b[6~\x1b[1;5A"),
            (std::vector<Key>{Key::kClimb, Key::kDescend, Key::kForward}));
  EXPECT_EQ(decodeAll(&d, "\x03"), (std::vector<Key>{Key::kQuit}));
}

TEST(KeyDecoder, SequenceSplitAcrossReadsIsReassembled) {
  KeyDecoder d;
  EXPECT_TRUE(decodeAll(&d, "\x1b").empty());
  EXPECT_TRUE(decodeAll(&d, "[").empty());
  EXPECT_EQ(decodeAll(&d, "D"), (std::vector<Key>{Key::kTurnLeft}));
  // a lone ESC before a sequence, and Alt+w, still decode
  EXPECT_EQ(decodeAll(&d, "\x1b\x1b[C\x1bw"), (std::vector<Key>{Key::kTurnRight, Key::kForward}));
}

TEST(KeyboardTeleop, StepsLatchAndClampAtLimits) {
  KeyboardTeleop teleop;  // steps 0.25; v_x in [0, 2], |w| <= 1, |v_z| <= 0.75
  for (int i = 0; i < 12; ++i) teleop.apply(Key::kForward);
  EXPECT_DOUBLE_EQ(teleop.command().forward_mps, 2.0);
  EXPECT_FALSE(teleop.apply(Key::kForward));  // at the limit: no change
  teleop.apply(Key::kTurnLeft);
  teleop.apply(Key::kTurnLeft);
  EXPECT_DOUBLE_EQ(teleop.command().yaw_rate_radps, 0.5);
  for (int i = 0; i < 10; ++i) teleop.apply(Key::kTurnRight);
  EXPECT_DOUBLE_EQ(teleop.command().yaw_rate_radps, -1.0);
  for (int i = 0; i < 10; ++i) teleop.apply(Key::kDescend);
  EXPECT_DOUBLE_EQ(teleop.command().vertical_mps, -0.75);
  teleop.apply(Key::kCentreTurn);
  EXPECT_EQ(teleop.command(), (StickCommand{2.0, 0.0, 0.0}));
  EXPECT_TRUE(teleop.apply(Key::kStop));
  EXPECT_EQ(teleop.command(), centredStick());
  EXPECT_FALSE(teleop.apply(Key::kBackward));  // no reverse below min_forward_mps = 0
}

TEST(KeyboardTeleop, StepScaleChangesStepSizeWithinBounds) {
  KeyboardTeleop teleop;
  teleop.apply(Key::kStepUp);
  teleop.apply(Key::kStepUp);  // capped at x2
  EXPECT_DOUBLE_EQ(teleop.stepScale(), 2.0);
  teleop.apply(Key::kForward);
  EXPECT_DOUBLE_EQ(teleop.command().forward_mps, 0.5);
  teleop.apply(Key::kStepDown);
  teleop.apply(Key::kStepDown);
  teleop.apply(Key::kStepDown);  // capped at x0.5
  EXPECT_DOUBLE_EQ(teleop.stepScale(), 0.5);
  teleop.apply(Key::kForward);
  EXPECT_DOUBLE_EQ(teleop.command().forward_mps, 0.625);
}

TEST(KeyboardTeleop, QuitCentresTheStick) {
  KeyboardTeleop teleop;
  teleop.apply(Key::kForward);
  teleop.apply(Key::kQuit);
  EXPECT_TRUE(teleop.quitRequested());
  EXPECT_EQ(teleop.command(), centredStick());
}

TEST(KeyboardTeleop, LegendNamesEveryKey) {
  const std::string legend = keyboardLegend(KeyboardTeleopConfig{});
  for (const char* needle : {"Up", "w", "Down", "Left", "Right", "PgUp", "space", "q", "2.00"}) {
    EXPECT_NE(legend.find(needle), std::string::npos) << needle;
  }
}

TEST(RawTerminal, PutsAPseudoTerminalInRawModeAndRestoresIt) {
  int master = -1, slave = -1;
  ASSERT_EQ(openpty(&master, &slave, nullptr, nullptr, nullptr), 0);
  struct termios before {};
  ASSERT_EQ(tcgetattr(slave, &before), 0);
  ASSERT_NE(before.c_lflag & ICANON, 0u);
  {
    RawTerminal terminal(slave);
    ASSERT_TRUE(terminal.isRaw());
    struct termios now {};
    ASSERT_EQ(tcgetattr(slave, &now), 0);
    EXPECT_EQ(now.c_lflag & (ICANON | ECHO), 0u);
    // WHEN an arrow key is typed without a newline
    ASSERT_EQ(write(master, "\x1b[D", 3), 3);
    unsigned char buffer[16];
    int got = 0;
    for (int tries = 0; tries < 20 && got < 3; ++tries) {
      const int n = terminal.read(buffer + got, sizeof(buffer) - got, 100);
      ASSERT_GE(n, 0);
      got += n;
    }
    // THEN it arrives at once (non-canonical) and decodes to "turn left"
    ASSERT_EQ(got, 3);
    KeyDecoder d;
    Key k = Key::kNone;
    for (int i = 0; i < got; ++i) k = d.feed(buffer[i]);
    EXPECT_EQ(k, Key::kTurnLeft);
    EXPECT_EQ(terminal.read(buffer, sizeof(buffer), 10), 0);  // timeout, nothing pending
  }
  struct termios after {};
  ASSERT_EQ(tcgetattr(slave, &after), 0);
  EXPECT_NE(after.c_lflag & ICANON, 0u);
  EXPECT_NE(after.c_lflag & ECHO, 0u);
  close(master);
  close(slave);
}

// Reads from the pty master until `needle` has been seen or ~5 s pass.
// Reads until `needle` has appeared and the line holding it is complete (the demo may be
// preempted mid-line: the quit line once arrived as "... v_z=+0.00 m" and "/s" later).
bool readUntil(int fd, std::string* output, const std::string& needle) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  auto complete = [&] {
    const std::size_t at = output->find(needle);
    return at != std::string::npos && output->find('\n', at) != std::string::npos;
  };
  while (!complete()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    struct pollfd p {
      fd, POLLIN, 0
    };
    if (poll(&p, 1, 100) <= 0) continue;
    char buffer[512];
    const ssize_t n = read(fd, buffer, sizeof(buffer));
    if (n <= 0) return complete();  // EIO once the child exits
    output->append(buffer, static_cast<size_t>(n));
  }
  return true;
}

std::vector<std::string> commandLines(const std::string& output) {
  std::vector<std::string> lines;
  std::istringstream in(output);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.rfind("cmd ", 0) == 0 || line.rfind("quit", 0) == 0) lines.push_back(line);
  }
  return lines;
}

TEST(KeyboardDemo, DrivenThroughAPseudoTerminalPrintsTheExpectedCommands) {
  // GIVEN the demo executable running on a pseudo-terminal, as over SSH
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, nullptr, nullptr);
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl(TRUSTFLY_KEYBOARD_DEMO, TRUSTFLY_KEYBOARD_DEMO, static_cast<char*>(nullptr));
    _exit(127);
  }
  std::string output;
  ASSERT_TRUE(readUntil(master, &output, "ready")) << output;
  EXPECT_NE(output.find("space"), std::string::npos) << "legend shown";
  // WHEN keys are typed: w, w, Up, a, Right, r, x (unknown), space, q
  const std::string keys = "ww\x1b[Aa\x1b[Crx q";
  ASSERT_EQ(write(master, keys.data(), keys.size()), static_cast<ssize_t>(keys.size()));
  ASSERT_TRUE(readUntil(master, &output, "quit v_x")) << output;
  // THEN one line per command change, with the input count, and quit leaves the stick centred
  const std::vector<std::string> expected = {
      "cmd 1 inputs=1 v_x=+0.25 m/s  w=+0.00 rad/s  v_z=+0.00 m/s",
      "cmd 2 inputs=2 v_x=+0.50 m/s  w=+0.00 rad/s  v_z=+0.00 m/s",
      "cmd 3 inputs=3 v_x=+0.75 m/s  w=+0.00 rad/s  v_z=+0.00 m/s",
      "cmd 4 inputs=4 v_x=+0.75 m/s  w=+0.25 rad/s  v_z=+0.00 m/s",
      "cmd 5 inputs=5 v_x=+0.75 m/s  w=+0.00 rad/s  v_z=+0.00 m/s",
      "cmd 6 inputs=6 v_x=+0.75 m/s  w=+0.00 rad/s  v_z=+0.25 m/s",
      "cmd 7 inputs=7 v_x=+0.00 m/s  w=+0.00 rad/s  v_z=+0.00 m/s",
      "quit v_x=+0.00 m/s  w=+0.00 rad/s  v_z=+0.00 m/s",
  };
  EXPECT_EQ(commandLines(output), expected) << output;
  int status = 0;
  for (int i = 0; i < 50 && waitpid(pid, &status, WNOHANG) == 0; ++i) usleep(100000);
  if (waitpid(pid, &status, WNOHANG) == 0) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    ADD_FAILURE() << "demo did not exit on q";
  }
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  close(master);
}

}  // namespace
}  // namespace trustfly::op
