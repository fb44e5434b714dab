// Trust-aware weights (paper eqs. 37-38) and the planner config loader.
#include <trustfly/planner/planner_config.hpp>
#include <trustfly/planner/trust_weights.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace trustfly::planner {
namespace {

TEST(TrustWeights, ValuesAtThresholdsAndLimits) {
  // GIVEN the default parameters (T_L = 0.6, T_H = 0.9)
  const TrustWeightConfig c;
  ASSERT_DOUBLE_EQ(c.trust_low, 0.6);
  ASSERT_DOUBLE_EQ(c.trust_high, 0.9);
  // THEN at T_H the efficiency weight is halfway: lambda_t0 + Lambda_t / 2
  EXPECT_NEAR(trustAwareWeights(c, 0.9, true).time, c.time_weight_base + 0.5 * c.time_weight_gain,
              1e-12);
  // AND at T_L the safety weight is halfway: lambda_o0 + Lambda_o / 2
  EXPECT_NEAR(trustAwareWeights(c, 0.6, true).obstacle,
              c.obstacle_weight_base + 0.5 * c.obstacle_weight_gain, 1e-9);
  // AND the exact logistic values elsewhere (eq. 38)
  const double T = 0.75;
  EXPECT_NEAR(
      trustAwareWeights(c, T, true).time,
      c.time_weight_base + c.time_weight_gain / (1.0 + std::exp(-c.time_weight_slope * (T - 0.9))),
      1e-12);
  EXPECT_NEAR(trustAwareWeights(c, T, true).obstacle,
              c.obstacle_weight_base +
                  c.obstacle_weight_gain / (1.0 + std::exp(c.obstacle_weight_slope * (T - 0.6))),
              1e-9);
  // AND the limits: very high trust -> (lambda_t0 + Lambda_t, lambda_o0); very low trust ->
  // (lambda_t0, lambda_o0 + Lambda_o); no overflow far out
  const TrustWeights high = trustAwareWeights(c, 1e6, true);
  const TrustWeights low = trustAwareWeights(c, -1e6, true);
  EXPECT_NEAR(high.time, c.time_weight_base + c.time_weight_gain, 1e-12);
  EXPECT_NEAR(high.obstacle, c.obstacle_weight_base, 1e-12);
  EXPECT_NEAR(low.time, c.time_weight_base, 1e-12);
  EXPECT_NEAR(low.obstacle, c.obstacle_weight_base + c.obstacle_weight_gain, 1e-9);
  // AND monotone: efficiency rises and safety falls with trust
  double previous_t = -1.0, previous_o = 1e300;
  for (double trust = 0.0; trust <= 1.5; trust += 0.05) {
    const TrustWeights w = trustAwareWeights(c, trust, true);
    EXPECT_GT(w.time, previous_t);
    EXPECT_LT(w.obstacle, previous_o);
    previous_t = w.time;
    previous_o = w.obstacle;
  }
}

TEST(TrustWeights, TrustUnawareModeHasNoAdjustment) {
  const TrustWeightConfig c;
  for (double trust : {0.0, 0.6, 0.9, 1.3}) {
    const TrustWeights w = trustAwareWeights(c, trust, false);
    EXPECT_DOUBLE_EQ(w.time, c.time_weight_base);
    EXPECT_DOUBLE_EQ(w.obstacle, c.obstacle_weight_base);
  }
  // Non-finite trust is treated as 0: the most cautious weights.
  EXPECT_DOUBLE_EQ(trustAwareWeights(c, std::nan(""), true).obstacle,
                   trustAwareWeights(c, 0.0, true).obstacle);
}

TEST(TrustWeights, SafetyDistanceFollowsTrustLikeTheObstacleWeight) {
  // Xi_thr = Xi_0 + Delta_Xi / (1 + exp(k2 (T - T_L))): half the gain at T_L, the whole gain at
  // very low trust, none at very high trust; the baseline keeps Xi_0.
  TrustWeightConfig c;
  c.safety_distance_gain_m = 0.3;
  const double xi0 = 0.5;
  EXPECT_NEAR(trustAwareWeights(c, c.trust_low, true, xi0).safety_distance_m, xi0 + 0.15, 1e-12);
  EXPECT_NEAR(trustAwareWeights(c, -1e6, true, xi0).safety_distance_m, xi0 + 0.3, 1e-12);
  EXPECT_NEAR(trustAwareWeights(c, 1e6, true, xi0).safety_distance_m, xi0, 1e-12);
  for (const double T : {0.3, 0.55, 0.7, 0.95}) {
    const double low = 1.0 / (1.0 + std::exp(c.obstacle_weight_slope * (T - c.trust_low)));
    EXPECT_NEAR(trustAwareWeights(c, T, true, xi0).safety_distance_m, xi0 + 0.3 * low, 1e-12);
    EXPECT_DOUBLE_EQ(trustAwareWeights(c, T, false, xi0).safety_distance_m, xi0);
  }
  // Monotone: lower trust never shortens the safety distance.
  double previous = trustAwareWeights(c, 1.2, true, xi0).safety_distance_m;
  for (double T = 1.2; T >= 0.0; T -= 0.05) {
    const double xi = trustAwareWeights(c, T, true, xi0).safety_distance_m;
    EXPECT_GE(xi, previous);
    previous = xi;
  }
}

std::string errorOf(const std::string& yaml) {
  try {
    plannerConfigFromYaml(YAML::Load(yaml));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(PlannerConfig, ObstacleGainNotAboveTimeGainIsAnErrorNamingTheKey) {
  // GIVEN Lambda_o <= Lambda_t
  const std::string equal =
      errorOf("trust_weights: {time_weight_gain: 50.0, obstacle_weight_gain: 50.0}");
  const std::string below =
      errorOf("trust_weights: {time_weight_gain: 50.0, obstacle_weight_gain: 10.0}");
  // THEN loading fails naming the key
  EXPECT_NE(equal.find("planner.trust_weights.obstacle_weight_gain"), std::string::npos) << equal;
  EXPECT_NE(below.find("planner.trust_weights.obstacle_weight_gain"), std::string::npos) << below;
  // AND Lambda_o > Lambda_t loads, and so does a planner without trust-dependent weights
  EXPECT_EQ(errorOf("trust_weights: {time_weight_gain: 50.0, obstacle_weight_gain: 51.0}"), "");
  EXPECT_EQ(errorOf("trust_weights: {time_weight_gain: 0.0, obstacle_weight_gain: 0.0}"), "");
  EXPECT_NE(errorOf("trust_weights: {safety_distance_gain_m: -0.1}")
                .find("planner.trust_weights.safety_distance_gain_m"),
            std::string::npos);
}

TEST(PlannerConfig, UnknownOutOfRangeAndBadChoiceAreErrorsNamingTheKey) {
  EXPECT_NE(errorOf("tree: {max_nodez: 10}").find("planner.tree.max_nodez"), std::string::npos);
  EXPECT_NE(errorOf("safety: {vehicle_radius_m: -1.0}").find("planner.safety.vehicle_radius_m"),
            std::string::npos);
  EXPECT_NE(errorOf("mode: clever").find("planner.mode"), std::string::npos);
  EXPECT_NE(errorOf("trust_weights: {trust_low: 0.95}").find("planner.trust_weights.trust_low"),
            std::string::npos);
  EXPECT_NE(errorOf("tree: {max_depth: 20}\noptimizer: {pieces_per_primitive: 2}")
                .find("planner.optimizer.pieces_per_primitive"),
            std::string::npos);
}

TEST(PlannerConfig, ShippedFileLoadsWithPaperValues) {
  // GIVEN services/planner/config/planner.yaml
  const PlannerConfig c = loadPlannerConfig(TRUSTFLY_PLANNER_CONFIG_FILE);
  // THEN it carries Table 1 and the thresholds of sec. 5.3
  EXPECT_EQ(c.mode, PlannerMode::kTrustAware);
  EXPECT_EQ(c.tree.yaw_rate_count, 15);
  EXPECT_EQ(c.tree.vertical_velocity_count, 3);
  EXPECT_EQ(c.tree.duration_count, 5);
  EXPECT_DOUBLE_EQ(c.tree.duration_min_s, 0.3);
  EXPECT_DOUBLE_EQ(c.tree.duration_max_s, 1.5);
  EXPECT_DOUBLE_EQ(c.trust_weights.trust_low, 0.6);
  EXPECT_DOUBLE_EQ(c.trust_weights.trust_high, 0.9);
  EXPECT_GT(c.trust_weights.obstacle_weight_gain, c.trust_weights.time_weight_gain);
  // AND the baseline is the same file with one switch
  const PlannerConfig baseline = plannerConfigFromYaml(YAML::Load("mode: trust_unaware"));
  EXPECT_EQ(baseline.mode, PlannerMode::kTrustUnaware);
}

}  // namespace
}  // namespace trustfly::planner
