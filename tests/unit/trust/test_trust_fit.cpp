// Human-factor estimation: recovers known α_h^P, α_h^+, α_h^- from synthetic logs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>
#include <vector>

#include "trustfly/trust/fit.hpp"

namespace trustfly::trust {
namespace {

// Synthetic log: K updates with P piecewise constant over random 3..8-update stretches in
// [0.15, 1] (so both branches occur), T_reported = model T + N(0, noise^2), clipped at 0.
std::vector<FitLogRow> syntheticLog(const TrustConfig& config, const std::array<double, 3>& truth,
                                    int updates, double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> level(0.15, 1.0);
  std::uniform_int_distribution<int> stretch(3, 8);
  std::vector<FitLogRow> log;
  double p = level(rng);
  int left = stretch(rng);
  for (int k = 1; k <= updates; ++k) {
    if (--left <= 0) {
      p = level(rng);
      left = stretch(rng);
    }
    log.push_back(FitLogRow{k, p, 0.0});
  }
  const std::vector<double> model = simulateReportedTrust(config, log, truth);
  std::normal_distribution<double> gauss(0.0, noise);
  for (size_t i = 0; i < log.size(); ++i) {
    log[i].trust_reported = std::max(0.0, model[i] + gauss(rng));
  }
  return log;
}

TEST(TrustFit, RecoversParametersExactlyWithoutNoise) {
  const TrustConfig config;
  const std::array<double, 3> truth = {0.92, 0.09, 0.42};
  const auto log = syntheticLog(config, truth, 120, 0.0, 7);
  const HumanFactorFit fit = fitHumanFactors(config, log);
  EXPECT_GT(fit.increases, 10);
  EXPECT_GT(fit.decreases, 10);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(fit.estimate[i], truth[i], 1e-6) << i;
  }
  EXPECT_LT(fit.residual_rms, 1e-8);
}

TEST(TrustFit, RecoversParametersFromNoisyReportsWithinTolerance) {
  // GIVEN 300 updates, reports with σ = 0.01 noise, true (α_P, α+, α-) = (0.8, 0.15, 0.35)
  // (not the defaults, so the default start point is not the answer).
  // THEN each estimate is within 0.03 of the truth, the 95 % intervals contain the truth, and
  // the residual RMS is close to the noise level.
  const TrustConfig config;
  const std::array<double, 3> truth = {0.8, 0.15, 0.35};
  const auto log = syntheticLog(config, truth, 300, 0.01, 11);
  const HumanFactorFit fit = fitHumanFactors(config, log);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(fit.estimate[i], truth[i], 0.03) << "parameter " << i;
    EXPECT_TRUE(std::isfinite(fit.standard_error[i])) << i;
    EXPECT_LE(fit.ci95_low[i], truth[i]) << i;
    EXPECT_GE(fit.ci95_high[i], truth[i]) << i;
  }
  EXPECT_NEAR(fit.residual_rms, 0.01, 0.003);
  EXPECT_EQ(fit.observations, 300);
  EXPECT_EQ(fit.degrees_of_freedom, 297);
}

TEST(TrustFit, OneStepModeAlsoRecoversNoiseFree) {
  const TrustConfig config;
  const std::array<double, 3> truth = {0.7, 0.2, 0.5};
  const auto log = syntheticLog(config, truth, 80, 0.0, 3);
  FitOptions options;
  options.mode = FitMode::kOneStep;
  const HumanFactorFit fit = fitHumanFactors(config, log, options);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(fit.estimate[i], truth[i], 1e-6) << i;
  }
}

TEST(TrustFit, EstimatesStayInsideBounds) {
  // GIVEN reports that rise much faster than any α+ <= 1 allows THEN the estimate is clipped
  // to the box and flagged at bound.
  const TrustConfig config;
  std::vector<FitLogRow> log;
  for (int k = 1; k <= 30; ++k) {
    log.push_back(FitLogRow{k, 1.0, 5.0});
  }
  const HumanFactorFit fit = fitHumanFactors(config, log);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_GE(fit.estimate[i], 0.0);
    EXPECT_LE(fit.estimate[i], 1.0);
  }
  EXPECT_TRUE(fit.at_bound[0] || fit.at_bound[1]);
  EXPECT_GT(fit.residual_rms, 1.0);  // the model cannot reach 5: the misfit is reported
}

TEST(TrustFit, ParameterWithoutDataIsNotIdentifiable) {
  // GIVEN only rising trust (P = 1 throughout, T(0) = 0.5 < α_P P / C) THEN no decreasing step
  // exists, the α- column of the Jacobian is zero and its standard error is NaN, while α_P and
  // α+ are still recovered.
  const TrustConfig config;
  std::vector<FitLogRow> log;
  for (int k = 1; k <= 15; ++k) {
    log.push_back(FitLogRow{k, 1.0, 0.0});
  }
  const std::vector<double> model = simulateReportedTrust(config, log, {0.92, 0.09, 0.42});
  for (size_t i = 0; i < log.size(); ++i) {
    log[i].trust_reported = model[i];
  }
  const HumanFactorFit fit = fitHumanFactors(config, log);
  EXPECT_EQ(fit.decreases, 0);
  EXPECT_TRUE(std::isnan(fit.standard_error[2]));
  EXPECT_NEAR(fit.estimate[0], 0.92, 1e-6);
  EXPECT_NEAR(fit.estimate[1], 0.09, 1e-6);
}

TEST(TrustFit, LogParserRejectsMalformedRows) {
  auto rejected_at = [](const std::string& csv) {
    std::istringstream in(csv);
    try {
      readFitLogCsv(in, "log.csv");
    } catch (const ReplayError& e) {
      return e.line();
    }
    return -1;
  };
  EXPECT_EQ(rejected_at("k,P,T\n"), 1);
  EXPECT_EQ(rejected_at("k,P,T_reported\n1,0.5,0.5\n3,0.5,0.5\n"), 3);  // not consecutive
  EXPECT_EQ(rejected_at("k,P,T_reported\n1,1.5,0.5\n"), 2);             // P > 1
  EXPECT_EQ(rejected_at("k,P,T_reported\n1,0.5,-0.5\n"), 2);            // T < 0
  EXPECT_EQ(rejected_at("k,P,T_reported\n1,0.5\n"), 2);                 // columns
  EXPECT_EQ(rejected_at("k,P,T_reported\n1.5,0.5,0.5\n"), 2);           // k not integer
  std::istringstream ok("k,P,T_reported\n0,0,0.6\n1,0.9,0.62\n2,0.8,0.63\n");
  const auto rows = readFitLogCsv(ok, "log.csv");
  ASSERT_EQ(rows.size(), 3u);
  // A k = 0 row sets T(0).
  EXPECT_EQ(fitHumanFactors(TrustConfig{}, rows).trust_initial, 0.6);
}

}  // namespace
}  // namespace trustfly::trust
