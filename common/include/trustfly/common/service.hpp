// What every trustfly service executable shares (no DDS here): one flag parser with uniform
// errors, the SIGINT/SIGTERM stop flag, the "<name>: ready" line, the exit-code convention and
// the status file the supervisor reads (`orchestration/trustfly status`).
//
// Exit codes of every service:
//   0  clean stop (SIGINT/SIGTERM, or the mission ended)
//   1  runtime failure (the node failed, a DDS error, reports not written)
//   2  bad flags or config (the message names the flag or key)
//
// Status file (--status-file PATH): rewritten atomically (write + rename) every
// --status-period-s seconds (default 0.5) and once more on exit, one JSON object:
//   {"service": "trustfly-planner", "pid": 1234, "state": "starting|ready|stopping|stopped|failed",
//    "uptime_s": 12.5, "sim_time_s": 31.2, "matched": {"rt/trustfly/vehicle_state": 1, ...},
//    "counters": {"cycles": 600, "esdf_malformed": 0, ...}, "detail": "..."}
// `matched` maps each endpoint (topic name) to the number of matched remote endpoints;
// `counters` holds everything the node counted (inputs rejected, samples dropped, ...).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace trustfly::service {

// Declared flags, parsed in order. Values are handed to setters, which may throw
// std::exception (reported as "bad value for --flag: <what>", exit 2).
class Flags {
 public:
  Flags(std::string program, std::string synopsis);

  void value(const std::string& name, const std::string& metavar, const std::string& help,
             std::function<void(const std::string&)> set);
  void flag(const std::string& name, const std::string& help, std::function<void()> set);

  // Parses argv (adds --help, --status-file PATH, --status-period-s S). Returns an exit code to
  // return from main (0 after --help, 2 after an error, message on stderr), or nullopt to run.
  std::optional<int> parse(int argc, const char* const* argv);
  void usage(std::FILE* out) const;

  const std::string& program() const { return program_; }
  const std::string& statusFile() const { return status_file_; }
  double statusPeriodS() const { return status_period_s_; }

 private:
  struct Spec {
    std::string name, metavar, help;
    std::function<void(const std::string&)> set_value;
    std::function<void()> set_flag;
  };
  const Spec* find(const std::string& name) const;

  std::string program_, synopsis_;
  std::vector<Spec> specs_;
  std::string status_file_;
  double status_period_s_{0.5};
};

// Strict conversions for flag values: the whole text must parse and lie in [lo, hi], else
// std::invalid_argument with a message naming the value and the range.
double parseNumber(const std::string& text, double lo, double hi);
long long parseInteger(const std::string& text, long long lo, long long hi);

// What a node reports to the supervisor.
struct Health {
  std::vector<std::pair<std::string, std::uint64_t>> counters;
  std::vector<std::pair<std::string, std::uint64_t>> matched;
  double sim_time_s{-1.0};  // newest sim time the node handled; < 0: none yet
  std::string detail;
};

// A node's summary line is "key=value key=value ..." (what it prints on exit); its integer
// fields become the status counters, in order (a repeated key keeps its first value; fields
// whose value is not a non-negative integer, like update_ms_mean=8.25, are left out).
std::vector<std::pair<std::string, std::uint64_t>> countersFromSummary(const std::string& line);

std::string statusJson(const std::string& service, const std::string& state, double uptime_s,
                       const Health& health);
// Writes `json` to path atomically (temporary file in the same folder, then rename).
// Returns false (and leaves the old file) on an I/O error.
bool writeFileAtomically(const std::string& path, const std::string& text);

// How main() drives a node. Either `run` (blocks until the node is done or `stop` is set, and
// returns the exit code) or `start`/`stop` (the runner waits for a signal or `failed`).
struct NodeHooks {
  std::function<int(const std::atomic<bool>& stop)> run;
  std::function<void()> start;
  std::function<void()> stop;
  std::function<bool()> failed;
  std::function<std::string()> failure;
  std::function<std::string()> summary;  // printed on stdout at exit
  std::function<Health()> health;
};

// The stop flag set by SIGINT/SIGTERM once installSignalHandlers() ran.
void installSignalHandlers();
const std::atomic<bool>& stopFlag();

// Prints "<program>: ready", writes the status file while the node runs and returns the exit
// code (see the top of this file). Exceptions from the hooks become exit code 1 with the
// message on stderr. Call installSignalHandlers() before constructing the node.
int runNode(const Flags& flags, const NodeHooks& hooks);

}  // namespace trustfly::service
