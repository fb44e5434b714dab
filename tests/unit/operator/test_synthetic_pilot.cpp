#include "trustfly/operator/synthetic_pilot.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "trustfly/common/prng.hpp"
#include "trustfly/operator/operator_config.hpp"

namespace trustfly::op {
namespace {

constexpr double kDt = 0.05;  // 20 Hz, the planning loop rate
constexpr double kPiForTest = 3.14159265358979323846;

// A pilot with round numbers, so scene geometry in the tests is easy to reason about.
PilotProfile testProfile() {
  PilotProfile p;
  p.id = 1;
  p.seed = 1234;
  p.reaction_time_s = 0.3;
  p.cruise_speed_mps = 2.0;
  p.cautious_speed_mps = 0.8;
  p.heading_tolerance_rad = 0.12;
  p.turn_gain_per_s = 1.0;
  p.turn_lead_s = 0.4;
  p.clearance_tolerance_m = 0.7;
  p.time_to_contact_tolerance_s = 1.6;
  p.stall_window_s = 3.0;
  p.stall_progress_fraction = 0.4;
  p.altitude_target_m = 1.0;
  p.altitude_tolerance_m = 0.3;
  p.tree_noise_per_m = 0.03;
  p.heading_noise_rad = 0.01;
  p.stick_noise_fraction = 0.05;
  return p;
}

ForestWorld emptyWorld() { return ForestWorld{}; }

// Uniform random forest like the simulator's (SPEC 3.1), written here so the test stands alone.
ForestWorld randomForest(int trees, std::uint64_t seed) {
  ForestWorld world;
  world.seed = seed;
  Prng rng(seed);
  for (int i = 0; i < trees; ++i) {
    Tree t;
    t.x_m = rng.uniform(world.start_zone_x_m, world.goal_zone_x_m);
    t.y_m = rng.uniform(-0.5 * world.width_m, 0.5 * world.width_m);
    t.radius_m = rng.uniform(0.15, 0.35);
    t.height_m = rng.uniform(3.0, 6.0);
    world.trees.push_back(t);
  }
  return world;
}

VehicleObservation obsAt(double t, double x, double y, double yaw, double speed) {
  VehicleObservation o;
  o.stamp_s = t;
  o.position_W = Eigen::Vector3d(x, y, 1.0);
  o.velocity_W = Eigen::Vector3d(speed * std::cos(yaw), speed * std::sin(yaw), 0.0);
  o.yaw_rad = yaw;
  return o;
}

struct Step {
  double t_s;
  StickCommand command;
  std::uint64_t inputs;
};

// Open loop: the vehicle motion is scripted (does not depend on the stick).
std::vector<Step> flyScripted(SyntheticPilot* pilot, double duration_s,
                              const std::function<VehicleObservation(double)>& motion) {
  std::vector<Step> steps;
  for (int k = 0; k * kDt <= duration_s; ++k) {
    const double t = k * kDt;
    const StickCommand c = pilot->update(t, motion(t));
    steps.push_back({t, c, pilot->inputCount()});
  }
  return steps;
}

// Closed loop: a kinematic unicycle that follows the stick exactly (no planner).
struct FlightResult {
  bool reached{false};
  bool collided{false};
  double time_s{0.0};
  std::uint64_t inputs{0};
  std::vector<Step> steps;
};

FlightResult flyClosedLoop(SyntheticPilot* pilot, const ForestWorld& world, double max_time_s,
                           double body_radius_m = 0.15) {
  FlightResult r;
  double x = 1.5, y = 0.0, z = 1.0, yaw = 0.0;
  StickCommand c;
  for (int k = 0; k * kDt <= max_time_s; ++k) {
    const double t = k * kDt;
    VehicleObservation o;
    o.stamp_s = t;
    o.position_W = Eigen::Vector3d(x, y, z);
    o.velocity_W = Eigen::Vector3d(c.forward_mps * std::cos(yaw), c.forward_mps * std::sin(yaw),
                                   c.vertical_mps);
    o.yaw_rad = yaw;
    c = pilot->update(t, o);
    r.steps.push_back({t, c, pilot->inputCount()});
    yaw += c.yaw_rate_radps * kDt;
    x += c.forward_mps * std::cos(yaw) * kDt;
    y += c.forward_mps * std::sin(yaw) * kDt;
    z += c.vertical_mps * kDt;
    for (const Tree& tree : world.trees) {
      if (std::hypot(x - tree.x_m, y - tree.y_m) < tree.radius_m + body_radius_m) {
        r.collided = true;
      }
    }
    if (x >= world.length_m) {
      r.reached = true;
      r.time_s = t;
      break;
    }
  }
  r.inputs = pilot->inputCount();
  return r;
}

bool sameSteps(const std::vector<Step>& a, const std::vector<Step>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].command != b[i].command || a[i].inputs != b[i].inputs) return false;
  }
  return true;
}

// ---- Determinism ---------------------------------------------------------------------------

TEST(SyntheticPilot, SameProfileAndSeedGiveIdenticalInputsForTheSameMotion) {
  // GIVEN a medium forest and a scripted weaving flight along the forest
  const ForestWorld world = randomForest(100, 7);
  const PilotProfile profile = generatePilotProfiles()[3];
  auto motion = [](double t) {
    const double yaw = 0.4 * std::sin(0.5 * t);
    return obsAt(t, 1.5 + 1.5 * t, 3.0 * std::sin(0.2 * t), yaw, 1.5);
  };
  // WHEN two pilots with the same profile and seed fly it, and a third with another seed
  SyntheticPilot a(profile, world, 42), b(profile, world, 42), c(profile, world, 43);
  const std::vector<Step> sa = flyScripted(&a, 40.0, motion);
  const std::vector<Step> sb = flyScripted(&b, 40.0, motion);
  const std::vector<Step> sc = flyScripted(&c, 40.0, motion);
  // THEN the first two give the identical command sequence (bit for bit), the third differs
  EXPECT_TRUE(sameSteps(sa, sb));
  EXPECT_GT(a.inputCount(), 3u);
  EXPECT_EQ(a.inputCount(), b.inputCount());
  EXPECT_EQ(a.trust(), b.trust());
  EXPECT_FALSE(sameSteps(sa, sc));
}

TEST(SyntheticPilot, ClosedLoopFlightIsDeterministic) {
  const ForestWorld world = randomForest(100, 11);
  const PilotProfile profile = generatePilotProfiles()[0];
  SyntheticPilot a(profile, world, 5), b(profile, world, 5);
  const FlightResult ra = flyClosedLoop(&a, world, 60.0);
  const FlightResult rb = flyClosedLoop(&b, world, 60.0);
  EXPECT_TRUE(sameSteps(ra.steps, rb.steps));
  EXPECT_EQ(ra.inputs, rb.inputs);
}

TEST(SyntheticPilot, ActsOnlyAfterItsReactionTime) {
  PilotProfile profile = testProfile();
  profile.reaction_time_s = 0.45;
  SyntheticPilot pilot(profile, emptyWorld(), 1);
  const std::vector<Step> s =
      flyScripted(&pilot, 1.0, [](double t) { return obsAt(t, 1.5, 0.0, 0.0, 0.0); });
  for (const Step& step : s) {
    if (step.t_s < 0.45 - 1e-9) {
      EXPECT_EQ(step.command, centredStick()) << step.t_s;
    }
  }
  EXPECT_GT(s.back().command.forward_mps, 1.5);  // then full forward
  EXPECT_EQ(pilot.lastReason(), CorrectionReason::kStart);
}

TEST(SyntheticPilot, NonFiniteObservationsAreDroppedAndCounted) {
  SyntheticPilot pilot(testProfile(), emptyWorld(), 1);
  VehicleObservation bad = obsAt(0.0, 1.5, 0.0, 0.0, 0.0);
  bad.yaw_rad = std::nan("");
  const StickCommand c = pilot.update(0.0, bad);
  EXPECT_TRUE(c.isFinite());
  EXPECT_EQ(pilot.droppedObservations(), 1u);
}

TEST(SyntheticPilot, StepPublishesSequenceSourceAndInputCount) {
  SyntheticPilot pilot(testProfile(), emptyWorld(), 1);
  std::uint64_t new_inputs = 0;
  OperatorInputSample last;
  for (int k = 0; k < 40; ++k) {
    last = pilot.step(k * kDt, obsAt(k * kDt, 1.5 + 2.0 * k * kDt, 0.0, 0.0, 2.0));
    EXPECT_EQ(last.sequence, static_cast<std::uint64_t>(k + 1));
    EXPECT_EQ(last.source, InputSource::kSynthetic);
    new_inputs += last.is_new_input ? 1 : 0;
  }
  EXPECT_EQ(last.input_count, pilot.inputCount());
  EXPECT_EQ(new_inputs, pilot.inputCount());
  EXPECT_EQ(last.command, pilot.command());
}

// ---- Chosen direction points into free space ------------------------------------------------

// Does the straight corridor of half-width w from p along heading h (up to length L) touch a
// true tree? Brute force against the world (not the pilot's noisy belief).
bool corridorHitsTree(const ForestWorld& world, const Eigen::Vector3d& p, double h, double w,
                      double length) {
  for (double s = 0.0; s <= length; s += 0.02) {
    const double x = p.x() + s * std::cos(h), y = p.y() + s * std::sin(h);
    for (const Tree& tree : world.trees) {
      if (std::hypot(x - tree.x_m, y - tree.y_m) < tree.radius_m + w) return true;
    }
  }
  return false;
}

TEST(SyntheticPilot, ChoosesTheOnlyGapInAWallOfTrees) {
  // GIVEN a wall of trunks at x = 10 every 0.6 m across the course, with one 3 m gap centred
  // at y = +3, and the vehicle hovering at (4, 0) facing +x (the gap is 26 deg to the left)
  ForestWorld world;
  for (double y = -10.0; y <= 10.0; y += 0.6) {
    if (std::abs(y - 3.0) < 1.5) continue;
    world.trees.push_back(Tree{10.0, y, 0.2, 4.0});
  }
  SyntheticPilot pilot(testProfile(), world, 3);
  // WHEN it looks for a while
  flyScripted(&pilot, 1.0, [](double t) { return obsAt(t, 4.0, 0.0, 0.0, 0.0); });
  // THEN its intent goes through the gap: the corridor (vehicle radius 0.25 m) along the intent
  // crosses the wall without touching a true trunk, and it turns the stick towards it (left)
  ASSERT_TRUE(pilot.hasIntent());
  const Eigen::Vector3d p(4.0, 0.0, 1.0);
  const double h = pilot.intentHeading();
  EXPECT_FALSE(corridorHitsTree(world, p, h, 0.25, 8.0)) << "intent " << h;
  EXPECT_GT(h, 0.2);
  EXPECT_GT(pilot.command().yaw_rate_radps, 0.0);
  // AND straight ahead (its heading before) would have hit the wall
  EXPECT_TRUE(corridorHitsTree(world, p, 0.0, 0.25, 8.0));
}

TEST(SyntheticPilot, TurnsAwayFromATreeStraightAhead) {
  // GIVEN one tree 5 m straight ahead on the course centre line
  ForestWorld world;
  world.trees.push_back(Tree{8.0, 0.0, 0.3, 4.0});
  SyntheticPilot pilot(testProfile(), world, 9);
  flyScripted(&pilot, 1.0, [](double t) { return obsAt(t, 3.0, 0.0, 0.0, 0.0); });
  // THEN the intent passes the tree with clearance, close to the goal direction (no detour
  // beyond what the tree needs), and the stick turns
  const Eigen::Vector3d p(3.0, 0.0, 1.0);
  const double h = pilot.intentHeading();
  EXPECT_FALSE(corridorHitsTree(world, p, h, 0.25, 10.0)) << "intent " << h;
  EXPECT_LT(std::abs(h), 0.6);
  EXPECT_NE(pilot.command().yaw_rate_radps, 0.0);
  EXPECT_TRUE(corridorHitsTree(world, p, 0.0, 0.25, 10.0));
}

TEST(SyntheticPilot, HoldsTheStickInAnEmptyForest) {
  // GIVEN no trees and a vehicle flying exactly the pilot's intent (straight +x at 2 m/s)
  SyntheticPilot pilot(testProfile(), emptyWorld(), 2);
  flyScripted(&pilot, 20.0, [](double t) { return obsAt(t, 1.5 + 2.0 * t, 0.0, 0.0, 2.0); });
  // THEN it deflects once (full forward at start) and then holds: a satisfied pilot is quiet
  EXPECT_EQ(pilot.inputCount(), 1u);
}

TEST(SyntheticPilot, CorrectsWhenProgressStallsButNotAtEveryStep) {
  // GIVEN an empty forest and a vehicle that hovers at x = 10 whatever the stick says (as if the
  // planner refused to move)
  SyntheticPilot pilot(testProfile(), emptyWorld(), 6);
  bool saw_stall = false;
  for (int k = 0; k * kDt <= 20.0; ++k) {
    pilot.update(k * kDt, obsAt(k * kDt, 10.0, 0.0, 0.0, 0.0));
    saw_stall = saw_stall || pilot.lastReason() == CorrectionReason::kStall;
  }
  // THEN it re-deflects because nothing happens (a stall correction), about once per stall
  // window (3 s), not at every 20 Hz step
  EXPECT_TRUE(saw_stall);
  EXPECT_GE(pilot.inputCount(), 3u);
  EXPECT_LE(pilot.inputCount(), 15u);
}

TEST(SyntheticPilot, StuckForTwoStallWindowsItLooksForAnotherWay) {
  // GIVEN an empty forest, so its best intent is straight ahead, and a vehicle that hovers at
  // x = 10 facing +x whatever the stick says (as a planner that will not take the gap it wants)
  SyntheticPilot pilot(testProfile(), emptyWorld(), 7);
  double intent_after_first_stall = 0.0;
  int stalls_seen = 0;
  std::uint64_t inputs = 0;
  for (int k = 0; k * kDt <= 12.0; ++k) {
    pilot.update(k * kDt, obsAt(k * kDt, 10.0, 0.0, 0.0, 0.0));
    if (pilot.inputCount() > inputs && pilot.lastReason() == CorrectionReason::kStall &&
        ++stalls_seen == 1) {
      intent_after_first_stall = pilot.intentHeading();
    }
    inputs = pilot.inputCount();
  }
  // THEN after one stall window it still wants straight ahead, but from the second one in a row
  // the heading it pushed along counts as blocked and its intent lies outside it (0.35 rad)
  ASSERT_GE(stalls_seen, 2);
  EXPECT_LT(std::abs(intent_after_first_stall), 0.2);
  EXPECT_GT(std::abs(pilot.intentHeading()), 0.35);
}

// ---- Turning ---------------------------------------------------------------------------------

TEST(SyntheticPilot, FacingBackwardsItKeepsTurningOneWayRound) {
  // GIVEN an empty forest (its intent is +x) and a vehicle flying backwards whose yaw wobbles
  // across pi (+-0.15 rad) whatever the stick says: the shorter way round flips with every wobble
  SyntheticPilot pilot(testProfile(), emptyWorld(), 8);
  int sign_changes = 0;
  double last_sign = 0.0;
  for (int k = 0; k * kDt <= 12.0; ++k) {
    const double t = k * kDt;
    const double yaw = kPiForTest + 0.15 * std::sin(1.3 * t);
    const StickCommand c = pilot.update(t, obsAt(t, 30.0 - 1.0 * t, 0.0, yaw, 1.0));
    if (std::abs(c.yaw_rate_radps) > 0.05) {
      const double sign = c.yaw_rate_radps > 0.0 ? 1.0 : -1.0;
      sign_changes += (last_sign != 0.0 && sign != last_sign) ? 1 : 0;
      last_sign = sign;
    }
  }
  // THEN it turns and keeps turning the way it chose (a pilot that reverses the stick at every
  // look never turns round; with turn_commit_rad = 0 it does so here)
  EXPECT_NE(last_sign, 0.0);
  EXPECT_EQ(sign_changes, 0);
}

TEST(SyntheticPilot, WhenTheVehicleTurnsFasterThanTheStickItStopsTheTurnInTime) {
  // GIVEN an empty forest seen through a wide camera (its intent is +x from the start), the
  // vehicle at yaw -1.4 rad and a closed loop in which the vehicle's yaw rate follows twice the
  // stick with a 0.3 s lag (as the yaw follows a planned velocity that bends faster than the
  // unicycle, and keeps bending for a moment after the stick is released)
  PilotConfig config;
  config.camera_horizontal_fov_rad = 3.0;
  SyntheticPilot pilot(testProfile(), emptyWorld(), 12, config);
  double yaw = -1.4, yaw_rate = 0.0, x = 1.5, y = 0.0;
  double overshoot = -1.0;
  StickCommand c;
  for (int k = 0; k * kDt <= 6.0; ++k) {
    const double t = k * kDt;
    c = pilot.update(t, obsAt(t, x, y, yaw, c.forward_mps));
    yaw_rate += (2.0 * c.yaw_rate_radps - yaw_rate) * kDt / 0.3;
    yaw += yaw_rate * kDt;
    x += c.forward_mps * std::cos(yaw) * kDt;
    y += c.forward_mps * std::sin(yaw) * kDt;
    overshoot = std::max(overshoot, yaw - pilot.intentHeading());
  }
  // THEN it extrapolates the turn it sees, not the one its stick asks for, and lets go early
  // enough: the heading passes the intent by less than 0.2 rad (0.10 rad; extrapolating
  // with the stick's rate instead gives 0.30 rad)
  ASSERT_LT(std::abs(pilot.intentHeading()), 0.2);
  EXPECT_LT(overshoot, 0.2);
}

// ---- Trust ----------------------------------------------------------------------------------

double firstCorrectionAfterStart(const std::vector<Step>& steps) {
  for (std::size_t i = 1; i < steps.size(); ++i) {
    if (steps[i].inputs >= 2 && steps[i - 1].inputs < 2) return steps[i].t_s;
  }
  return 1e9;
}

TEST(SyntheticPilot, LowerTrustCorrectsAHeadingDriftEarlier) {
  // GIVEN an empty forest and a vehicle whose heading drifts left at 0.05 rad/s while the
  // pilot wants +x; two pilots differing only in their trust (alpha_h^C = T(0))
  PilotProfile trusting = testProfile(), wary = testProfile();
  trusting.trust.initial_trust = 0.9;
  wary.trust.initial_trust = 0.3;
  auto motion = [](double t) { return obsAt(t, 1.5 + 2.0 * t, 0.0, 0.05 * t, 2.0); };
  SyntheticPilot a(trusting, emptyWorld(), 4), b(wary, emptyWorld(), 4);
  const double t_trusting = firstCorrectionAfterStart(flyScripted(&a, 10.0, motion));
  const double t_wary = firstCorrectionAfterStart(flyScripted(&b, 10.0, motion));
  // THEN both correct, the wary one clearly earlier (tolerance scaled by T / 0.75)
  EXPECT_LT(t_trusting, 10.0);
  EXPECT_LT(t_wary + 0.5, t_trusting) << t_wary << " vs " << t_trusting;
  EXPECT_LT(b.trust(), a.trust());
}

TEST(SyntheticPilot, LowerTrustReactsToANearbyTreeEarlier) {
  // GIVEN a tree 0.9 m beside the straight path at x = 14, flown at 2 m/s
  ForestWorld world;
  world.trees.push_back(Tree{14.0, 0.9, 0.2, 4.0});
  PilotProfile trusting = testProfile(), wary = testProfile();
  trusting.trust.initial_trust = 0.9;
  wary.trust.initial_trust = 0.3;
  auto motion = [](double t) { return obsAt(t, 1.5 + 2.0 * t, 0.0, 0.0, 2.0); };
  SyntheticPilot a(trusting, world, 4), b(wary, world, 4);
  const double t_trusting = firstCorrectionAfterStart(flyScripted(&a, 7.0, motion));
  const double t_wary = firstCorrectionAfterStart(flyScripted(&b, 7.0, motion));
  // THEN the wary pilot corrects first (it wants more clearance and more time to contact)
  EXPECT_LT(t_wary, 7.0);
  EXPECT_LT(t_wary, t_trusting) << t_wary << " vs " << t_trusting;
}

TEST(SyntheticPilot, OwnTrustFollowsWhatItPerceives) {
  // GIVEN the same pilot flying a clear course and one rushing at 2 m/s past a row of trunks
  // 0.5 m off its path (perceived safety low, visibility partly occluded)
  ForestWorld row;
  for (double x = 6.0; x < 40.0; x += 1.5) row.trees.push_back(Tree{x, 0.5, 0.2, 4.0});
  auto motion = [](double t) { return obsAt(t, 1.5 + 2.0 * t, 0.0, 0.0, 2.0); };
  SyntheticPilot clear(testProfile(), emptyWorld(), 8), scared(testProfile(), row, 8);
  flyScripted(&clear, 15.0, motion);
  flyScripted(&scared, 15.0, motion);
  // THEN the MPD updates (eqs. 16-19, one per second) raise trust above T(0) = 0.5 on the clear
  // course and lower it past the trunks
  EXPECT_GE(clear.trustState().k, 10);
  EXPECT_GT(clear.trust(), 0.6);
  EXPECT_LT(scared.trust(), 0.5);
  EXPECT_LT(scared.toleranceScale(), clear.toleranceScale());
}

// ---- Trust coupling ------------------------------------------------------------------------

// A weaving flight through a random forest (trust varies along it), one pilot, every step.
struct CoupledStep {
  Step step;
  double trust;
  double scale;
};

std::vector<CoupledStep> flyWeaving(SyntheticPilot* pilot, double duration_s) {
  std::vector<CoupledStep> steps;
  for (int k = 0; k * kDt <= duration_s; ++k) {
    const double t = k * kDt;
    const double yaw = 0.4 * std::sin(0.5 * t);
    const StickCommand c = pilot->update(t, obsAt(t, 1.5 + 1.5 * t, 3.0 * std::sin(0.2 * t), yaw,
                                                  1.5));
    steps.push_back({{t, c, pilot->inputCount()}, pilot->trust(), pilot->toleranceScale()});
  }
  return steps;
}

std::vector<Step> commandsOf(const std::vector<CoupledStep>& steps) {
  std::vector<Step> out;
  for (const CoupledStep& s : steps) out.push_back(s.step);
  return out;
}

TEST(SyntheticPilot, TrustCouplingOneIsTheProportionalPilotBitForBit) {
  // GIVEN a medium forest, a scripted weaving flight and three pilots that differ only in
  // trust_coupling: the default, an explicit 1.0 and 2.0
  const ForestWorld world = randomForest(100, 7);
  const PilotProfile profile = generatePilotProfiles()[3];
  PilotConfig one, two;
  one.trust_coupling = 1.0;
  two.trust_coupling = 2.0;
  SyntheticPilot a(profile, world, 42), b(profile, world, 42, one), c(profile, world, 42, two);
  const std::vector<CoupledStep> sa = flyWeaving(&a, 40.0);
  const std::vector<CoupledStep> sb = flyWeaving(&b, 40.0);
  const std::vector<CoupledStep> sc = flyWeaving(&c, 40.0);
  // THEN coupling 1 gives the default's commands bit for bit, its scale is exactly
  // clamp(T / 0.75, 0.5, 1.25) at every step, and the flight is sensitive to the coupling
  EXPECT_TRUE(sameSteps(commandsOf(sa), commandsOf(sb)));
  for (const CoupledStep& s : sb) {
    ASSERT_EQ(s.scale, std::clamp(s.trust / 0.75, 0.5, 1.25)) << s.step.t_s;
  }
  EXPECT_GT(b.inputCount(), 3u);
  EXPECT_FALSE(sameSteps(commandsOf(sa), commandsOf(sc)));
}

TEST(SyntheticPilot, TrustCouplingZeroIsATrustBlindPilot) {
  // GIVEN trust-blind pilots (coupling 0) starting wary (T = 0.3) and trusting (T = 0.95),
  // rushing past a row of trunks 0.5 m off the path (their trust falls)
  ForestWorld row;
  for (double x = 6.0; x < 40.0; x += 1.5) row.trees.push_back(Tree{x, 0.5, 0.2, 4.0});
  PilotConfig blind;
  blind.trust_coupling = 0.0;
  for (const double initial : {0.3, 0.95}) {
    PilotProfile profile = testProfile();
    profile.trust.initial_trust = initial;
    SyntheticPilot pilot(profile, row, 8, blind);
    // THEN the tolerance scale is exactly 1 before and throughout the flight
    EXPECT_EQ(pilot.toleranceScale(), 1.0);
    double lowest_trust = initial;
    for (int k = 0; k * kDt <= 15.0; ++k) {
      pilot.update(k * kDt, obsAt(k * kDt, 1.5 + 2.0 * k * kDt, 0.0, 0.0, 2.0));
      ASSERT_EQ(pilot.toleranceScale(), 1.0) << "T0 " << initial << " t " << k * kDt;
      lowest_trust = std::min(lowest_trust, pilot.trust());
    }
    EXPECT_LT(lowest_trust, initial - 0.05);  // its trust did move
  }
  for (const double trust : {0.0, 0.2, 0.75, 1.0}) {
    EXPECT_EQ(trustToleranceScale(trust, blind), 1.0) << trust;
  }
}

TEST(SyntheticPilot, TrustCouplingTwoSquaresTheTrustRatio) {
  // GIVEN a pilot with coupling 2 starting at T = 0.6 (below the nominal 0.75) and the same
  // pilot with coupling 1
  PilotProfile profile = testProfile();
  profile.trust.initial_trust = 0.6;
  PilotConfig squared;
  squared.trust_coupling = 2.0;
  SyntheticPilot pilot(profile, emptyWorld(), 3, squared), proportional(profile, emptyWorld(), 3);
  // THEN its scale is (0.6 / 0.75)^2 = 0.64 (the proportional one: 0.8)
  EXPECT_DOUBLE_EQ(pilot.toleranceScale(), 0.64);
  EXPECT_DOUBLE_EQ(proportional.toleranceScale(), 0.8);
  // AND while its trust falls past a row of trunks, the scale is clamp((T / 0.75)^2, 0.5, 1.25)
  ForestWorld row;
  for (double x = 6.0; x < 40.0; x += 1.5) row.trees.push_back(Tree{x, 0.5, 0.2, 4.0});
  SyntheticPilot scared(profile, row, 8, squared);
  int unclamped_below_nominal = 0;
  for (int k = 0; k * kDt <= 15.0; ++k) {
    scared.update(k * kDt, obsAt(k * kDt, 1.5 + 2.0 * k * kDt, 0.0, 0.0, 2.0));
    const double ratio = scared.trust() / 0.75;
    EXPECT_DOUBLE_EQ(scared.toleranceScale(), std::clamp(ratio * ratio, 0.5, 1.25)) << k * kDt;
    unclamped_below_nominal += (ratio < 1.0 && ratio * ratio > 0.5) ? 1 : 0;
  }
  EXPECT_GT(unclamped_below_nominal, 0);
  EXPECT_LT(scared.trust(), 0.6);
}

TEST(SyntheticPilot, RejectsATrustCouplingOutOfRange) {
  PilotConfig config;
  config.trust_coupling = -1.0;
  EXPECT_THROW(SyntheticPilot(testProfile(), emptyWorld(), 1, config), ConfigError);
  config.trust_coupling = 10.5;
  EXPECT_THROW(SyntheticPilot(testProfile(), emptyWorld(), 1, config), ConfigError);
  config.trust_coupling = std::nan("");
  EXPECT_THROW(SyntheticPilot(testProfile(), emptyWorld(), 1, config), ConfigError);
}

// ---- Pilot style: the assistive pilot ----------------------------------------------------------

PilotConfig assistiveConfig() {
  PilotConfig config;
  config.style = PilotStyle::kAssistive;
  return config;
}

TEST(SyntheticPilot, PilotStyleNamesRoundTripAndUnknownNamesAreRejected) {
  EXPECT_EQ(parsePilotStyle("gap"), PilotStyle::kGapChoosing);
  EXPECT_EQ(parsePilotStyle("assistive"), PilotStyle::kAssistive);
  EXPECT_STREQ(toString(PilotStyle::kGapChoosing), "gap");
  EXPECT_STREQ(toString(PilotStyle::kAssistive), "assistive");
  EXPECT_EQ(PilotConfig{}.style, PilotStyle::kGapChoosing);
  try {
    parsePilotStyle("zigzag");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("zigzag"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parsePilotStyle("Gap"), std::invalid_argument);
}

TEST(SyntheticPilot, AssistivePilotInOpenSpaceHeadsAtTheGoalWithFewInputs) {
  // GIVEN no trees and an assistive pilot on a vehicle flying straight +x (its goal direction)
  SyntheticPilot straight(testProfile(), emptyWorld(), 2, assistiveConfig());
  for (int k = 0; k * kDt <= 20.0; ++k) {
    straight.update(k * kDt, obsAt(k * kDt, 1.5 + 2.0 * k * kDt, 0.0, 0.0, 2.0));
    ASSERT_EQ(straight.intentHeading(), 0.0) << k * kDt;
  }
  // THEN it holds the stick after the start (one input)
  EXPECT_EQ(straight.inputCount(), 1u);
  EXPECT_EQ(straight.style(), PilotStyle::kAssistive);
  // AND flying a unicycle from 4 m off the centre line facing 0.4 rad away from it, it turns to
  // the goal direction (centre pull: -0.04 * y), reaches the far end and uses few inputs
  SyntheticPilot offset(testProfile(), emptyWorld(), 2, assistiveConfig());
  double x = 1.5, y = 4.0, yaw = 0.4;
  StickCommand c;
  bool reached = false;
  for (int k = 0; k * kDt <= 60.0 && !reached; ++k) {
    c = offset.update(k * kDt, obsAt(k * kDt, x, y, yaw, c.forward_mps));
    yaw += c.yaw_rate_radps * kDt;
    x += c.forward_mps * std::cos(yaw) * kDt;
    y += c.forward_mps * std::sin(yaw) * kDt;
    reached = x >= ForestWorld{}.length_m;
  }
  EXPECT_TRUE(reached);
  EXPECT_LT(std::abs(y), 2.0);
  EXPECT_LT(std::abs(yaw - offset.intentHeading()), 0.3);
  EXPECT_LE(offset.inputCount(), 8u);
}

// One trunk on the course centre line and a vehicle flying straight at it at 2 m/s (scripted,
// whatever the stick says) until its surface is 0.05 m from the trunk.
struct HeadOnRecord {
  double t_s;
  double true_clearance_m;  // vehicle (radius 0.25) surface to trunk surface
  double intent_rad;
  double forward_mps;
  double scale;
  CorrectionReason reason;
};

constexpr double kTrunkX = 12.0, kTrunkR = 0.3, kVehicleR = 0.25;

std::vector<HeadOnRecord> flyHeadOn(SyntheticPilot* pilot) {
  std::vector<HeadOnRecord> records;
  for (int k = 0;; ++k) {
    const double t = k * kDt;
    const double x = 1.5 + 2.0 * t;
    const double clearance = kTrunkX - kTrunkR - kVehicleR - x;
    if (clearance < 0.05) break;
    const StickCommand c = pilot->update(t, obsAt(t, x, 0.0, 0.0, 2.0));
    records.push_back({t, clearance, pilot->intentHeading(), c.forward_mps,
                       pilot->toleranceScale(), pilot->lastReason()});
  }
  return records;
}

ForestWorld headOnWorld() {
  ForestWorld world;
  world.trees.push_back(Tree{kTrunkX, 0.0, kTrunkR, 4.0});
  return world;
}

TEST(SyntheticPilot, AssistivePilotKeepsTheGoalHeadingAtATrunkUntilDangerWhileTheGapPilotReAims) {
  const PilotProfile profile = testProfile();
  SyntheticPilot assistive(profile, headOnWorld(), 9, assistiveConfig());
  SyntheticPilot gap(profile, headOnWorld(), 9);
  const std::vector<HeadOnRecord> as = flyHeadOn(&assistive);
  const std::vector<HeadOnRecord> gs = flyHeadOn(&gap);

  // The assistive pilot: cruise, intent = goal heading (0) until it slows down for the trunk.
  std::size_t slow = as.size();
  for (std::size_t i = 0; i < as.size(); ++i) {
    if (as[i].t_s > 1.0 && as[i].forward_mps < 0.5 * profile.cruise_speed_mps) {
      slow = i;
      break;
    }
  }
  ASSERT_LT(slow, as.size()) << "never slowed down";
  for (std::size_t i = 0; i <= slow; ++i) {
    ASSERT_EQ(as[i].intent_rad, 0.0) << "re-aimed before danger at t = " << as[i].t_s;
  }
  // It slows to its cautious speed because of the trunk, when the time to contact it would see
  // (after its reaction time, extrapolated over it) falls below its tolerance.
  EXPECT_EQ(as[slow].reason, CorrectionReason::kCollisionRisk);
  EXPECT_NEAR(as[slow].forward_mps, profile.cautious_speed_mps, 0.2 * profile.cautious_speed_mps);
  const double ttc_tol = profile.time_to_contact_tolerance_s / as[slow].scale;
  const double ttc = as[slow].true_clearance_m / 2.0;
  EXPECT_LT(ttc, ttc_tol + 0.1) << "slowed at t = " << as[slow].t_s;
  EXPECT_GT(ttc, ttc_tol - 0.4) << "slowed at t = " << as[slow].t_s;
  std::printf("assistive: slowed at t=%.2f s, ttc %.2f s (tolerance %.2f s)\n", as[slow].t_s, ttc,
              ttc_tol);

  // Only when contact looks imminent (clearance below half its tolerance) does it steer away.
  std::size_t away = as.size();
  for (std::size_t i = slow; i < as.size(); ++i) {
    if (std::abs(as[i].intent_rad) > 0.1) {
      away = i;
      break;
    }
  }
  ASSERT_LT(away, as.size()) << "never steered away";
  const double half_tol = 0.5 * profile.clearance_tolerance_m / as[away].scale;
  EXPECT_LT(as[away].true_clearance_m, half_tol + 0.15) << "t = " << as[away].t_s;
  EXPECT_GT(std::abs(as[away].intent_rad), 0.8);  // it turns hard away from the trunk
  EXPECT_TRUE(assistive.evading());
  std::printf("assistive: steered away at t=%.2f s, clearance %.2f m (half tolerance %.2f m)\n",
              as[away].t_s, as[away].true_clearance_m, half_tol);

  // The gap pilot in the same scene picks a gap beside the trunk well before any danger, still
  // at cruise speed.
  std::size_t gap_aim = gs.size();
  for (std::size_t i = 0; i < gs.size(); ++i) {
    if (std::abs(gs[i].intent_rad) > 0.1) {
      gap_aim = i;
      break;
    }
  }
  ASSERT_LT(gap_aim, gs.size()) << "gap pilot never re-aimed";
  EXPECT_LT(gs[gap_aim].t_s + 1.0, as[slow].t_s)
      << "gap pilot re-aimed at t = " << gs[gap_aim].t_s;
  EXPECT_GT(gs[gap_aim].forward_mps, 0.5 * profile.cruise_speed_mps);
  std::printf("gap: re-aimed at t=%.2f s, clearance %.2f m\n", gs[gap_aim].t_s,
              gs[gap_aim].true_clearance_m);
}

TEST(SyntheticPilot, AssistivePilotReturnsToCruiseAndTheGoalHeadingWhenTheDangerClears) {
  // GIVEN the head-on approach flown by an assistive pilot until it steers away, then the vehicle
  // passing the trunk on the side (as the assistance would) and flying on along +x
  const PilotProfile profile = testProfile();
  SyntheticPilot pilot(profile, headOnWorld(), 9, assistiveConfig());
  auto motion = [](double t) {
    // Straight at the trunk, then a sidestep to y = 1.5 between x = 9 and 11, then straight on.
    const double x = 1.5 + 2.0 * t;
    const double y = x < 9.0 ? 0.0 : (x < 11.0 ? 1.5 * (x - 9.0) / 2.0 : 1.5);
    const double yaw = (x >= 9.0 && x < 11.0) ? std::atan2(1.5, 2.0) : 0.0;
    return obsAt(t, x, y, yaw, 2.0);
  };
  bool saw_risk = false, saw_cleared = false;
  for (int k = 0; k * kDt <= 12.0; ++k) {
    pilot.update(k * kDt, motion(k * kDt));
    saw_risk = saw_risk || pilot.lastReason() == CorrectionReason::kCollisionRisk;
    saw_cleared = saw_cleared || (saw_risk && pilot.lastReason() == CorrectionReason::kRiskCleared);
  }
  // THEN once past it, it is back at cruise with its intent the goal heading (centre pull)
  EXPECT_TRUE(saw_risk);
  EXPECT_TRUE(saw_cleared);
  EXPECT_FALSE(pilot.evading());
  EXPECT_GT(pilot.command().forward_mps, 0.8 * profile.cruise_speed_mps);
  EXPECT_DOUBLE_EQ(pilot.intentHeading(), -0.04 * 1.5);
}

TEST(SyntheticPilot, AssistivePilotStuckTriesAnotherHeadingThenReturnsToTheGoal) {
  // GIVEN an empty forest and a vehicle that hovers at x = 10 facing +x for 8 s whatever the
  // stick says, then flies on along +x
  SyntheticPilot pilot(testProfile(), emptyWorld(), 7, assistiveConfig());
  auto motion = [](double t) {
    return t < 8.0 ? obsAt(t, 10.0, 0.0, 0.0, 0.0) : obsAt(t, 10.0 + 2.0 * (t - 8.0), 0.0, 0.0, 2.0);
  };
  double max_detour = 0.0;
  int stalls = 0;
  std::uint64_t inputs = 0;
  for (int k = 0; k * kDt <= 16.0; ++k) {
    pilot.update(k * kDt, motion(k * kDt));
    if (pilot.inputCount() > inputs && pilot.lastReason() == CorrectionReason::kStall) ++stalls;
    inputs = pilot.inputCount();
    if (k * kDt < 8.0) max_detour = std::max(max_detour, std::abs(pilot.intentHeading()));
  }
  // THEN while stuck it turns towards another heading (outside the blocked +-0.35 rad from the
  // second stall on) and, moving again, it wants the goal direction
  EXPECT_GE(stalls, 2);
  EXPECT_GE(max_detour, 0.35 - 1e-9);
  EXPECT_EQ(pilot.intentHeading(), 0.0);
}

// ---- Closed-loop sanity --------------------------------------------------------------------

TEST(SyntheticPilot, FliesAUnicycleThroughMediumForestsWithoutHittingTrees) {
  // GIVEN 20 random forests of 100 trees and the 15 generated pilots in turn, each flying a
  // kinematic unicycle that follows its stick exactly (no planner help at all)
  const std::vector<PilotProfile> profiles = generatePilotProfiles();
  int reached = 0, clean = 0;
  const int flights = 20;
  for (int i = 0; i < flights; ++i) {
    const ForestWorld world = randomForest(100, 100 + i);
    SyntheticPilot pilot(profiles[i % profiles.size()], world, 1000 + i);
    const FlightResult r = flyClosedLoop(&pilot, world, 150.0);
    reached += r.reached ? 1 : 0;
    clean += (r.reached && !r.collided) ? 1 : 0;
    // THEN every flight uses a sensible number of inputs (a novice, not 0 and not 1000)
    EXPECT_GE(r.inputs, 5u) << "flight " << i;
    EXPECT_LE(r.inputs, 200u) << "flight " << i;
    std::printf("flight %2d: reached=%d collided=%d t=%.1f s inputs=%llu trust=%.3f\n", i,
                r.reached, r.collided, r.time_s, static_cast<unsigned long long>(r.inputs),
                pilot.trust());
  }
  // AND most reach x = 70 without touching a tree (15/20 with these forests and profiles; the pilot
  // alone, with its reaction delay and noisy perception, has no planner to keep it clear)
  EXPECT_GE(clean, 14);
  EXPECT_GE(reached, 19);
}

}  // namespace
}  // namespace trustfly::op
