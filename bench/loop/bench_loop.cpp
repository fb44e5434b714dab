// trustfly_bench_loop: the closed loop through the five live services (SPEC section 7).
//
//   trustfly_bench_loop [--quick] [--forest F] [--seed S] [--domain D] [--json PATH]
//
// Two missions, flown by `orchestration/trustfly fly --no-build` (the product's own launcher)
// against this build tree, each watched by this program as one more DDS participant:
//   1. --speed realtime: for every cycle tick n, the latency from VehicleState(n) arriving here
//      to PlannerStatus(planned_from_sequence = n) arriving here, i.e. the chain
//      cloud -> ESDF -> trust -> operator -> planner -> trajectory through the live services
//      (headline state_to_trajectory_ms_p50 / _p99; goal p99 <= 10 ms).
//   2. --speed lockstep: the mission's real-time factor, sim seconds on /clock over the wall
//      seconds between the first and the last clock sample (headline mission_realtime_factor;
//      goal >= 5x). The realtime run's factor is printed too (it must be ~1).
// Both missions are the same forest, seed and pilot. Everything stays on loopback: fly sets
// ROS_LOCALHOST_ONLY=1 and this program uses the same localhost-only profile.
#include "trustfly/bench/report.hpp"
#include "trustfly/dds/convert.hpp"
#include "trustfly/dds/endpoint.hpp"
#include "trustfly/dds/participant.hpp"
#include "trustfly/dds/topics.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <vector>

extern char** environ;

namespace {

using trustfly::bench::nowSeconds;
using trustfly::bench::percentile;

struct Observation {
  std::vector<double> latency_ms;  // state(n) -> status(n), cycle ticks
  double first_clock_s{-1}, last_clock_s{-1};
  double first_wall_s{0}, last_wall_s{0};
  std::uint64_t statuses{0}, unmatched{0};
  double realtimeFactor() const {
    const double wall = last_wall_s - first_wall_s;
    return wall > 0 ? (last_clock_s - first_clock_s) / wall : 0.0;
  }
};

// Runs argv as a child with the given extra environment; returns its exit status.
int runChild(const std::vector<std::string>& argv, const std::vector<std::string>& extra_env) {
  std::vector<std::string> env_store;
  for (char** e = environ; *e != nullptr; ++e) env_store.emplace_back(*e);
  for (const std::string& e : extra_env) env_store.push_back(e);
  std::vector<char*> env, args;
  for (std::string& e : env_store) env.push_back(e.data());
  env.push_back(nullptr);
  std::vector<std::string> argv_store = argv;
  for (std::string& a : argv_store) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, args[0], nullptr, nullptr, args.data(), env.data()) != 0) {
    std::fprintf(stderr, "trustfly_bench_loop: cannot start %s: %s\n", args[0], std::strerror(errno));
    return 127;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

Observation fly(const std::string& speed, const std::string& forest, const std::string& seed,
                int domain, const std::string& out_dir) {
  namespace topics = trustfly::dds::topics;
  trustfly::dds::ParticipantOptions po = trustfly::dds::ParticipantOptions::named("trustfly-bench-loop");
  po.domain_id = domain;
  trustfly::dds::Participant participant(po);
  Observation obs;
  std::mutex mutex;
  std::map<std::uint64_t, double> state_arrival;  // cycle tick -> wall s
  const std::uint64_t cycle_every = 5;            // docs/loop.md: every 5th state tick

  trustfly::dds::Reader<trustfly_msgs::msg::VehicleStatePubSubType> states(
      participant, topics::kVehicleState, [&](const trustfly_msgs::msg::VehicleState& m) {
        if (m.sequence_number() % cycle_every != 0) return;
        const double t = nowSeconds();
        std::lock_guard<std::mutex> lock(mutex);
        state_arrival[m.sequence_number()] = t;
        while (state_arrival.size() > 256) state_arrival.erase(state_arrival.begin());
      });
  trustfly::dds::Reader<trustfly_msgs::msg::PlannerStatusPubSubType> statuses(
      participant, topics::kPlannerStatus, [&](const trustfly_msgs::msg::PlannerStatus& m) {
        const double t = nowSeconds();
        std::lock_guard<std::mutex> lock(mutex);
        ++obs.statuses;
        const auto it = state_arrival.find(m.planned_from_sequence());
        if (it == state_arrival.end()) {
          ++obs.unmatched;
          return;
        }
        obs.latency_ms.push_back(1e3 * (t - it->second));
        state_arrival.erase(it);
      });
  trustfly::dds::Reader<rosgraph_msgs::msg::ClockPubSubType> clock(
      participant, topics::kClock, [&](const rosgraph_msgs::msg::Clock& m) {
        const double t = nowSeconds();
        const double sim = trustfly::dds::timeFromMsg(m.clock());
        std::lock_guard<std::mutex> lock(mutex);
        if (obs.first_clock_s < 0) {
          obs.first_clock_s = sim;
          obs.first_wall_s = t;
        }
        obs.last_clock_s = sim;
        obs.last_wall_s = t;
      });

  const std::string launcher = std::string(TRUSTFLY_SOURCE_ROOT) + "/orchestration/trustfly";
  const int rc = runChild({"/usr/bin/python3", launcher, "fly", "--no-build", "--speed", speed,
                           "--forest", forest, "--seed", seed, "--domain", std::to_string(domain),
                           "--out", out_dir},
                          {std::string("TRUSTFLY_BUILD_DIR=") + TRUSTFLY_BUILD_ROOT});
  if (rc != 0) {
    std::fprintf(stderr, "trustfly_bench_loop: the %s mission failed (exit %d); logs in %s/logs\n",
                 speed.c_str(), rc, out_dir.c_str());
    std::exit(1);
  }
  std::lock_guard<std::mutex> lock(mutex);
  return obs;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string forest, seed = "1";
  int domain = 120;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "trustfly_bench_loop: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--quick") quick = true;
    else if (a == "--forest") forest = value();
    else if (a == "--seed") seed = value();
    else if (a == "--domain") domain = std::atoi(value().c_str());
    else if (a == "--json") value();
    else {
      std::fprintf(stderr,
                   "usage: trustfly_bench_loop [--quick] [--forest sparse|medium|dense] "
                   "[--seed S] [--domain D] [--json PATH]\n");
      return 2;
    }
  }
  if (forest.empty()) forest = quick ? "sparse" : "dense";
  char tmpl[] = "/tmp/trustfly_bench_loop_XXXXXX";
  const char* dir = mkdtemp(tmpl);
  if (dir == nullptr) {
    std::perror("trustfly_bench_loop: mkdtemp");
    return 1;
  }
  std::printf("trustfly_bench_loop: %s forest, seed %s, reports under %s\n", forest.c_str(),
              seed.c_str(), dir);
  std::fflush(stdout);
  const Observation live = fly("realtime", forest, seed, domain, std::string(dir) + "/realtime");
  const Observation lock = fly("lockstep", forest, seed, domain, std::string(dir) + "/lockstep");

  trustfly::bench::Report report("loop");
  using R = trustfly::bench::Report;
  const double p50 = percentile(live.latency_ms, 50), p99 = percentile(live.latency_ms, 99);
  report.row({{"run", "realtime (live)"},
              {"cycles", std::to_string(live.latency_ms.size())},
              {"state->trajectory p50 ms", R::fmt(p50, 2)},
              {"p99 ms", R::fmt(p99, 2)},
              {"max ms", R::fmt(percentile(live.latency_ms, 100), 2)},
              {"real-time factor", R::fmt(live.realtimeFactor(), 2)}});
  report.row({{"run", "lockstep"},
              {"cycles", std::to_string(lock.latency_ms.size())},
              {"state->trajectory p50 ms", R::fmt(percentile(lock.latency_ms, 50), 2)},
              {"p99 ms", R::fmt(percentile(lock.latency_ms, 99), 2)},
              {"max ms", R::fmt(percentile(lock.latency_ms, 100), 2)},
              {"real-time factor", R::fmt(lock.realtimeFactor(), 2)}});
  report.metric("state_to_trajectory_ms_p50", p50);
  report.metric("state_to_trajectory_ms_p99", p99);
  report.metric("mission_realtime_factor", lock.realtimeFactor());
  report.metric("realtime_run_realtime_factor", live.realtimeFactor());
  report.metric("realtime_cycles_observed", static_cast<double>(live.latency_ms.size()));
  report.metric("realtime_statuses_unmatched", static_cast<double>(live.unmatched));
  report.print();
  std::printf("goals: state_to_trajectory_ms_p99 <= 10 ms (%s), mission_realtime_factor >= 5x (%s)\n",
              p99 <= 10.0 ? "met" : "NOT met", lock.realtimeFactor() >= 5.0 ? "met" : "NOT met");
  const std::string json = trustfly::bench::jsonPathFromArgs(argc, argv);
  if (!json.empty()) report.writeJson(json);
  return live.latency_ms.empty() ? 1 : 0;
}
