// DDS Security overhead on the state stream: VehicleState (rt/trustfly/vehicle_state, profile
// state_stream) from a "sim" process to a "planner" reader in this process, with security off,
// on (default governance: this topic encrypted) and strict (RTPS messages encrypted as well),
// measured back to back and interleaved, `--reps` rounds, medians reported.
//   trustfly_security_bench [--reps 3] [--seconds 4] [--burst 5000] [--json PATH]
//                           [--make-security PATH (default: the repository's script)]
// Latency: one way, at 100 Hz, from a CLOCK_MONOTONIC stamp in the sample (same host).
// Throughput: a burst of --burst samples written back to back; received samples per second.
#include "trustfly/dds/endpoint.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

extern char** environ;
using trustfly_msgs::msg::VehicleState;
using StatePubSub = trustfly_msgs::msg::VehicleStatePubSubType;
namespace tdds = trustfly::dds;

namespace {

int64_t monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

double median(std::vector<double> v) { return percentile(std::move(v), 0.5); }

// Publisher side (child process): --publish RATE_HZ SECONDS BURST
int publish(double rate_hz, double seconds, int burst) {
  tdds::Participant participant(tdds::ParticipantOptions::named("security_bench_pub"));
  tdds::Writer<StatePubSub> writer(participant, tdds::topics::kVehicleState);
  if (!writer.waitForMatched(1, 20.0)) {
    std::fprintf(stderr, "security_bench: no reader matched\n");
    return 3;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  VehicleState m;
  uint64_t seq = 0;
  const auto send = [&] {
    const int64_t t = monotonicNs();
    m.stamp().sec(static_cast<int32_t>(t / 1000000000LL));
    m.stamp().nanosec(static_cast<uint32_t>(t % 1000000000LL));
    m.sequence_number(seq++);
    writer.write(m);
  };
  const auto period = std::chrono::duration<double>(1.0 / rate_hz);
  auto next = std::chrono::steady_clock::now();
  const auto end = next + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    send();
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  m.failsafe_hover(true);  // marks the burst
  for (int i = 0; i < burst; ++i) send();
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  return 0;
}

struct Run {
  std::vector<double> latency_us;
  int64_t burst_first_ns = 0, burst_last_ns = 0;
  int burst_received = 0;
  int exit_code = -1;
};

Run measure(const std::string& self, const std::string& security_dir, double seconds, int burst) {
  tdds::ParticipantOptions o = tdds::ParticipantOptions::named("security_bench_sub");
  o.security_dir = security_dir;
  o.security_identity = security_dir.empty() ? "" : "planner";
  tdds::Participant participant(o);
  Run r;
  std::mutex mutex;
  tdds::Reader<StatePubSub> reader(participant, tdds::topics::kVehicleState,
                                   [&](const VehicleState& m) {
                                     const int64_t now = monotonicNs();
                                     std::lock_guard<std::mutex> lock(mutex);
                                     if (m.failsafe_hover()) {
                                       if (r.burst_received == 0) r.burst_first_ns = now;
                                       r.burst_last_ns = now;
                                       ++r.burst_received;
                                     } else {
                                       const int64_t sent = static_cast<int64_t>(m.stamp().sec()) *
                                                                1000000000LL +
                                                            m.stamp().nanosec();
                                       r.latency_us.push_back(static_cast<double>(now - sent) * 1e-3);
                                     }
                                   });
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string kv(*e);
    if (kv.rfind("TRUSTFLY_DDS_SECURITY_DIR=", 0) != 0 && kv.rfind("TRUSTFLY_DDS_IDENTITY=", 0) != 0)
      env_strings.push_back(kv);
  }
  if (!security_dir.empty()) {
    env_strings.push_back("TRUSTFLY_DDS_SECURITY_DIR=" + security_dir);
    env_strings.push_back("TRUSTFLY_DDS_IDENTITY=sim");
  }
  std::vector<std::string> args = {self, "--publish", "100", std::to_string(seconds),
                                   std::to_string(burst)};
  std::vector<char*> argv, envp;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), envp.data()) != 0) {
    throw std::runtime_error("cannot spawn the publisher");
  }
  int status = 0;
  waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::lock_guard<std::mutex> lock(mutex);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 5 && !std::strcmp(argv[1], "--publish")) {
    try {
      return publish(std::atof(argv[2]), std::atof(argv[3]), std::atoi(argv[4]));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "security_bench publisher: %s\n", e.what());
      return 2;
    }
  }
  std::string make_security = TRUSTFLY_MAKE_SECURITY, json;
  int reps = 3, burst = 5000;
  double seconds = 4.0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--make-security") && i + 1 < argc) make_security = argv[++i];
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc) seconds = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--burst") && i + 1 < argc) burst = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--json") && i + 1 < argc) json = argv[++i];
    else {
      std::fprintf(stderr, "usage: %s --make-security PATH [--reps N] [--seconds S] [--burst N] "
                           "[--json PATH]\n", argv[0]);
      return 2;
    }
  }
  char tmpl[] = "/tmp/trustfly_security_bench_XXXXXX";
  if (mkdtemp(tmpl) == nullptr) return 2;
  const std::string root = tmpl;
  unsetenv("TRUSTFLY_DDS_SECURITY_DIR");
  unsetenv("TRUSTFLY_DDS_IDENTITY");
  if (std::system(("'" + make_security + "' " + root + "/default >/dev/null").c_str()) != 0 ||
      std::system(("'" + make_security + "' " + root + "/strict --strict >/dev/null").c_str()) != 0) {
    std::fprintf(stderr, "security_bench: make_security.sh failed\n");
    return 2;
  }
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (n <= 0) return 2;
  self[n] = '\0';

  const std::vector<std::pair<std::string, std::string>> modes = {
      {"off", ""}, {"on", root + "/default"}, {"strict", root + "/strict"}};
  std::map<std::string, std::vector<double>> p50, p99, rate, received;
  for (int rep = 0; rep < reps; ++rep) {
    for (const auto& [name, dir] : modes) {
      const Run r = measure(self, dir, seconds, burst);
      if (r.exit_code != 0 || r.latency_us.empty()) {
        std::fprintf(stderr, "security_bench: mode %s failed (publisher exit %d)\n", name.c_str(),
                     r.exit_code);
        return 1;
      }
      p50[name].push_back(percentile(r.latency_us, 0.5));
      p99[name].push_back(percentile(r.latency_us, 0.99));
      received[name].push_back(static_cast<double>(r.latency_us.size()));
      const double span_s = static_cast<double>(r.burst_last_ns - r.burst_first_ns) * 1e-9;
      rate[name].push_back(span_s > 0 ? r.burst_received / span_s : 0.0);
    }
  }
  std::error_code ec;
  std::filesystem::remove_all(root, ec);

  std::printf("| security | VehicleState latency p50 (us) | p99 (us) | samples at 100 Hz | burst throughput (samples/s) |\n");
  std::printf("|---|---|---|---|---|\n");
  for (const auto& [name, dir] : modes) {
    std::printf("| %s | %.0f | %.0f | %.0f | %.0f |\n", name.c_str(), median(p50[name]),
                median(p99[name]), median(received[name]), median(rate[name]));
  }
  std::printf("\nmedians of %d interleaved rounds, %.1f s at 100 Hz + a %d-sample burst each\n",
              reps, seconds, burst);
  if (!json.empty()) {
    std::ofstream out(json);
    out << "{\"metrics\": {";
    bool first = true;
    for (const auto& [name, dir] : modes) {
      out << (first ? "" : ", ") << "\"state_latency_us_p50_" << name << "\": " << median(p50[name])
          << ", \"state_latency_us_p99_" << name << "\": " << median(p99[name])
          << ", \"state_burst_per_s_" << name << "\": " << median(rate[name]);
      first = false;
    }
    out << "}}\n";
  }
  return 0;
}
