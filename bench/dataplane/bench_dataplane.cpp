// Data-plane benchmark: one-way latency and delivery of 64 KiB, 2 MiB (the ESDF) and 8 MiB samples
// between two processes, in three modes measured in the same run:
//   zero_copy  data sharing + loans (profile trustfly_localhost, bulk_zero_copy_*)
//   shm_copy   serialised copy over the shared-memory transport (trustfly_bench_shm, bulk_copy_*)
//   udp        serialised copy over UDPv4 on 127.0.0.1 (trustfly_bench_udp, bulk_copy_*)
// at 20 Hz and at the highest rate the writer can sustain. The parent publishes; a child process
// (this executable, --role sub) takes samples in place and reports latencies.
// The physical reference comes first: the cross-process futex wake-up at 20 Hz gaps (a forked
// child blocked in FUTEX_WAIT on a shared word; the parent stamps the time, bumps the word and
// wakes it), the floor under any reader wake-up on this machine (futex_wake_p50_us / _p99_us).
//   trustfly_bench_dataplane [--json PATH] [--quick]
#include "trustfly/bench/report.hpp"
#include "trustfly/dds/endpoint.hpp"
#include "trustfly_bench_msgs/msg/Payload2MPubSubTypes.h"
#include "trustfly_bench_msgs/msg/Payload64KPubSubTypes.h"
#include "trustfly_bench_msgs/msg/Payload8MPubSubTypes.h"

#include <linux/futex.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace {

namespace dds = trustfly::dds;
namespace bench = trustfly::bench;

int64_t monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

struct Mode {
  const char* name;
  const char* participant_profile;
  const char* endpoint_profile;  // "<x>_writer" / "<x>_reader"
  bool loans;
};
const Mode kModes[] = {{"zero_copy", "trustfly_localhost", "bulk_zero_copy", true},
                       {"shm_copy", "trustfly_bench_shm", "bulk_copy", false},
                       {"udp", "trustfly_bench_udp", "bulk_copy", false}};

template <typename T>
uint32_t checksum(const T& m) {
  const auto& d = m.data();
  const size_t span = std::min<size_t>(4096, d.size());
  uint32_t sum = 0;
  for (size_t i = 0; i < span; ++i) sum = sum * 31u + d[i];
  for (size_t i = d.size() - span; i < d.size(); ++i) sum = sum * 31u + d[i];
  return sum;
}

template <typename PubSubT>
dds::TopicSpec<PubSubT> specFor(const char* size_name, const Mode& mode) {
  // One topic per size and mode so a run never meets the previous case's endpoints.
  static std::vector<std::unique_ptr<std::string>> names;
  names.push_back(std::make_unique<std::string>(std::string("/trustfly/bench/") + size_name + "_" +
                                                mode.name));
  return {names.back()->c_str(), mode.endpoint_profile, mode.loans, "", "bench"};
}

// ---- subscriber role --------------------------------------------------------------------------
template <typename PubSubT>
int runSubscriber(const Mode& mode, const char* size_name, int count, double timeout_s,
                  const std::string& out_path) {
  dds::ParticipantOptions o = dds::ParticipantOptions::named("bench_sub");
  o.participant_profile = mode.participant_profile;
  dds::Participant participant(o);
  dds::Reader<PubSubT> reader(participant, specFor<PubSubT>(size_name, mode), {},
                              std::string(mode.endpoint_profile) + "_reader",
                              dds::ReadMode::kLoaned);
  std::vector<double> latency_us;
  latency_us.reserve(size_t(count));
  int bad = 0;
  uint64_t seen = 0;
  // Stop at `count` samples, at the overall timeout, or 1.5 s after the last sample (the writer
  // has finished and the rest were overwritten under KEEP_LAST).
  const double deadline = bench::nowSeconds() + timeout_s;
  double last_sample = bench::nowSeconds() + 20.0;  // discovery may take a while
  while (int(latency_us.size()) < count && bench::nowSeconds() < deadline &&
         bench::nowSeconds() < last_sample + 1.5) {
    if (!reader.waitForData(seen, 0.2)) continue;
    last_sample = bench::nowSeconds();
    seen = reader.received();
    reader.takeLoaned([&](const typename PubSubT::type& m) {
      latency_us.push_back(double(monotonicNs() - m.send_time_ns()) * 1e-3);
      bad += checksum(m) == m.checksum() ? 0 : 1;
    });
  }
  std::ofstream out(out_path);
  out << latency_us.size() << " " << bad << "\n";
  for (double l : latency_us) out << l << "\n";
  return 0;
}

// ---- publisher role ---------------------------------------------------------------------------
struct CaseResult {
  int sent = 0, received = 0, bad = 0;
  double duration_s = 0;
  std::vector<double> latency_us;
};

template <typename PubSubT>
CaseResult runCase(const Mode& mode, const char* size_name, double rate_hz, int count) {
  using Msg = typename PubSubT::type;
  const std::string out_path = "/tmp/trustfly_bench_dataplane_" + std::to_string(getpid()) + ".txt";
  std::vector<std::string> args = {"/proc/self/exe", "--role",      "sub",
                                   "--mode",         mode.name,     "--size",
                                   size_name,        "--count",     std::to_string(count),
                                   "--out",          out_path};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  dds::ParticipantOptions o = dds::ParticipantOptions::named("bench_pub");
  o.participant_profile = mode.participant_profile;
  dds::Participant participant(o);
  dds::Writer<PubSubT> writer(participant, specFor<PubSubT>(size_name, mode),
                              std::string(mode.endpoint_profile) + "_writer");
  pid_t pid = 0;
  CaseResult r;
  if (posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv.data(), environ) != 0) {
    std::fprintf(stderr, "cannot spawn the subscriber\n");
    return r;
  }
  if (!writer.waitForMatched(1, 20.0)) {
    std::fprintf(stderr, "%s %s: subscriber never matched\n", mode.name, size_name);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // reader side settles
  std::unique_ptr<Msg> scratch = mode.loans ? nullptr : std::make_unique<Msg>();
  const double period_s = rate_hz > 0 ? 1.0 / rate_hz : 0.0;
  const double t0 = bench::nowSeconds();
  for (int i = 0; i < count; ++i) {
    if (period_s > 0) {
      const double next = t0 + i * period_s;
      while (bench::nowSeconds() < next) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    Msg* m = nullptr;
    if (mode.loans) {
      for (int attempt = 0; attempt < 1000 && (m = writer.loan()) == nullptr; ++attempt) {
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
      if (m == nullptr) continue;
    } else {
      m = scratch.get();
    }
    // The payload is written in place in both cases (a producer fills its buffer either way).
    auto& d = m->data();
    const size_t span = std::min<size_t>(4096, d.size());
    for (size_t k = 0; k < span; ++k) d[k] = uint8_t(k + size_t(i));
    for (size_t k = d.size() - span; k < d.size(); ++k) d[k] = uint8_t(k * 3 + size_t(i));
    m->sequence_number(uint64_t(i));
    m->size_bytes(uint32_t(sizeof(Msg)));
    m->checksum(checksum(*m));
    m->send_time_ns(monotonicNs());
    const bool ok = mode.loans ? writer.publish(m) : writer.write(*m);
    r.sent += ok ? 1 : 0;
  }
  r.duration_s = bench::nowSeconds() - t0;
  int status = 0;
  waitpid(pid, &status, 0);
  std::ifstream in(out_path);
  in >> r.received >> r.bad;
  double l = 0;
  while (in >> l) r.latency_us.push_back(l);
  std::remove(out_path.c_str());
  return r;
}

struct SizeDef {
  const char* name;
  int count_20hz;
  int count_max;
};

template <typename PubSubT>
void measureSize(const SizeDef& size, bench::Report& report, bool quick) {
  for (const Mode& mode : kModes) {
    for (const bool max_rate : {false, true}) {
      const int count = quick ? 10 : (max_rate ? size.count_max : size.count_20hz);
      const CaseResult r = runCase<PubSubT>(mode, size.name, max_rate ? 0.0 : 20.0, count);
      const std::string rate = max_rate ? "max" : "20Hz";
      const double delivered = r.sent > 0 ? double(r.received) / r.sent : 0.0;
      const double p50 = bench::median(r.latency_us), p99 = bench::percentile(r.latency_us, 99),
                   mx = bench::percentile(r.latency_us, 100);
      const double achieved_hz = r.duration_s > 0 ? r.received / r.duration_s : 0.0;
      report.row({{"mode", mode.name},
                  {"size", size.name},
                  {"rate", rate},
                  {"sent", std::to_string(r.sent)},
                  {"delivered", bench::Report::fmt(delivered, 3)},
                  {"achieved Hz", bench::Report::fmt(achieved_hz, 1)},
                  {"p50 us", bench::Report::fmt(p50, 0)},
                  {"p99 us", bench::Report::fmt(p99, 0)},
                  {"max us", bench::Report::fmt(mx, 0)},
                  {"bad payload", std::to_string(r.bad)}});
      const std::string key = std::string(mode.name) + "_" + size.name + "_" + rate;
      report.metric(key + "_p50_us", p50);
      report.metric(key + "_p99_us", p99);
      report.metric(key + "_max_us", mx);
      report.metric(key + "_delivered_ratio", delivered);
      if (max_rate) report.metric(key + "_achieved_hz", achieved_hz);
      if (!max_rate) report.metric(std::string(mode.name) + "_" + size.name + "_p50_us", p50);
      std::fprintf(stderr, "  %s %s %s: p50 %.0f us, delivered %.3f\n", mode.name, size.name,
                   rate.c_str(), p50, delivered);
    }
  }
}

// ---- cross-process futex wake-up ----------------------------------------------------------------
constexpr int kMaxFutexSamples = 1000;
struct FutexShared {
  std::atomic<std::uint32_t> sequence{0};  // the futex word
  std::atomic<std::int64_t> stamp_ns{0};   // monotonic time of the latest wake
  std::int64_t latency_ns[kMaxFutexSamples];
};
static_assert(std::atomic<std::uint32_t>::is_always_lock_free, "the futex word must be lock-free");

long futexCall(std::atomic<std::uint32_t>* word, int op, std::uint32_t value) {
  // Not FUTEX_PRIVATE: the word is shared between two processes.
  return syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word), op, value, nullptr, nullptr, 0);
}

// Wake-up latencies [us] of a forked child blocked in FUTEX_WAIT, one wake every gap_s.
std::vector<double> futexWakeUs(int count, double gap_s) {
  count = std::min(count, kMaxFutexSamples);
  void* memory = mmap(nullptr, sizeof(FutexShared), PROT_READ | PROT_WRITE,
                      MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (memory == MAP_FAILED) throw std::runtime_error("futex probe: mmap failed");
  auto* shared = new (memory) FutexShared();
  const pid_t child = fork();
  if (child < 0) throw std::runtime_error("futex probe: fork failed");
  if (child == 0) {
    std::uint32_t seen = 0;
    for (int i = 0; i < count; ++i) {
      while (shared->sequence.load() == seen) futexCall(&shared->sequence, FUTEX_WAIT, seen);
      const std::int64_t now = monotonicNs();
      seen = shared->sequence.load();
      shared->latency_ns[i] = now - shared->stamp_ns.load();
    }
    _exit(0);
  }
  for (int i = 0; i < count; ++i) {
    std::this_thread::sleep_for(std::chrono::duration<double>(gap_s));
    shared->stamp_ns.store(monotonicNs());
    shared->sequence.fetch_add(1);
    futexCall(&shared->sequence, FUTEX_WAKE, 1);
  }
  int status = 0;
  waitpid(child, &status, 0);
  std::vector<double> us;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    for (int i = 0; i < count; ++i) us.push_back(shared->latency_ns[i] * 1e-3);
  }
  shared->~FutexShared();
  munmap(memory, sizeof(FutexShared));
  if (us.empty()) throw std::runtime_error("futex probe: the child did not finish");
  return us;
}

void measureFutexFloor(bench::Report& report, bool quick) {
  const std::vector<double> us = futexWakeUs(quick ? 20 : 200, 0.05);
  const double p50 = bench::median(us), p99 = bench::percentile(us, 99);
  report.row({{"mode", "futex_wake"},
              {"size", "-"},
              {"rate", "20Hz"},
              {"sent", std::to_string(us.size())},
              {"delivered", "1.000"},
              {"achieved Hz", "20.0"},
              {"p50 us", bench::Report::fmt(p50, 0)},
              {"p99 us", bench::Report::fmt(p99, 0)},
              {"max us", bench::Report::fmt(bench::percentile(us, 100), 0)},
              {"bad payload", "0"}});
  report.metric("futex_wake_p50_us", p50);
  report.metric("futex_wake_p99_us", p99);
  std::fprintf(stderr, "  futex wake-up 20Hz: p50 %.0f us, p99 %.0f us\n", p50, p99);
}

const Mode* modeByName(const std::string& n) {
  for (const Mode& m : kModes) if (n == m.name) return &m;
  return nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  std::string role, mode_name, size_name, out;
  int count = 0;
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--role") role = next();
    else if (a == "--mode") mode_name = next();
    else if (a == "--size") size_name = next();
    else if (a == "--count") count = std::stoi(next());
    else if (a == "--out") out = next();
    else if (a == "--quick") quick = true;
    else if (a == "--json") next();
    else { std::fprintf(stderr, "unknown argument %s\n", a.c_str()); return 2; }
  }
  try {
    if (role == "sub") {
      const Mode* mode = modeByName(mode_name);
      if (mode == nullptr) return 2;
      if (size_name == "64KiB")
        return runSubscriber<trustfly_bench_msgs::msg::Payload64KPubSubType>(*mode, "64KiB", count, 30, out);
      if (size_name == "2MiB")
        return runSubscriber<trustfly_bench_msgs::msg::Payload2MPubSubType>(*mode, "2MiB", count, 30, out);
      if (size_name == "8MiB")
        return runSubscriber<trustfly_bench_msgs::msg::Payload8MPubSubType>(*mode, "8MiB", count, 30, out);
      return 2;
    }
    bench::Report report("dataplane");
    measureFutexFloor(report, quick);  // before any DDS participant (and thread) exists: fork
    measureSize<trustfly_bench_msgs::msg::Payload64KPubSubType>({"64KiB", 40, 400}, report, quick);
    measureSize<trustfly_bench_msgs::msg::Payload2MPubSubType>({"2MiB", 40, 200}, report, quick);
    measureSize<trustfly_bench_msgs::msg::Payload8MPubSubType>({"8MiB", 40, 60}, report, quick);
    return report.finish(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly_bench_dataplane: %s\n", e.what());
    return 1;
  }
}
