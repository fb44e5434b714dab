// trustfly-trust as a process: this test plays the simulator (VehicleState) and perception
// (LocalEsdf, zero-copy loans) and checks TrustState(n) against the batch estimator
// (mission::TrustEstimator) and trust::sampleFactors run here on the same inputs.
#include "trustfly/common/esdf_view.hpp"
#include "trustfly/dds/convert.hpp"
#include "trustfly/dds/endpoint.hpp"
#include "trustfly/mission/mission.hpp"
#include "trustfly/mission/stages.hpp"
#include "trustfly/trust/trust_model.hpp"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace trustfly {
namespace {

using trustfly_msgs::msg::LocalEsdf;
using trustfly_msgs::msg::TrustState;

const std::string kRoot = TRUSTFLY_SOURCE_ROOT;

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A fresh directory for one test's files, removed with it (declare it before the Child).
struct TempDir {
  std::string path;
  TempDir() {
    char tmpl[] = "/tmp/trustfly_trust_dds_XXXXXX";
    const char* dir = mkdtemp(tmpl);
    path = dir != nullptr ? dir : "";
  }
  ~TempDir() {
    if (!path.empty()) {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  }
};

// The service binary as a child process, stdout/stderr into files.
class Child {
 public:
  Child(std::vector<std::string> args, const std::string& dir) {
    out_path_ = dir + "/stdout.txt";
    err_path_ = dir + "/stderr.txt";
    args.insert(args.begin(), TRUSTFLY_TRUST_BIN);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    spawned_ = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) == 0;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Child() {
    if (running()) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  bool spawned() const { return spawned_; }
  bool running() const { return spawned_ && !exited_; }
  std::string out() const { return readFile(out_path_); }
  std::string err() const { return readFile(err_path_); }

  bool waitForOutput(const std::string& text, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      if (out().find(text) != std::string::npos) return true;
      if (!poll()) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  // Exit code, or -1 on a timeout / signal death.
  int wait(double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (poll() && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return exited_ ? code_ : -1;
  }
  int terminate(double timeout_s) {
    if (running()) kill(pid_, SIGTERM);
    return wait(timeout_s);
  }

 private:
  // True while the child runs.
  bool poll() {
    if (!running()) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      exited_ = true;
      code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      return false;
    }
    return true;
  }
  pid_t pid_{0};
  bool spawned_{false};
  bool exited_{false};
  int code_{-1};
  std::string out_path_, err_path_;
};

// The counter "name=value" of the node's exit summary, -1 if absent.
long long counter(const std::string& summary, const std::string& name) {
  const std::string key = " " + name + "=";
  const size_t at = summary.find(key);
  return at == std::string::npos ? -1 : std::stoll(summary.substr(at + key.size()));
}

// A synthetic ESDF: a wall x = wall_x_m across the window (signed distance wall_x - x), 0.1 m
// voxels, 64 x 64 x 16 from (0, -3.2, 0).
struct WallGrid {
  Eigen::Vector3i size{64, 64, 16};
  Eigen::Vector3d origin{0.0, -3.2, 0.0};
  double resolution_m{0.1};
  double wall_x_m{4.5};
  std::vector<float> distance_m;
  WallGrid() {
    distance_m.resize(static_cast<size_t>(size.prod()));
    for (int z = 0; z < size.z(); ++z)
      for (int y = 0; y < size.y(); ++y)
        for (int x = 0; x < size.x(); ++x)
          distance_m[static_cast<size_t>(x + size.x() * (y + size.y() * z))] =
              static_cast<float>(wall_x_m - (origin.x() + resolution_m * x));
  }
  EsdfView view() const { return EsdfView(distance_m.data(), size, origin, resolution_m); }
};

// Collects TrustState by sequence number.
class TrustStates {
 public:
  void add(const TrustState& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    by_sequence_[m.sequence_number()] = m;
    cv_.notify_all();
  }
  bool waitFor(std::uint64_t sequence, double timeout_s, TrustState* out) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                      [&] { return by_sequence_.count(sequence) > 0; })) {
      return false;
    }
    *out = by_sequence_[sequence];
    return true;
  }
  bool has(std::uint64_t sequence) {
    std::lock_guard<std::mutex> lock(mutex_);
    return by_sequence_.count(sequence) > 0;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::uint64_t, TrustState> by_sequence_;
};

// The test's side of the loop: VehicleState and LocalEsdf writers, TrustState and /trustfly/trust
// readers.
struct Peers {
  dds::Participant participant{dds::ParticipantOptions::named("trust_dds_test")};
  dds::Writer<trustfly_msgs::msg::VehicleStatePubSubType> state{participant,
                                                                dds::topics::kVehicleState};
  dds::Writer<trustfly_msgs::msg::LocalEsdfPubSubType> esdf{participant, dds::topics::kLocalEsdf};
  TrustStates received;
  dds::Reader<trustfly_msgs::msg::TrustStatePubSubType> trust_state{
      participant, dds::topics::kTrustState, [this](const TrustState& m) { received.add(m); }};
  dds::Reader<std_msgs::msg::Float64PubSubType> trust{participant, dds::topics::kTrust};

  // Our side matched; the node's side of each match may complete a little later, and a sample
  // written before that is lost to its volatile reader: settle before the first write.
  bool matched(double timeout_s) {
    const bool ok = state.waitForMatched(1, timeout_s) && esdf.waitForMatched(1, timeout_s) &&
                    trust_state.waitForMatched(1, timeout_s) && trust.waitForMatched(1, timeout_s);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    return ok;
  }

  // Publishes the state and returns what the node decodes (the reference gets the same values).
  VehicleStateSample publishState(const VehicleStateSample& s) {
    trustfly_msgs::msg::VehicleState m;
    dds::toMsg(s, &m);
    EXPECT_TRUE(state.write(m));
    VehicleStateSample decoded;
    std::string why;
    if (!dds::fromMsg(m, &decoded, &why)) decoded = s;
    return decoded;
  }
  void publishMalformedState(VehicleStateSample s) {
    s.velocity_W.x() = std::numeric_limits<double>::quiet_NaN();
    trustfly_msgs::msg::VehicleState m;
    dds::toMsg(s, &m);
    EXPECT_TRUE(state.write(m));
  }
  // Zero-copy: fills a loaned sample with the grid. size_z_override > 0 writes a layout whose
  // voxel count exceeds CAPACITY (a malformed ESDF).
  void publishEsdf(const WallGrid& g, std::uint64_t sequence, double stamp_s,
                   std::uint32_t size_z_override = 0) {
    LocalEsdf* m = esdf.loan();
    ASSERT_NE(m, nullptr);
    m->origin_x_m(g.origin.x());
    m->origin_y_m(g.origin.y());
    m->origin_z_m(g.origin.z());
    m->resolution_m(g.resolution_m);
    m->stamp(dds::timeToMsg(stamp_s));
    m->sequence_number(sequence);
    m->size_x(static_cast<std::uint32_t>(g.size.x()));
    m->size_y(static_cast<std::uint32_t>(g.size.y()));
    m->size_z(size_z_override > 0 ? size_z_override : static_cast<std::uint32_t>(g.size.z()));
    m->flags(0);
    std::copy(g.distance_m.begin(), g.distance_m.end(), m->distance_m().begin());
    ASSERT_TRUE(esdf.publish(m));
  }
};

VehicleStateSample stateAt(std::uint64_t n, double state_period_s) {
  VehicleStateSample s;
  s.sequence = n;
  s.time_s = static_cast<double>(n) * state_period_s;
  // Flies towards the wall at 1.5-2.1 m/s, yawing a little: S and F change every tick.
  const double tau = s.time_s;
  s.position_W = {1.0 + 1.5 * tau, 0.2 * std::sin(tau), 1.0 + 0.1 * tau};
  s.velocity_W = {1.5 + 0.5 * tau, 0.2 * std::cos(tau), 0.1};
  s.yaw_rad = 0.3 * std::sin(2.0 * tau);
  s.attitude_WB = Eigen::Quaterniond(Eigen::AngleAxisd(s.yaw_rad, Eigen::Vector3d::UnitZ()));
  return s;
}

void expectSameSnapshot(const TrustState& m, const mission::TrustSnapshot& r) {
  EXPECT_EQ(m.sequence_number(), r.sequence);
  EXPECT_EQ(static_cast<int>(m.k()), r.k);
  EXPECT_EQ(m.is_update(), r.is_update);
  EXPECT_EQ(m.trust(), r.trust);
  EXPECT_EQ(m.safety(), r.safety);
  EXPECT_EQ(m.visibility(), r.visibility);
  EXPECT_EQ(m.performance_safety(), r.performance_safety);
  EXPECT_EQ(m.performance_visibility(), r.performance_visibility);
  EXPECT_EQ(m.performance(), r.performance);
  EXPECT_EQ(m.capability(), r.capability);
  EXPECT_EQ(m.alpha_star(), r.alpha_star);
  EXPECT_EQ(m.skipped_samples(), r.skipped_samples);
  ASSERT_EQ(static_cast<int>(m.safety_since_update().size()), r.since_update_count);
  ASSERT_EQ(static_cast<int>(m.visibility_since_update().size()), r.since_update_count);
  for (int j = 0; j < r.since_update_count; ++j) {
    EXPECT_EQ(m.safety_since_update()[static_cast<size_t>(j)], r.safety_since_update[static_cast<size_t>(j)]);
    EXPECT_EQ(m.visibility_since_update()[static_cast<size_t>(j)],
              r.visibility_since_update[static_cast<size_t>(j)]);
  }
  EXPECT_NEAR(dds::timeFromMsg(m.stamp()), r.stamp_s, 1e-9);
}

TEST(TrustNode, LockstepPublishesTheBatchEstimatorsTrustStateForEveryCycleTick) {
  // GIVEN the service in lockstep (1.5 s ESDF wait so the missing-ESDF tick stays short) and the
  // repository's configs, and this process as simulator + perception
  const trust::TrustConfig cfg = trust::loadTrustConfigFile(kRoot + "/services/trust/config/trust.yaml");
  const mission::LoopConfig loop = mission::loadLoopConfig(kRoot + "/services/mission/config/mission.yaml");
  const auto every = static_cast<std::uint64_t>(loop.cycle_every_states);
  const TempDir tmp;
  ASSERT_FALSE(tmp.path.empty());
  const std::string& dir = tmp.path;
  Peers peers;
  Child node({"--lockstep", "--wait-timeout", "1.5"}, dir);
  ASSERT_TRUE(node.spawned());
  ASSERT_TRUE(node.waitForOutput("trustfly-trust: ready", 15.0)) << node.err();
  ASSERT_TRUE(peers.matched(10.0)) << "the node's endpoints never matched";

  const WallGrid grid;
  const EsdfView view = grid.view();
  mission::TrustEstimator reference(cfg);
  // Tick j (n = j * every): j = 3 malformed ESDF (voxels > CAPACITY), j = 6 no ESDF at all
  // (wait timeout), j = 8 only a malformed (NaN) VehicleState: no TrustState for it.
  const int kMalformedEsdf = 3, kMissingEsdf = 6, kMalformedState = 8, kTicks = 25;
  int valid_samples = 0, updates = 0, update_at_valid_sample = -1;
  for (int j = 0; j < kTicks; ++j) {
    const std::uint64_t n = static_cast<std::uint64_t>(j) * every;
    const VehicleStateSample truth = stateAt(n, loop.state_period_s);
    if (j == kMalformedState) {
      peers.publishMalformedState(truth);
      for (std::uint64_t i = 1; i < every; ++i) peers.publishState(stateAt(n + i, loop.state_period_s));
      continue;
    }
    // WHEN VehicleState(n), then LocalEsdf(n) are published (docs/loop.md order)
    const VehicleStateSample state = peers.publishState(truth);
    const bool esdf_ok = j != kMalformedEsdf && j != kMissingEsdf;
    if (j == kMalformedEsdf) {
      peers.publishEsdf(grid, n, state.time_s, /*size_z_override=*/1024);
    } else if (esdf_ok) {
      peers.publishEsdf(grid, n, state.time_s);
    }
    const mission::TrustSnapshot& expected =
        reference.sample(state.time_s, n, state, esdf_ok ? &view : nullptr);
    // THEN TrustState(n) arrives and equals the batch estimator's snapshot, field by field
    TrustState got;
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(peers.received.waitFor(n, 8.0, &got)) << "no TrustState(" << n << ")\n" << node.err();
    const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    SCOPED_TRACE("tick n = " + std::to_string(n));
    expectSameSnapshot(got, expected);
    if (esdf_ok) {
      // ... and S, F are what the trust library gives for the same state and field
      const auto f = trust::sampleFactors(cfg, state.position_W, state.velocity_W, state.yaw_rad, view);
      ASSERT_TRUE(f.has_value());
      EXPECT_EQ(got.safety(), f->safety);
      EXPECT_EQ(got.visibility(), f->visibility);
      EXPECT_LT(f->safety, 1.0) << "the test should exercise the safety term";
      EXPECT_LT(f->visibility, 1.0) << "the test should exercise the visibility term";
      ++valid_samples;
      if (got.is_update()) {
        ++updates;
        update_at_valid_sample = valid_samples;
      }
    } else {
      EXPECT_FALSE(got.is_update());
    }
    if (j == kMalformedEsdf) {
      EXPECT_EQ(got.skipped_samples(), 1u);
      EXPECT_LT(waited_s, 1.2) << "a malformed LocalEsdf(n) must end the wait for tick n";
    }
    if (j == kMissingEsdf) {
      EXPECT_EQ(got.skipped_samples(), 2u);
      EXPECT_GT(waited_s, 1.0) << "a missing LocalEsdf(n) is waited for until the timeout";
    }
    // Between cycle ticks only VehicleState flows; the node must not sample.
    for (std::uint64_t i = 1; i < every; ++i) peers.publishState(stateAt(n + i, loop.state_period_s));
  }
  // THEN the trust update k = 1 came with the 20th valid sample (N_w = 20), exactly once
  EXPECT_EQ(cfg.window_samples, 20);
  EXPECT_EQ(updates, 1);
  EXPECT_EQ(update_at_valid_sample, cfg.window_samples);
  EXPECT_EQ(reference.snapshot().k, 1);
  // ... the dropped state produced no TrustState, /trustfly/trust carries T
  EXPECT_FALSE(peers.received.has(static_cast<std::uint64_t>(kMalformedState) * every));
  ASSERT_TRUE(peers.trust.latest().has_value());
  EXPECT_EQ(peers.trust.latest()->data(), reference.snapshot().trust);

  // WHEN stopped with SIGTERM THEN it exits 0 and its summary counts what was dropped
  EXPECT_EQ(node.terminate(10.0), 0) << node.err();
  const std::string out = node.out();
  EXPECT_EQ(counter(out, "samples"), kTicks - 1) << out;
  EXPECT_EQ(counter(out, "valid"), valid_samples) << out;
  EXPECT_EQ(counter(out, "skipped"), 2) << out;
  EXPECT_EQ(counter(out, "updates"), 1) << out;
  EXPECT_EQ(counter(out, "malformed_esdf"), 1) << out;
  EXPECT_EQ(counter(out, "esdf_timeouts"), 1) << out;
  EXPECT_EQ(counter(out, "malformed_states"), 1) << out;
  EXPECT_GE(counter(out, "in_place_esdf"), 1) << "LocalEsdf(n) is read in the loaned sample\n" << out;
  // Every state tick is received; non-cycle ones may be overwritten in a burst (keep last 4).
  EXPECT_GE(counter(out, "cycle_states"), kTicks) << out;
  EXPECT_LE(counter(out, "states"), kTicks * static_cast<long long>(every)) << out;
}

TEST(TrustNode, RealtimeUsesTheNewestEsdfAndSkipsAStaleOne) {
  // GIVEN the service in realtime mode (max ESDF age 0.5 s of sim time)
  const trust::TrustConfig cfg = trust::loadTrustConfigFile(kRoot + "/services/trust/config/trust.yaml");
  const TempDir tmp;
  ASSERT_FALSE(tmp.path.empty());
  const std::string& dir = tmp.path;
  Peers peers;
  Child node({}, dir);
  ASSERT_TRUE(node.spawned());
  ASSERT_TRUE(node.waitForOutput("trustfly-trust: ready", 15.0)) << node.err();
  ASSERT_TRUE(peers.matched(10.0));
  const WallGrid grid;
  const EsdfView view = grid.view();
  mission::TrustEstimator reference(cfg);

  // WHEN an ESDF stamped 1.00 s arrives, then states at 1.00 s and 1.20 s (no new ESDF)
  peers.publishEsdf(grid, 100, 1.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let it reach the reader
  struct Tick { std::uint64_t n; bool fresh; };
  for (const Tick tick : {Tick{100, true}, Tick{120, true}, Tick{200, false}}) {
    const VehicleStateSample state = peers.publishState(stateAt(tick.n, 0.01));
    const mission::TrustSnapshot& expected =
        reference.sample(state.time_s, tick.n, state, tick.fresh ? &view : nullptr);
    TrustState got;
    ASSERT_TRUE(peers.received.waitFor(tick.n, 5.0, &got)) << node.err();
    SCOPED_TRACE("tick n = " + std::to_string(tick.n));
    // THEN both fresh ticks sample the held ESDF; at 2.00 s it is 1 s old: skipped
    expectSameSnapshot(got, expected);
    EXPECT_EQ(got.skipped_samples(), tick.fresh ? 0u : 1u);
  }
  EXPECT_EQ(node.terminate(10.0), 0) << node.err();
  const std::string out = node.out();
  EXPECT_EQ(counter(out, "stale_esdf"), 1) << out;
  EXPECT_EQ(counter(out, "esdf"), 1) << out;
}

TEST(TrustNode, ReplayStillWorksThroughTheServiceBinary) {
  // GIVEN 40 samples with S = F = 1 in a replay CSV
  const TempDir tmp;
  ASSERT_FALSE(tmp.path.empty());
  const std::string& dir = tmp.path;
  {
    std::ofstream in(dir + "/in.csv");
    in << "t,S,F\n";
    for (int i = 0; i < 40; ++i) in << 0.05 * i << ",1,1\n";
  }
  // WHEN trustfly-trust --replay runs (no DDS node)
  Child replay({"--replay", dir + "/in.csv", "--out", dir + "/out.csv"}, dir);
  ASSERT_TRUE(replay.spawned());
  ASSERT_EQ(replay.wait(20.0), 0) << replay.err();
  // THEN it writes one row per sample with updates at samples 20 and 40
  std::ifstream out(dir + "/out.csv");
  std::string line;
  std::getline(out, line);
  EXPECT_EQ(line, "t,S,F,P_S,P_F,P,C,T,alpha_star,update");
  std::vector<int> update_rows;
  int rows = 0;
  while (std::getline(out, line)) {
    ++rows;
    if (line.substr(line.rfind(',') + 1) == "1") update_rows.push_back(rows);
  }
  EXPECT_EQ(rows, 40);
  EXPECT_EQ(update_rows, (std::vector<int>{20, 40}));
  EXPECT_EQ(replay.out().find("ready"), std::string::npos) << "--replay must not start the service";
}

TEST(TrustNode, BadConfigExitsWithTwoNamingTheKey) {
  const TempDir tmp;
  ASSERT_FALSE(tmp.path.empty());
  const std::string& dir = tmp.path;
  Child node({"--set", "safety.gamma_s2pm=-1"}, dir);
  ASSERT_TRUE(node.spawned());
  EXPECT_EQ(node.wait(20.0), 2);
  EXPECT_NE(node.err().find("gamma_s2pm"), std::string::npos) << node.err();
}

}  // namespace
}  // namespace trustfly
