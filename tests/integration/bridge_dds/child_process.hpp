// The bridge tests' child processes: the bridge, and the JavaScript client.
#pragma once

#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <vector>

extern char** environ;

namespace trustfly::bridge::bridge_test {

// A child process (args[0] is the executable) with its stdout on a pipe.
class Child {
 public:
  explicit Child(std::vector<std::string> args) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    int fds[2];
    EXPECT_EQ(pipe(fds), 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    posix_spawn_file_actions_addclose(&actions, fds[1]);
    EXPECT_EQ(posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    fd_ = fds[0];
  }
  ~Child() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (fd_ >= 0) close(fd_);
  }
  bool waitFor(const std::string& text, double timeout_s) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (out_.find(text) == std::string::npos) {
      const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
      if (ms <= 0 || !readSome(static_cast<int>(ms))) return false;
    }
    return true;
  }
  bool running() {
    if (exited_) return false;
    if (waitpid(pid_, &status_, WNOHANG) != pid_) return true;
    exited_ = true;
    return false;
  }
  // SIGTERM, then the exit code (-1 if killed by a signal or still running after timeout_s).
  int terminate(double timeout_s = 10.0) {
    kill(pid_, SIGTERM);
    return wait(timeout_s);
  }
  // The exit code once the process ends by itself (-1 as above).
  int wait(double timeout_s) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < deadline) {
      readSome(50);
      if (!running()) {
        while (readSome(50)) {
        }
        return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
      }
    }
    return -1;
  }
  const std::string& out() const { return out_; }

 private:
  bool readSome(int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return false;
    char buf[4096];
    const ssize_t n = read(fd_, buf, sizeof(buf));
    if (n <= 0) return false;
    out_.append(buf, static_cast<size_t>(n));
    return true;
  }
  pid_t pid_{-1};
  int fd_{-1};
  bool exited_{false};
  int status_{0};
  std::string out_;
};

}  // namespace trustfly::bridge::bridge_test
