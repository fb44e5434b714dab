// The sim's flight checkpoint (services/sim/node/checkpoint.hpp): what is written is read back
// exactly, a torn tail is cut at the last commit, and another file is refused. Plus the recorder's
// input count across operator restarts (MetricsRecorder::onInputs).
#include "checkpoint.hpp"
#include "trustfly/mission/metrics.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <string>

namespace trustfly::sim {
namespace {

std::string tempPath(const char* name) {
  return ::testing::TempDir() + "/" + name + "_" + std::to_string(::getpid());
}

CheckpointHeader header() {
  CheckpointHeader h;
  h.forest = "sparse";
  h.seed = 7;
  h.method = "trust-aware";
  h.pilot = 3;
  h.lockstep = false;
  return h;
}

JournalEvent trajectoryEvent(std::uint64_t tick, JournalEvent::Kind kind, int pieces) {
  JournalEvent e;
  e.kind = kind;
  e.tick = tick;
  e.planned_from = tick;
  std::vector<PolynomialPiece> ps(pieces);
  for (int i = 0; i < pieces; ++i) {
    ps[i].duration_s = 0.1 + 1.0 / 3.0 * i;
    for (int a = 0; a < 3; ++a) {
      for (int k = 0; k < kNumPolynomialCoeffs; ++k) {
        ps[i].coeffs_W(a, k) = std::pow(-1.0, k) * std::ldexp(1.0 / 7.0, -10 * a + k) + i;
      }
    }
  }
  e.trajectory = Trajectory(0.05 * tick + 1e-13, ps);
  return e;
}

JournalEvent recordEvent(std::uint64_t tick, bool has) {
  JournalEvent e;
  e.kind = JournalEvent::Kind::kRecord;
  e.tick = tick;
  e.has_status = has;
  e.status.trust_used = 0.123456789012345;
  e.status.input_count = 42;
  e.status.command = {1.0 / 3.0, -0.7, 1e-300};
  e.status.lambda_t = 2.5;
  e.status.lambda_o = 1.0 / 9.0;
  e.status.total_ms = 17.25;
  // Diagnostics: NaN where not available (no update yet, no spread), exact values elsewhere.
  mission::CycleDiagnostics& d = e.diagnostics;
  d.safety = 0.987654321;
  d.visibility = 1.0 / 3.0;
  d.planned = has;
  d.lambda_t = 1.0 / 7.0;
  d.lambda_o = 3.25;
  d.safety_distance_m = 0.5 + 1e-12;
  d.selected = has;
  d.trust_decided = has;
  d.optimizer_samples = 96;
  d.obstacle_active_samples = 17;
  d.intent_distance_m = 0.1;
  return e;
}

JournalEvent cycleEvent(std::uint64_t tick) {
  JournalEvent e;
  e.kind = JournalEvent::Kind::kPlannerCycle;
  e.tick = tick;
  e.total_ms = 3.0 / 7.0;
  e.result = 3;
  return e;
}

TEST(Checkpoint, GivenAJournal_WhenReadBack_ThenEveryEventIsBitExact) {
  const std::string path = tempPath("cp_roundtrip");
  std::vector<JournalEvent> written = {
      trajectoryEvent(0, JournalEvent::Kind::kTrajectoryAfterStatus, 3), cycleEvent(0),
      recordEvent(0, false),
      trajectoryEvent(3, JournalEvent::Kind::kTrajectoryBeforeState, kMaxTrajectoryPieces),
      cycleEvent(5), recordEvent(5, true)};
  {
    CheckpointWriter w;
    std::string why;
    ASSERT_TRUE(w.open(path, header(), nullptr, &why)) << why;
    for (int i = 0; i < 3; ++i) w.add(written[i]);
    w.commit(0);
    for (int i = 3; i < 6; ++i) w.add(written[i]);
    w.commit(5);
    EXPECT_EQ(w.commits(), 2u);
    EXPECT_EQ(w.writeFailures(), 0u);
  }
  std::string why;
  const auto cp = loadCheckpoint(path, &why);
  ASSERT_TRUE(cp) << why;
  EXPECT_TRUE(cp->header == header());
  ASSERT_TRUE(cp->committed);
  EXPECT_EQ(*cp->committed, 5u);
  ASSERT_EQ(cp->events.size(), written.size());
  for (size_t i = 0; i < written.size(); ++i) {
    EXPECT_TRUE(cp->events[i] == written[i]) << "event " << i << ": " << formatEvent(cp->events[i]);
  }
  // The comparison is not vacuous.
  JournalEvent other = written[5];
  other.status.total_ms = std::nextafter(other.status.total_ms, 1e9);
  EXPECT_FALSE(other == written[5]);
  other = written[5];
  other.diagnostics.lambda_o = std::nextafter(other.diagnostics.lambda_o, 1e9);
  EXPECT_FALSE(other == written[5]);
  other = written[5];
  other.diagnostics.performance = 0.5;  // NaN written
  EXPECT_FALSE(other == written[5]);
  other = written[5];
  other.diagnostics.obstacle_active_samples = 18;
  EXPECT_FALSE(other == written[5]);
  EXPECT_TRUE(std::isnan(cp->events[5].diagnostics.trust_spread));
  EXPECT_TRUE(std::isnan(cp->events[5].diagnostics.clearance_m));  // measured on replay
  ::unlink(path.c_str());
}

TEST(Checkpoint, GivenATornTail_WhenLoadedAndResumed_ThenItIsCutAtTheLastCommit) {
  const std::string path = tempPath("cp_torn");
  {
    CheckpointWriter w;
    std::string why;
    ASSERT_TRUE(w.open(path, header(), nullptr, &why)) << why;
    w.add(recordEvent(0, true));
    w.commit(0);
  }
  {
    // A kill -9 between commits: complete but uncommitted records, then half a line.
    std::ofstream out(path, std::ios::app);
    out << formatEvent(cycleEvent(5)) << "\n" << formatEvent(recordEvent(5, true)).substr(0, 9);
  }
  std::string why;
  auto cp = loadCheckpoint(path, &why);
  ASSERT_TRUE(cp) << why;
  ASSERT_EQ(cp->events.size(), 1u);
  EXPECT_EQ(*cp->committed, 0u);
  {
    CheckpointWriter w;
    ASSERT_TRUE(w.open(path, header(), &*cp, &why)) << why;
    w.add(recordEvent(5, false));
    w.commit(5);
  }
  cp = loadCheckpoint(path, &why);
  ASSERT_TRUE(cp) << why;
  ASSERT_EQ(cp->events.size(), 2u);
  EXPECT_EQ(*cp->committed, 5u);
  EXPECT_TRUE(cp->events[1] == recordEvent(5, false));
  ::unlink(path.c_str());
}

TEST(Checkpoint, GivenAnotherFile_WhenLoaded_ThenItIsRefusedWithAReason) {
  const std::string path = tempPath("cp_bad");
  { std::ofstream(path) << "metrics,are,not,a,checkpoint\n"; }
  std::string why;
  EXPECT_FALSE(loadCheckpoint(path, &why));
  EXPECT_NE(why.find("not a trustfly-sim checkpoint"), std::string::npos) << why;
  // A corrupt record before a commit is an error, not a silent truncation.
  {
    std::ofstream out(path);
    out << formatHeader(header()) << "\nR 0 1 nonsense\nC 0\n";
  }
  EXPECT_FALSE(loadCheckpoint(path, &why));
  EXPECT_NE(why.find("malformed"), std::string::npos) << why;
  EXPECT_FALSE(loadCheckpoint(path + ".missing", &why));
  ::unlink(path.c_str());
}

TEST(MetricsRecorderInputs, GivenAnOperatorRestart_WhenCountsRestart_ThenSessionsAdd) {
  mission::MetricsRecorder r(100.0);
  for (std::uint64_t c : {1, 2, 5}) r.onInputs(c);
  r.onInputs(0);  // a restarted planner before its first input: ignored
  r.onInputs(5);
  EXPECT_EQ(r.finish({}).num_inputs, 5u);
  r.onInputs(0);  // the restarted operator starts again
  r.onInputs(1);
  r.onInputs(3);
  EXPECT_EQ(r.finish({}).num_inputs, 8u);
}

}  // namespace
}  // namespace trustfly::sim
