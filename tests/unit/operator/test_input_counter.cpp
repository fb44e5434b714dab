#include "trustfly/operator/input_counter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace trustfly::op {
namespace {

StickCommand cmd(double v, double w, double vz) { return StickCommand{v, w, vz}; }

TEST(InputCounter, ScriptedTraceGivesKnownCount) {
  // GIVEN a dead band of 0.1 m/s, 0.05 rad/s, 0.05 m/s and a stick trace with exactly four
  // deflections (full forward, turn left, release turn, climb), each held for several samples
  InputCounter counter(StickDeadBand{0.1, 0.05, 0.05});
  std::vector<StickCommand> trace;
  auto hold = [&](StickCommand c, int n) {
    for (int i = 0; i < n; ++i) trace.push_back(c);
  };
  hold(cmd(0, 0, 0), 5);
  hold(cmd(2.0, 0, 0), 10);      // 1
  hold(cmd(2.0, 0.5, 0), 10);    // 2
  hold(cmd(2.0, 0.0, 0), 10);    // 3
  hold(cmd(2.0, 0.0, 0.5), 10);  // 4
  // WHEN every sample is observed
  int new_inputs = 0;
  for (const StickCommand& c : trace) new_inputs += counter.observe(c) ? 1 : 0;
  // THEN exactly the four deflections count, and every sample advanced the sequence
  EXPECT_EQ(counter.count(), 4u);
  EXPECT_EQ(new_inputs, 4);
  EXPECT_EQ(counter.sequence(), trace.size());
  EXPECT_EQ(counter.held(), cmd(2.0, 0.0, 0.5));
}

TEST(InputCounter, JitterInsideDeadBandCountsZero) {
  // GIVEN a held command and sensor-level jitter strictly inside the dead band on every axis
  InputCounter counter(StickDeadBand{0.1, 0.05, 0.05}, cmd(1.0, 0.2, 0.0));
  for (int i = 0; i < 200; ++i) {
    const double j = std::sin(0.37 * i);  // in [-1, 1]
    counter.observe(cmd(1.0 + 0.09 * j, 0.2 - 0.049 * j, 0.049 * j));
  }
  // THEN no input is counted and the held command is unchanged
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(counter.held(), cmd(1.0, 0.2, 0.0));
}

TEST(InputCounter, SlowDriftCountsOnceItLeavesTheBand) {
  // GIVEN a stick drifting by 0.01 m/s per sample from 1.0 to 1.5 m/s (each step inside the band)
  InputCounter counter(StickDeadBand{0.1, 0.05, 0.05}, cmd(1.0, 0, 0));
  for (int i = 1; i <= 50; ++i) counter.observe(cmd(1.0 + 0.01 * i, 0, 0));
  // THEN the drift is measured against the held command: 0.5 m/s / (just over 0.1) = 4 inputs,
  // not 0 (per-sample differencing) and not 50
  EXPECT_EQ(counter.count(), 4u);
}

TEST(InputCounter, NonFiniteIsIgnored) {
  InputCounter counter;
  EXPECT_FALSE(counter.observe(cmd(std::nan(""), 0, 0)));
  EXPECT_FALSE(counter.observe(cmd(0, INFINITY, 0)));
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(counter.sequence(), 0u);
}

TEST(InputCounter, ResetHeldDoesNotCount) {
  InputCounter counter(StickDeadBand{}, cmd(2, 0, 0));
  counter.resetHeld(centredStick());
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(counter.observe(cmd(2, 0, 0)));  // deflecting again from centre is an input
  EXPECT_EQ(counter.count(), 1u);
}

}  // namespace
}  // namespace trustfly::op
