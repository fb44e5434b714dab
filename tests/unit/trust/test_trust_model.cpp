// MPD trust model: hand-computed sequences of eqs. (16)-(19), analytic S (10)-(12) and F (13)-(15),
// EWMA weights, and forward prediction == online filter.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "analytic_fields.hpp"
#include "trustfly/trust/trust_model.hpp"

namespace trustfly::trust {
namespace {

using test::ClippedField;
using test::CylinderField;
using test::EmptyField;
using test::HalfSpaceField;

constexpr double kTol = 1e-12;

// Feeds `windows` full windows of constant (S, F) and returns the update of each window.
std::vector<TrustUpdate> runWindows(TrustFilter* filter, const std::vector<double>& s_per_window,
                                    const std::vector<double>& f_per_window) {
  std::vector<TrustUpdate> updates;
  const int n_w = filter->config().window_samples;
  double t = 0.0;
  for (size_t w = 0; w < s_per_window.size(); ++w) {
    for (int i = 0; i < n_w; ++i) {
      const TrustUpdate u = filter->addSample(s_per_window[w], f_per_window[w], t);
      t += filter->config().sample_period_s;
      EXPECT_TRUE(u.accepted);
      EXPECT_EQ(u.updated, i == n_w - 1) << "window " << w << " sample " << i;
      if (u.updated) {
        updates.push_back(u);
      }
    }
  }
  return updates;
}

TEST(TrustSequence, InitialStateIsTable2) {
  // GIVEN the default config WHEN a filter starts THEN T(0) = α_h^C = 0.5 and C(0) = C_m^m = 0.85.
  TrustFilter filter(TrustConfig{});
  EXPECT_EQ(filter.state().trust, 0.5);
  EXPECT_EQ(filter.state().capability, 0.85);
  EXPECT_EQ(filter.state().k, 0);
  // AND T stays at T(0) for the first N_w - 1 samples (eq. (19): T(t) = T(k) on [t_k, t_k+1)).
  for (int i = 0; i < 19; ++i) {
    const TrustUpdate u = filter.addSample(0.1, 0.1, 0.05 * i);
    EXPECT_FALSE(u.updated);
    EXPECT_EQ(u.trust, 0.5);
    EXPECT_EQ(u.capability, 0.85);
  }
}

TEST(TrustSequence, RisingPerformanceUsesAlphaPlus) {
  // GIVEN S = F = 1 for three windows, so P_S = P_F = 1 and P = 0.5*1 + 0.5*1 = 1 (17).
  TrustFilter filter(TrustConfig{});
  const auto u = runWindows(&filter, {1, 1, 1}, {1, 1, 1});
  ASSERT_EQ(u.size(), 3u);
  // k = 1: Δ*P = 0.92*1 - 0.5*0.85 = 0.495 > 0 -> α* = α+ = 0.09            (8), (7)
  //        ∂P = 1/0.85;  T1 = 0.91*0.5 + 0.09*0.92/0.85 = 0.455 + 0.0974117647 = 0.5524117647
  //        C1 = 0.98*0.85 + 0.02*1 = 0.853                                      (19), (18)
  EXPECT_EQ(u[0].k, 1);
  EXPECT_NEAR(u[0].performance, 1.0, kTol);
  EXPECT_EQ(u[0].alpha_star, 0.09);
  EXPECT_NEAR(u[0].trust, 0.455 + 0.09 * 0.92 / 0.85, kTol);
  EXPECT_NEAR(u[0].trust, 0.552411764706, 1e-11);
  EXPECT_NEAR(u[0].capability, 0.853, kTol);
  // k = 2: Δ*P = 0.92 - 0.5524117647*0.853 = 0.4487927647 > 0 -> α+
  //        T2 = 0.91*0.5524117647 + 0.09*0.92/0.853 = 0.5026947059 + 0.0970691676 = 0.5997638735
  //        C2 = 0.98*0.853 + 0.02 = 0.85594
  EXPECT_EQ(u[1].alpha_star, 0.09);
  EXPECT_NEAR(u[1].trust, 0.599763873526, 1e-11);
  EXPECT_NEAR(u[1].capability, 0.85594, kTol);
  // k = 3: Δ*P = 0.92 - 0.5997638735*0.85594 = 0.4066381101 > 0 -> α+
  //        T3 = 0.91*0.5997638735 + 0.09*0.92/0.85594 = 0.6425208774;  C3 = 0.8588212
  EXPECT_NEAR(u[2].trust, 0.642520877415, 1e-11);
  EXPECT_NEAR(u[2].capability, 0.8588212, kTol);
  EXPECT_NEAR(filter.state().delta_star_performance, 0.406638110094, 1e-11);
}

TEST(TrustSequence, FallingPerformanceUsesAlphaMinus) {
  // GIVEN S = F = 0.2, so P = 0.2.
  TrustFilter filter(TrustConfig{});
  const auto u = runWindows(&filter, {0.2, 0.2}, {0.2, 0.2});
  ASSERT_EQ(u.size(), 2u);
  // k = 1: Δ*P = 0.92*0.2 - 0.5*0.85 = 0.184 - 0.425 = -0.241 < 0 -> α* = α- = 0.42
  //        T1 = 0.58*0.5 + 0.42*0.92*0.2/0.85 = 0.29 + 0.0909176471 = 0.3809176471
  //        C1 = 0.98*0.85 + 0.02*0.2 = 0.833 + 0.004 = 0.837
  EXPECT_EQ(u[0].alpha_star, 0.42);
  EXPECT_NEAR(u[0].trust, 0.29 + 0.42 * 0.92 * 0.2 / 0.85, kTol);
  EXPECT_NEAR(u[0].capability, 0.837, kTol);
  // k = 2: Δ*P = 0.184 - 0.3809176471*0.837 = -0.1348280706 -> α-
  //        T2 = 0.58*0.3809176471 + 0.42*0.184/0.837 = 0.2209322353 + 0.0923297491 = 0.3132619844
  //        C2 = 0.98*0.837 + 0.004 = 0.82426
  EXPECT_EQ(u[1].alpha_star, 0.42);
  EXPECT_NEAR(u[1].trust, 0.313261984398, 1e-11);
  EXPECT_NEAR(u[1].capability, 0.82426, kTol);
}

TEST(TrustSequence, RiseThenFallSwitchesBranch) {
  // GIVEN P = 1 then P = 0.2 (S = 1, F = 1 then S = 0.3, F = 0.1: P = 0.5*0.3 + 0.5*0.1 = 0.2).
  TrustFilter filter(TrustConfig{});
  const auto u = runWindows(&filter, {1.0, 0.3}, {1.0, 0.1});
  ASSERT_EQ(u.size(), 2u);
  EXPECT_EQ(u[0].alpha_star, 0.09);
  // k = 2: Δ*P = 0.92*0.2 - 0.5524117647*0.853 = 0.184 - 0.4712072353 = -0.2872072353 -> α-
  //        T2 = 0.58*0.5524117647 + 0.42*0.184/0.853 = 0.3203988235 + 0.0905978898 = 0.4109967133
  //        C2 = 0.98*0.853 + 0.02*0.2 = 0.83594 + 0.004 = 0.83994
  EXPECT_NEAR(u[1].performance_safety, 0.3, kTol);
  EXPECT_NEAR(u[1].performance_visibility, 0.1, kTol);
  EXPECT_NEAR(u[1].performance, 0.2, kTol);
  EXPECT_EQ(u[1].alpha_star, 0.42);
  EXPECT_NEAR(u[1].trust, 0.41099671333, 1e-10);
  EXPECT_NEAR(u[1].capability, 0.83994, kTol);
}

TEST(TrustSequence, FlatPerformanceInsideDeadBandHoldsTrust) {
  // GIVEN P chosen so that α_h^P P = T(0) C(0): P = 0.425/0.92 = 0.4619565217, Δ*P = 0.
  const double p_flat = 0.425 / 0.92;
  TrustFilter filter(TrustConfig{});
  const auto u = runWindows(&filter, {p_flat, p_flat}, {p_flat, p_flat});
  ASSERT_EQ(u.size(), 2u);
  // k = 1: |Δ*P| ~ 1e-17 <= dead band 1e-3 -> α* = 0 (7): T1 = T0 = 0.5 exactly,
  //        but C still moves (18): C1 = 0.98*0.85 + 0.02*0.4619565217 = 0.8422391304
  EXPECT_EQ(u[0].alpha_star, 0.0);
  EXPECT_EQ(u[0].trust, 0.5);
  EXPECT_NEAR(u[0].capability, 0.833 + 0.02 * p_flat, kTol);
  // k = 2: Δ*P = 0.425 - 0.5*0.8422391304 = 0.0038804348 > 1e-3 -> α+ (C fell, so the same P
  //        now beats expectation): T2 = 0.91*0.5 + 0.09*0.425/0.8422391304 = 0.5004146556
  EXPECT_EQ(u[1].alpha_star, 0.09);
  EXPECT_NEAR(u[1].trust, 0.500414655551, 1e-11);
}

TEST(TrustSequence, SmallNonZeroDeltaIsInsideDeadBand) {
  // GIVEN Δ*P = +0.0005 (P = 0.4255/0.92) WHEN dead band = 1e-3 THEN α* = 0; WHEN dead band = 0
  // (literal eq. (7)) THEN α* = α+.
  const double p = (0.425 + 0.0005) / 0.92;
  TrustFilter banded(TrustConfig{});
  EXPECT_EQ(runWindows(&banded, {p}, {p})[0].alpha_star, 0.0);
  TrustConfig literal;
  literal.dead_band = 0.0;
  TrustFilter unbanded(literal);
  const auto u = runWindows(&unbanded, {p}, {p});
  EXPECT_EQ(u[0].alpha_star, 0.09);
  EXPECT_NEAR(u[0].trust, 0.91 * 0.5 + 0.09 * 0.92 * p / 0.85, kTol);
}

TEST(TrustSequence, RejectsInvalidSamplesWithoutChangingState) {
  TrustFilter filter(TrustConfig{});
  EXPECT_FALSE(filter.addSample(std::nan(""), 0.5, 0.0).accepted);
  EXPECT_FALSE(filter.addSample(0.5, 1.5, 0.0).accepted);
  EXPECT_FALSE(filter.addSample(-0.1, 0.5, 0.0).accepted);
  EXPECT_EQ(filter.state().samples_rejected, 3);
  EXPECT_EQ(filter.state().samples_total, 0);
  EXPECT_EQ(filter.state().window_count, 0);
}

// ---- EWMA (16) ---------------------------------------------------------------------------

TEST(TrustEwma, ConstantInputGivesExactlyThatValue) {
  for (double decay : {0.8, 0.3, 1.0}) {
    TrustConfig config;
    config.ewma_decay = decay;
    TrustState state = initialTrustState(config);
    for (int i = 0; i < 19; ++i) {
      addTrustSample(config, &state, 0.37, 0.91, 0.0);
    }
    EXPECT_EQ(ewmaSafety(config, state), 0.37) << "decay " << decay;
    EXPECT_EQ(ewmaVisibility(config, state), 0.91) << "decay " << decay;
  }
}

TEST(TrustEwma, RecentSamplesWeighMoreForDecayBelowOne) {
  // GIVEN N_w = 3, α = 0.5: weights newest..oldest = 1, 0.5, 0.25 (sum 1.75).
  TrustConfig config;
  config.window_samples = 3;
  config.ewma_decay = 0.5;
  TrustState recent_high = initialTrustState(config);
  for (double s : {0.0, 0.0, 1.0}) {  // newest = 1
    addTrustSample(config, &recent_high, s, 1.0, 0.0);
  }
  TrustState old_high = initialTrustState(config);
  for (double s : {1.0, 0.0, 0.0}) {  // oldest = 1
    addTrustSample(config, &old_high, s, 1.0, 0.0);
  }
  // THEN P_S = 1/1.75 = 0.5714285714 vs 0.25/1.75 = 0.1428571429 (the update used the same values).
  EXPECT_NEAR(recent_high.performance_safety, 1.0 / 1.75, kTol);
  EXPECT_NEAR(old_high.performance_safety, 0.25 / 1.75, kTol);
  EXPECT_GT(recent_high.performance_safety, old_high.performance_safety);
  // AND with α = 1 it is the plain mean 1/3 either way.
  config.ewma_decay = 1.0;
  TrustState flat = initialTrustState(config);
  for (double s : {0.0, 0.0, 1.0}) {
    addTrustSample(config, &flat, s, 1.0, 0.0);
  }
  EXPECT_NEAR(flat.performance_safety, 1.0 / 3.0, kTol);
}

TEST(TrustEwma, WindowIsTheLastNwSamplesAcrossUpdates) {
  // GIVEN N_w = 2, α = 0.5 WHEN samples 1, 1 | 0, 1 THEN the 2nd update sees only (0, 1):
  // P_S = (1*1 + 0.5*0)/1.5 = 2/3 (newest = 1).
  TrustConfig config;
  config.window_samples = 2;
  config.ewma_decay = 0.5;
  TrustState state = initialTrustState(config);
  for (double s : {1.0, 1.0, 0.0, 1.0}) {
    addTrustSample(config, &state, s, 1.0, 0.0);
  }
  EXPECT_EQ(state.k, 2);
  EXPECT_NEAR(state.performance_safety, 2.0 / 3.0, kTol);
}

// ---- Safety (10)-(12) --------------------------------------------------------------------

TEST(TrustSafety, ObstacleAheadAtKnownDistanceAndSpeed) {
  // GIVEN a wall x >= 5 and the vehicle at x = 3 (Δd = 2 m) flying at 2 m/s towards it:
  // v_d = 2, S = exp(-γ v_d^2 / (2Δd)) = exp(-2*4/4) = exp(-2).
  const TrustConfig config;
  const HalfSpaceField wall(Eigen::Vector3d::UnitX(), 5.0);
  const auto f = sampleFactors(config, {3, 0, 1}, {2, 0, 0}, 0.0, wall);
  ASSERT_TRUE(f);
  EXPECT_NEAR(f->clearance_m, 2.0, kTol);
  EXPECT_NEAR(f->approach_speed_mps, 2.0, kTol);
  EXPECT_NEAR(f->safety, std::exp(-2.0), kTol);
  // AND obliquely at (1, 1, 0) m/s only the normal component counts: v_d = 1, S = exp(-0.5).
  EXPECT_NEAR(sampleFactors(config, {3, 0, 1}, {1, 1, 0}, 0.0, wall)->safety, std::exp(-0.5), kTol);
}

TEST(TrustSafety, CylinderApproachUsesRadialComponent) {
  // GIVEN a tree at the origin, R = 0.5, vehicle at (2, 0, 1): Δd = 1.5, d points to -x.
  // v = (-1.5, 0.3, 0.2): v_d = 1.5, S = exp(-2*2.25/(2*1.5)) = exp(-1.5).
  const TrustConfig config;
  const CylinderField tree(0.0, 0.0, 0.5);
  double v_d = 0.0;
  Eigen::Vector3d g;
  double d = 0.0;
  ASSERT_TRUE(tree.distanceAndGradient({2, 0, 1}, &d, &g));
  EXPECT_NEAR(safetyFactor(config, d, g, {-1.5, 0.3, 0.2}, &v_d), std::exp(-1.5), kTol);
  EXPECT_NEAR(v_d, 1.5, kTol);
}

TEST(TrustSafety, RecedingAndAtRest) {
  const HalfSpaceField wall(Eigen::Vector3d::UnitX(), 5.0);
  TrustConfig approach_only;
  // Receding at 2 m/s: approach-only v_d = max(-2, 0) = 0 -> S = 1.
  EXPECT_EQ(sampleFactors(approach_only, {3, 0, 1}, {-2, 0, 0}, 0.0, wall)->safety, 1.0);
  // At rest: v_d = 0 -> S = 1 in both modes, even close to the wall.
  EXPECT_EQ(sampleFactors(approach_only, {4.9, 0, 1}, {0, 0, 0}, 0.0, wall)->safety, 1.0);
  // Literal (11)-(12): v_d = -2, v_d^2 = 4 -> S = exp(-2) as for approach.
  TrustConfig literal;
  literal.approach_mode = ApproachMode::kLiteral;
  EXPECT_NEAR(sampleFactors(literal, {3, 0, 1}, {-2, 0, 0}, 0.0, wall)->safety, std::exp(-2.0),
              kTol);
  EXPECT_EQ(sampleFactors(literal, {4.9, 0, 1}, {0, 0, 0}, 0.0, wall)->safety, 1.0);
}

TEST(TrustSafety, DistanceFlooredAtEpsilonAndZeroInContact) {
  const TrustConfig config;                             // ε = 0.01 m
  const Eigen::Vector3d g = -Eigen::Vector3d::UnitX();  // obstacle towards +x
  // Δd = 0.001 < ε: S = exp(-2 * 0.01 / (2 * 0.01)) = exp(-1) for v_d = 0.1.
  EXPECT_NEAR(safetyFactor(config, 0.001, g, {0.1, 0, 0}), std::exp(-1.0), kTol);
  // Contact (Δd <= 0): S = 0 by default, floored value with zero_in_collision = false.
  EXPECT_EQ(safetyFactor(config, -0.05, g, {0, 0, 0}), 0.0);
  TrustConfig floored;
  floored.safety_zero_in_collision = false;
  EXPECT_NEAR(safetyFactor(floored, -0.05, g, {0.1, 0, 0}), std::exp(-1.0), kTol);
}

TEST(TrustSafety, OutsideFieldOrNonFiniteIsNoSample) {
  const EmptyField empty;
  const ClippedField clipped(empty, 0.0);
  EXPECT_FALSE(sampleFactors(TrustConfig{}, {1, 0, 1}, {0, 0, 0}, 0.0, clipped));
  EXPECT_FALSE(sampleFactors(TrustConfig{}, {-1, 0, 1}, {std::nan(""), 0, 0}, 0.0, clipped));
}

// ---- Visibility (13)-(15) ----------------------------------------------------------------

TEST(TrustVisibility, AllSpheresClearGivesOne) {
  // Every Ξ(c_i) = 100 m >= r_i <= ρL = 2.4 m.
  EXPECT_EQ(visibilityFactor(TrustConfig{}, {0, 0, 1}, 0.7, EmptyField()), 1.0);
}

TEST(TrustVisibility, CeilingOccludesOuterSpheresExactly) {
  // GIVEN a ceiling 1.2 m above the vehicle: every centre (same altitude) has Ξ = 1.2.
  // r_i = ρ ψ_i L = 0.8 * (i/20) * 3 = 0.12 i. Occluded for r_i > 1.2 <=> i = 11..20.
  // Σ r_i^2 = 0.0144 * Σ_{1..20} i^2 = 0.0144 * 2870 = 41.328
  // Σ_{11..20} (r_i^2 - 1.44) = 0.0144 * (2870 - 385) - 10 * 1.44 = 35.784 - 14.4 = 21.384
  // F = 1 - 21.384 / 41.328 = 0.4825783972
  const HalfSpaceField ceiling(Eigen::Vector3d::UnitZ(), 2.2);
  for (double yaw : {0.0, 1.0, -2.5}) {  // the ceiling does not care where we look
    EXPECT_NEAR(visibilityFactor(TrustConfig{}, {0, 0, 1.0}, yaw, ceiling), 1.0 - 21.384 / 41.328,
                1e-12);
  }
}

TEST(TrustVisibility, WallAheadMatchesBruteForceAndWallBehindIsClear) {
  // GIVEN a wall 2 m ahead (x >= 2) WHEN facing it (yaw 0) THEN Ξ_i = max(2 - 0.15 i, 0), the
  // centres from i = 14 on are inside the wall (fully occluded); compare with the sum by hand.
  const HalfSpaceField wall(Eigen::Vector3d::UnitX(), 2.0);
  double occluded = 0.0, total = 0.0;
  for (int i = 1; i <= 20; ++i) {
    const double r = 0.12 * i;
    const double xi = std::max(2.0 - 0.15 * i, 0.0);
    occluded += std::max(0.0, r * r - xi * xi);
    total += r * r;
  }
  EXPECT_NEAR(visibilityFactor(TrustConfig{}, {0, 0, 1}, 0.0, wall), 1.0 - occluded / total, 1e-12);
  EXPECT_LT(1.0 - occluded / total, 0.5);
  // WHEN facing away (yaw π): Ξ_i = 2 + 0.15 i > 0.12 i = r_i for all i THEN F = 1.
  EXPECT_EQ(visibilityFactor(TrustConfig{}, {0, 0, 1}, M_PI, wall), 1.0);
}

TEST(TrustVisibility, CentresOutsideFieldCountAsClear) {
  // GIVEN the ceiling field clipped at x <= 1.5 and yaw 0: centres x = 0.15 i, so i = 11..20
  // are outside -> counted clear; i <= 10 have r_i <= 1.2 = Ξ -> clear too. F = 1, 10 outside.
  const HalfSpaceField ceiling(Eigen::Vector3d::UnitZ(), 2.2);
  const ClippedField clipped(ceiling, 1.5);
  int outside = 0;
  EXPECT_EQ(visibilityFactor(TrustConfig{}, {0, 0, 1}, 0.0, clipped, &outside), 1.0);
  EXPECT_EQ(outside, 10);
}

// ---- Forward prediction ------------------------------------------------------------------

TEST(TrustPredict, EqualsOnlineFilterOnTheSameSamples) {
  // GIVEN a tree and a path passing it, and a start state mid-window (7 samples in)
  const TrustConfig config;
  const CylinderField tree(6.0, 0.4, 0.3);
  TrustFilter online(config);
  for (int i = 0; i < 27; ++i) {
    online.addSample(0.9, 0.8, 0.05 * i);
  }
  const TrustState start = online.state();
  ASSERT_EQ(start.samples_since_update, 7);
  constexpr int kN = 60;
  std::vector<Eigen::Vector3d> p(kN), v(kN);
  std::vector<double> yaw(kN);
  for (int j = 0; j < kN; ++j) {
    const double t = 0.05 * j;
    p[j] = Eigen::Vector3d(2.0 * t, 0.3 * std::sin(t), 1.0);
    v[j] = Eigen::Vector3d(2.0, 0.3 * std::cos(t), 0.0);
    yaw[j] = std::atan2(v[j].y(), v[j].x());
  }
  // WHEN predicting
  TrustState end;
  const double predicted =
      predictAverageTrust(config, start, p.data(), v.data(), yaw.data(), kN, tree, &end);
  // THEN it equals the mean of T after each sample of the online filter, bit for bit
  double sum = 0.0;
  int updates = 0;
  for (int j = 0; j < kN; ++j) {
    const auto f = sampleFactors(config, p[j], v[j], yaw[j], tree);
    ASSERT_TRUE(f);
    const TrustUpdate u = online.addSample(f->safety, f->visibility, 1.35 + 0.05 * j);
    updates += u.updated ? 1 : 0;
    sum += u.trust;
  }
  EXPECT_EQ(updates, 3);  // samples 13, 33, 53 close windows
  EXPECT_EQ(predicted, sum / kN);
  EXPECT_EQ(end.trust, online.state().trust);
  EXPECT_EQ(end.capability, online.state().capability);
  EXPECT_EQ(end.k, online.state().k);
  // AND the object form and the factor form agree
  const TrustModel model(config);
  EXPECT_EQ(model.predictAverageTrust(start, p.data(), v.data(), yaw.data(), kN, tree), predicted);
  std::vector<double> s(kN), fv(kN);
  for (int j = 0; j < kN; ++j) {
    const auto f = sampleFactors(config, p[j], v[j], yaw[j], tree);
    s[j] = f->safety;
    fv[j] = f->visibility;
  }
  EXPECT_EQ(predictAverageTrust(config, start, s.data(), fv.data(), kN), predicted);
  // AND the start state is untouched (prediction works on a copy)
  EXPECT_EQ(start.samples_since_update, 7);
}

TEST(TrustPredict, SegmentsChainedFromParentStateEqualWholePath) {
  // GIVEN a 50-sample path split as 12 + 25 + 13 (a root-to-leaf path through two tree nodes)
  const TrustConfig config;
  const CylinderField tree(3.0, -0.5, 0.25);
  constexpr int kN = 50;
  std::vector<Eigen::Vector3d> p(kN), v(kN, Eigen::Vector3d(2.0, 0.0, 0.1));
  std::vector<double> yaw(kN, 0.0);
  for (int j = 0; j < kN; ++j) {
    p[j] = Eigen::Vector3d(0.1 * j, 0.0, 1.0 + 0.005 * j);
  }
  const TrustState start = initialTrustState(config);
  TrustState whole_end;
  const double whole =
      predictAverageTrust(config, start, p.data(), v.data(), yaw.data(), kN, tree, &whole_end);
  // WHEN predicting segment by segment, each continuing the previous segment's prediction
  TrustPrediction a, b, c;
  predictTrustSegment(config, start, &p[0], &v[0], &yaw[0], 12, tree, &a);
  predictTrustSegment(config, a, &p[12], &v[12], &yaw[12], 25, tree, &b);
  predictTrustSegment(config, b, &p[37], &v[37], &yaw[37], 13, tree, &c);
  // THEN the chained average and the end state equal the whole-path prediction, bit for bit
  EXPECT_EQ(c.samples, kN);
  EXPECT_EQ(c.averageTrust(), whole);
  EXPECT_EQ(c.trust_sum / kN, whole);
  EXPECT_EQ(c.end.trust, whole_end.trust);
  EXPECT_EQ(c.end.capability, whole_end.capability);
  EXPECT_EQ(c.end.k, 2);
  // AND every prefix equals its own whole-path prediction (what a tree node holds)
  EXPECT_EQ(a.averageTrust(),
            predictAverageTrust(config, start, p.data(), v.data(), yaw.data(), 12, tree));
  EXPECT_EQ(b.averageTrust(),
            predictAverageTrust(config, start, p.data(), v.data(), yaw.data(), 37, tree));
  // AND continuing in place (out aliases the parent) works, and an empty segment is neutral
  TrustPrediction in_place = a;
  predictTrustSegment(config, in_place, &p[12], &v[12], &yaw[12], 25, tree, &in_place);
  EXPECT_EQ(in_place.averageTrust(), b.averageTrust());
  TrustPrediction empty;
  predictTrustSegment(config, c, &p[0], &v[0], &yaw[0], 0, tree, &empty);
  EXPECT_EQ(empty.averageTrust(), whole);
  EXPECT_EQ(startPrediction(start).averageTrust(), start.trust);
  EXPECT_NE(whole, start.trust);  // the path did move trust (two updates happened)
}

TEST(TrustPredict, StateRebuiltFromPublishedFieldsPredictsTheSame) {
  // GIVEN an online filter after 2 updates and 9 more samples, and a copy rebuilt from
  // (k, T, C, the 9 samples since the update) as a trust message would carry them
  const TrustConfig config;
  TrustFilter online(config);
  std::vector<double> s_recent, f_recent;
  for (int i = 0; i < 49; ++i) {
    const double s = 0.5 + 0.5 * std::sin(0.3 * i), f = 0.7 + 0.2 * std::cos(0.2 * i);
    online.addSample(s, f, 0.05 * i);
    if (i >= 40) {
      s_recent.push_back(s);
      f_recent.push_back(f);
    }
  }
  const TrustState& live = online.state();
  ASSERT_EQ(live.samples_since_update, 9);
  const TrustState rebuilt = makeTrustState(config, live.k, live.trust, live.capability,
                                            s_recent.data(), f_recent.data(), 9);
  // WHEN both predict the same 45 samples THEN the averages and end states agree exactly
  std::vector<double> s(45), f(45);
  for (int j = 0; j < 45; ++j) {
    s[j] = 0.4 + 0.01 * j;
    f[j] = 0.9 - 0.01 * j;
  }
  TrustState end_live, end_rebuilt;
  EXPECT_EQ(predictAverageTrust(config, live, s.data(), f.data(), 45, &end_live),
            predictAverageTrust(config, rebuilt, s.data(), f.data(), 45, &end_rebuilt));
  EXPECT_EQ(end_live.trust, end_rebuilt.trust);
  EXPECT_EQ(end_live.capability, end_rebuilt.capability);
  EXPECT_EQ(end_live.k, end_rebuilt.k);
}

TEST(TrustPredict, ShortPathBeforeAnyUpdateReturnsStartTrust) {
  const TrustConfig config;
  const TrustState start = initialTrustState(config);
  std::vector<Eigen::Vector3d> p(10, Eigen::Vector3d(0, 0, 1)), v(10, Eigen::Vector3d::Zero());
  std::vector<double> yaw(10, 0.0);
  EXPECT_EQ(predictAverageTrust(config, start, p.data(), v.data(), yaw.data(), 10, EmptyField()),
            0.5);
  EXPECT_EQ(predictAverageTrust(config, start, p.data(), v.data(), yaw.data(), 0, EmptyField()),
            0.5);
}

TEST(TrustPredict, SafeOpenPathPredictsHigherTrustThanRiskyPath) {
  // GIVEN two 40-sample paths from the same state, one in the open and one rushing at a wall,
  // THEN the open path's average trust is higher (what the planner's w_T term relies on).
  const TrustConfig config;
  TrustState start = initialTrustState(config);
  for (int i = 0; i < 19; ++i) {
    addTrustSample(config, &start, 0.8, 0.8, 0.0);
  }
  const HalfSpaceField wall(Eigen::Vector3d::UnitX(), 3.0);
  std::vector<Eigen::Vector3d> p(40), v(40, Eigen::Vector3d(2, 0, 0)), p_open(40),
      v_open(40, Eigen::Vector3d(0, 2, 0));
  std::vector<double> yaw(40, 0.0), yaw_open(40, M_PI_2);
  for (int j = 0; j < 40; ++j) {
    p[j] = Eigen::Vector3d(0.05 * j, 0, 1);
    p_open[j] = Eigen::Vector3d(0, 0.1 * j, 1);
  }
  const double risky = predictAverageTrust(config, start, p.data(), v.data(), yaw.data(), 40, wall);
  const double open =
      predictAverageTrust(config, start, p_open.data(), v_open.data(), yaw_open.data(), 40, wall);
  EXPECT_GT(open, risky);
}

}  // namespace
}  // namespace trustfly::trust
