// RAII raw mode for a terminal (termios): no line buffering, no echo, no signal keys (Ctrl-C
// arrives as a byte and the teleop treats it as quit, so the terminal is always restored).
// Output post-processing stays on, so "\n" still returns the carriage.
#pragma once

#include <termios.h>

#include <cstddef>

namespace trustfly::op {

class RawTerminal {
 public:
  // Puts `fd` (a tty) into raw mode. If fd is not a terminal, isRaw() is false and reads still
  // work (useful for piped input).
  explicit RawTerminal(int fd);
  ~RawTerminal();
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;

  bool isRaw() const { return raw_; }
  // Waits up to timeout_ms for input, then reads up to `capacity` bytes. Returns the number of
  // bytes read, 0 on timeout, -1 on end of file or error.
  int read(unsigned char* buffer, std::size_t capacity, int timeout_ms);

 private:
  int fd_;
  bool raw_{false};
  struct termios saved_ {};
};

}  // namespace trustfly::op
