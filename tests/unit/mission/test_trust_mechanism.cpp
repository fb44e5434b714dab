// The mechanism by which trust acts on the flight, with no pilot in the loop: ten seeded dense
// forests, each flown in batch over its first 30 m with one scripted command sequence, the
// planner's trust pinned low (0.3) and high (0.95), and trust-unaware. Over the ten forests:
//   - low trust keeps a larger clearance near trunks than high trust,
//   - high trust reaches the 30 m line sooner than low trust,
// each as a paired difference whose 95 % confidence interval (Student t, 9 degrees of freedom)
// excludes zero; and trust-unaware flies exactly as the trust-aware planner with every
// trust-dependent term switched off (w_T = 0, Lambda_t = Lambda_o = 0, Delta_Xi = 0).
#include "trustfly/mission/mission.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

namespace trustfly::mission {
namespace {

constexpr int kForests = 10;
constexpr double kGoalX = 30.0;
constexpr double kLowTrust = 0.3;
constexpr double kHighTrust = 0.95;
constexpr double kT975Df9 = 2.2621571627;  // Student t quantile, 0.975, 9 degrees of freedom

// A flight that does not reach the line within a minute is a failure (the crossing takes ~20 s).
MissionConfigs boundedConfigs(MissionConfigs c) {
  c.loop.timeout_s = 60.0;
  return c;
}

const MissionConfigs& configs() {
  static const MissionConfigs c = boundedConfigs(loadMissionConfigs(TRUSTFLY_SOURCE_ROOT));
  return c;
}

// The scripted operator: forward at 1.5 m/s holding heading 0 (towards the far end; yaw rate
// up to 0.5 rad/s), a 0.3 rad dog-leg to the left from 8 s to 12 s, then heading 0 again.
std::vector<ScriptedCommand> script() {
  return {{0.0, 1.5, 0.5, 0.0, 0.0}, {8.0, 1.5, 0.5, 0.0, 0.3}, {12.0, 1.5, 0.5, 0.0, 0.0}};
}


MissionSetup setupFor(int forest, const char* method, double trust_pin) {
  MissionSetup s;
  s.id.forest = "dense";
  s.id.method = method;
  s.id.pilot = 1;
  s.id.seed = static_cast<std::uint64_t>(forest);
  s.goal_x_m = kGoalX;
  s.trust_pin = trust_pin;
  s.script = script();
  return s;
}

struct Interval {
  double mean, low, high;
};

Interval pairedCi(const std::vector<double>& a, const std::vector<double>& b) {
  const int n = static_cast<int>(a.size());
  double mean = 0.0;
  for (int i = 0; i < n; ++i) mean += a[i] - b[i];
  mean /= n;
  double var = 0.0;
  for (int i = 0; i < n; ++i) var += std::pow(a[i] - b[i] - mean, 2);
  var /= (n - 1);
  const double half = kT975Df9 * std::sqrt(var / n);
  return {mean, mean - half, mean + half};
}

struct Flight {
  bool reached{false};
  std::uint64_t collisions{0};
  double duration_s{0.0};
  double clearance_p10_m{0.0};
};

Flight fly(const MissionSetup& setup, const MissionConfigs& c) {
  const MissionResult r = runBatchMission(setup, c);
  return {r.metrics.reached_goal, r.metrics.collisions, r.metrics.duration_s,
          r.metrics.clearance_p10_m};
}

TEST(TrustMechanism, LowTrustKeepsClearanceHighTrustArrivesSooner) {
  std::vector<double> clear_low, clear_high, time_low, time_high;
  for (int forest = 1; forest <= kForests; ++forest) {
    const Flight low = fly(setupFor(forest, "trust-aware", kLowTrust), configs());
    const Flight high = fly(setupFor(forest, "trust-aware", kHighTrust), configs());
    const Flight unaware = fly(setupFor(forest, "trust-unaware", kLowTrust), configs());
    for (const Flight* f : {&low, &high, &unaware}) {
      ASSERT_TRUE(f->reached) << "forest " << forest;
      ASSERT_EQ(f->collisions, 0u) << "forest " << forest;
    }
    clear_low.push_back(low.clearance_p10_m);
    clear_high.push_back(high.clearance_p10_m);
    time_low.push_back(low.duration_s);
    time_high.push_back(high.duration_s);
    std::printf("forest %2d  clearance p10 low %.3f high %.3f unaware %.3f m  time low %.2f high "
                "%.2f unaware %.2f s\n",
                forest, low.clearance_p10_m, high.clearance_p10_m, unaware.clearance_p10_m,
                low.duration_s, high.duration_s, unaware.duration_s);
  }
  const Interval clearance = pairedCi(clear_low, clear_high);
  const Interval time = pairedCi(time_low, time_high);
  std::printf("clearance p10, low - high: %+.3f m, 95 %% CI [%+.3f, %+.3f]\n", clearance.mean,
              clearance.low, clearance.high);
  std::printf("time to 30 m, low - high: %+.2f s, 95 %% CI [%+.2f, %+.2f]\n", time.mean, time.low,
              time.high);
  EXPECT_GT(clearance.low, 0.0) << "low trust must keep a larger clearance near trunks";
  EXPECT_GT(time.low, 0.0) << "high trust must reach the line sooner";
}

TEST(TrustMechanism, TrustUnawareIsTrustAwareWithEveryTrustTermOff) {
  MissionConfigs off = configs();
  off.planner.selection.trust_weight = 0.0;
  off.planner.trust_weights.time_weight_gain = 0.0;
  off.planner.trust_weights.obstacle_weight_gain = 0.0;
  off.planner.trust_weights.safety_distance_gain_m = 0.0;
  for (const int forest : {1, 4, 7}) {
    const MissionResult unaware =
        runBatchMission(setupFor(forest, "trust-unaware", kLowTrust), configs());
    const MissionResult aware_off = runBatchMission(setupFor(forest, "trust-aware", kLowTrust), off);
    ASSERT_EQ(unaware.timeline.size(), aware_off.timeline.size()) << "forest " << forest;
    for (size_t i = 0; i < unaware.timeline.size(); ++i) {
      ASSERT_EQ(unaware.timeline[i].position_W, aware_off.timeline[i].position_W)
          << "forest " << forest << ", row " << i;
      ASSERT_EQ(unaware.timeline[i].lambda_o, aware_off.timeline[i].lambda_o);
      ASSERT_EQ(unaware.timeline[i].lambda_t, aware_off.timeline[i].lambda_t);
    }
    // And with the trust terms on, the pinned trust does change the flight (the test can fail).
    const MissionResult aware = runBatchMission(setupFor(forest, "trust-aware", kLowTrust), configs());
    bool differs = aware.timeline.size() != unaware.timeline.size();
    for (size_t i = 0; !differs && i < aware.timeline.size(); ++i) {
      differs = aware.timeline[i].position_W != unaware.timeline[i].position_W;
    }
    EXPECT_TRUE(differs) << "forest " << forest;
  }
}

}  // namespace
}  // namespace trustfly::mission
