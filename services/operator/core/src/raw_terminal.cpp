#include "trustfly/operator/raw_terminal.hpp"

#include <poll.h>
#include <unistd.h>

#include <cerrno>

namespace trustfly::op {

RawTerminal::RawTerminal(int fd) : fd_(fd) {
  if (::isatty(fd_) == 1 && ::tcgetattr(fd_, &saved_) == 0) {
    struct termios raw = saved_;
    raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO | ISIG | IEXTEN);
    raw.c_iflag &= ~static_cast<tcflag_t>(IXON | ICRNL);
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    raw_ = ::tcsetattr(fd_, TCSANOW, &raw) == 0;
  }
}

RawTerminal::~RawTerminal() {
  if (raw_) {
    ::tcsetattr(fd_, TCSANOW, &saved_);
  }
}

int RawTerminal::read(unsigned char* buffer, std::size_t capacity, int timeout_ms) {
  struct pollfd pfd {};
  pfd.fd = fd_;
  pfd.events = POLLIN;
  const int ready = ::poll(&pfd, 1, timeout_ms);
  if (ready < 0) {
    return errno == EINTR ? 0 : -1;
  }
  if (ready == 0) {
    return 0;
  }
  const ssize_t n = ::read(fd_, buffer, capacity);
  if (n < 0) {
    return (errno == EINTR || errno == EAGAIN) ? 0 : -1;
  }
  if (n == 0) {
    // poll said readable but nothing came: end of file (pipe closed) or hang-up.
    return -1;
  }
  return static_cast<int>(n);
}

}  // namespace trustfly::op
