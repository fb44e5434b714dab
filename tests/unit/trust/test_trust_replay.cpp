// Replay CSV parsing/validation, the replayed series, the CLI entry, and the config loader.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "trustfly/trust/replay.hpp"

namespace trustfly::trust {
namespace {

std::string csvOfConstant(int n, double s, double f) {
  std::ostringstream os;
  os << "t,S,F\n";
  for (int i = 0; i < n; ++i) {
    os << 0.05 * i << "," << s << "," << f << "\n";
  }
  return os.str();
}

// Expects readReplayCsv to throw naming `line` and containing `fragment`.
void expectRejected(const std::string& csv, int line, const std::string& fragment) {
  std::istringstream in(csv);
  try {
    readReplayCsv(in, "in.csv");
    ADD_FAILURE() << "accepted:\n" << csv;
  } catch (const ReplayError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find("in.csv:" + std::to_string(line) + ":"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(TrustReplay, RejectsMalformedRowsWithLineNumber) {
  expectRejected("t,S,F\n0,1,1\n0.05,abc,1\n", 3, "'abc' is not a number");
  expectRejected("t,S,F\n0,1,1\n0.05,1\n", 3, "expected 3 columns");
  expectRejected("t,S,F\n0,1,1,4\n", 2, "expected 3 columns");
  expectRejected("t,S,F\n0,1,1\n0.05,1,nan\n", 3, "not finite");
  expectRejected("t,S,F\n0,1,1\n0.05,inf,1\n", 3, "not finite");
  expectRejected("t,S,F\n0,1.5,1\n", 2, "outside [0, 1]");
  expectRejected("t,S,F\n0,1,-0.1\n", 2, "column F");
  expectRejected("t,S,F\n0,1,1\n0.05,1,1\n0.05,1,1\n", 4, "strictly increase");
  expectRejected("t,S,F\n0.1,1,1\n0.05,1,1\n", 3, "strictly increase");
  expectRejected("time,S,F\n0,1,1\n", 1, "header");
  expectRejected("# only a comment\n\n0,1,1\n", 3, "header");
  expectRejected("t,S,F\n0,1,1\n0.05,1,1x\n", 3, "'1x' is not a number");
  expectRejected("t,S,F\n0,1,1\n0.05,,1\n", 3, "column S");
}

TEST(TrustReplay, AcceptsCommentsBlankLinesSpacesAndCrlf) {
  std::istringstream in("# recorded\nt, S, F\r\n\n0, 1, 0.5\r\n# gap\n0.05 ,0.25, 1\n");
  const auto samples = readReplayCsv(in, "in.csv");
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[1].t_s, 0.05);
  EXPECT_EQ(samples[1].safety, 0.25);
  EXPECT_EQ(samples[0].visibility, 0.5);
}

TEST(TrustReplay, KnownSequenceGivesKnownSeries) {
  // GIVEN 40 samples with S = F = 1 WHEN replayed with the defaults THEN updates happen at the
  // 20th and 40th sample with T1 = 0.91*0.5 + 0.09*0.92/0.85 = 0.5524117647, C1 = 0.853 and
  // T2 = 0.5997638735, C2 = 0.85594 (see test_trust_model.cpp for the arithmetic); in between
  // T holds its value and before the first update T = T(0) = 0.5, C = 0.85.
  std::istringstream in(csvOfConstant(40, 1.0, 1.0));
  const auto rows = replayTrust(TrustConfig{}, readReplayCsv(in, "in.csv"));
  ASSERT_EQ(rows.size(), 40u);
  for (int i = 0; i < 40; ++i) {
    const TrustUpdate& u = rows[static_cast<size_t>(i)].update;
    EXPECT_EQ(u.updated, i == 19 || i == 39) << i;
    if (i < 19) {
      EXPECT_EQ(u.trust, 0.5);
      EXPECT_EQ(u.capability, 0.85);
      EXPECT_TRUE(std::isnan(u.performance));
    } else if (i < 39) {
      EXPECT_NEAR(u.trust, 0.552411764706, 1e-11);
      EXPECT_NEAR(u.capability, 0.853, 1e-12);
      EXPECT_NEAR(u.performance, 1.0, 1e-12);
      EXPECT_EQ(u.alpha_star, 0.09);
    } else {
      EXPECT_NEAR(u.trust, 0.599763873526, 1e-11);
      EXPECT_NEAR(u.capability, 0.85594, 1e-12);
    }
  }
  // AND the CSV writer prints the documented columns with update flags.
  std::ostringstream out;
  writeReplayCsv(out, rows);
  std::istringstream lines(out.str());
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "t,S,F,P_S,P_F,P,C,T,alpha_star,update");
  std::vector<std::string> all;
  while (std::getline(lines, line)) {
    all.push_back(line);
  }
  ASSERT_EQ(all.size(), 40u);
  EXPECT_EQ(all[0], "0.000000,1,1,nan,nan,nan,0.85,0.5,0,0");
  EXPECT_EQ(all[19], "0.950000,1,1,1,1,1,0.853,0.552411764706,0.09,1");
  EXPECT_EQ(all[20].back(), '0');
}

class TrustCli : public ::testing::Test {
 protected:
  std::string path(const std::string& name) { return ::testing::TempDir() + "trust_cli_" + name; }
  static void write(const std::string& file, const std::string& text) {
    std::ofstream(file) << text;
  }
  static std::string read(const std::string& file) {
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  static std::optional<int> run(std::vector<std::string> args) {
    args.insert(args.begin(), "trustfly-trust");
    std::vector<char*> argv;
    for (auto& a : args) {
      argv.push_back(a.data());
    }
    return runTrustCli(static_cast<int>(argv.size()), argv.data());
  }
};

TEST_F(TrustCli, WithoutReplayReturnsNullopt) {
  EXPECT_FALSE(run({}).has_value());
  EXPECT_FALSE(run({"--config", "x.yaml"}).has_value());
}

TEST_F(TrustCli, ReplaysFileAndAppliesOverrides) {
  const std::string in = path("in.csv"), out = path("out.csv"), cfg = path("trust.yaml");
  write(in, csvOfConstant(20, 1.0, 1.0));
  ASSERT_EQ(run({"--replay", in, "--out", out}), 0);
  EXPECT_NE(read(out).find(",0.552411764706,0.09,1\n"), std::string::npos) << read(out);
  // --set human.rate_increase=0.5: T1 = 0.5*0.5 + 0.5*0.92/0.85 = 0.25 + 0.5411764706 =
  // 0.7911764706
  ASSERT_EQ(run({"--replay", in, "--out", out, "--set", "human.rate_increase=0.5"}), 0);
  EXPECT_NE(read(out).find(",0.791176470588,0.5,1\n"), std::string::npos) << read(out);
  // A config file, then a --set on top of it.
  write(cfg, "trust:\n  human:\n    rate_increase: 0.5\n  sampling:\n    window_samples: 10\n");
  ASSERT_EQ(run({"--replay", in, "--out", out, "--config", cfg}), 0);
  EXPECT_NE(read(out).find("0.450000,1,1,1,1,1,0.853,0.791176470588,0.5,1\n"), std::string::npos)
      << read(out);
  ASSERT_EQ(
      run({"--replay", in, "--out", out, "--config", cfg, "--set", "sampling.window_samples=20"}),
      0);
  EXPECT_EQ(read(out).find("0.450000,1,1,1,1,1,0.853"), std::string::npos);
}

TEST_F(TrustCli, ErrorsAreExitCodesNotExceptions) {
  const std::string in = path("bad.csv"), out = path("out2.csv");
  write(in, "t,S,F\n0,1,1\n0.05,2,1\n");
  EXPECT_EQ(run({"--replay", in, "--out", out}), 1);
  write(in, csvOfConstant(3, 1, 1));
  EXPECT_EQ(run({"--replay", in}), 2);                                         // no --out
  EXPECT_EQ(run({"--replay", in, "--out", out, "--bogus"}), 2);                // unknown flag
  EXPECT_EQ(run({"--replay", in, "--out", out, "--set", "human.nope=1"}), 1);  // unknown key
  EXPECT_EQ(run({"--replay", in, "--out", out, "--set", "human.rate_decrease=2"}), 1);  // range
  EXPECT_EQ(run({"--replay", path("missing.csv"), "--out", out}), 1);
}

// ---- Config loader -----------------------------------------------------------------------

TEST(TrustConfigLoad, ShippedYamlEqualsHeaderDefaults) {
  const TrustConfig file = loadTrustConfigFile(TRUSTFLY_TRUST_CONFIG_YAML);
  const TrustConfig defaults;
  EXPECT_EQ(file.sample_period_s, defaults.sample_period_s);
  EXPECT_EQ(file.window_samples, defaults.window_samples);
  EXPECT_EQ(file.ewma_decay, defaults.ewma_decay);
  EXPECT_EQ(file.weight_safety, defaults.weight_safety);
  EXPECT_EQ(file.weight_visibility, defaults.weight_visibility);
  EXPECT_EQ(file.safety_gamma_s2pm, defaults.safety_gamma_s2pm);
  EXPECT_EQ(file.safety_min_distance_m, defaults.safety_min_distance_m);
  EXPECT_EQ(file.approach_mode, defaults.approach_mode);
  EXPECT_EQ(file.safety_zero_in_collision, defaults.safety_zero_in_collision);
  EXPECT_EQ(file.visibility_spheres, defaults.visibility_spheres);
  EXPECT_EQ(file.visibility_rho, defaults.visibility_rho);
  EXPECT_EQ(file.visibility_range_m, defaults.visibility_range_m);
  EXPECT_EQ(file.capability_initial, defaults.capability_initial);
  EXPECT_EQ(file.capability_rate, defaults.capability_rate);
  EXPECT_EQ(file.trust_initial, defaults.trust_initial);
  EXPECT_EQ(file.performance_factor, defaults.performance_factor);
  EXPECT_EQ(file.rate_increase, defaults.rate_increase);
  EXPECT_EQ(file.rate_decrease, defaults.rate_decrease);
  EXPECT_EQ(file.dead_band, defaults.dead_band);
  // Table 2 and sec. 6.1 values.
  EXPECT_EQ(defaults.trust_initial, 0.5);
  EXPECT_EQ(defaults.performance_factor, 0.92);
  EXPECT_EQ(defaults.rate_increase, 0.09);
  EXPECT_EQ(defaults.rate_decrease, 0.42);
  EXPECT_EQ(defaults.capability_initial, 0.85);
  EXPECT_EQ(defaults.visibility_spheres, 20);
  EXPECT_EQ(defaults.visibility_rho, 0.8);
  EXPECT_EQ(defaults.safety_gamma_s2pm, 2.0);
}

void expectConfigError(const std::vector<std::string>& overrides, const std::string& key) {
  try {
    trustConfigWithOverrides(overrides);
    ADD_FAILURE() << "accepted " << overrides[0];
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

TEST(TrustConfigLoad, BadKeysAreErrorsNamingTheKey) {
  expectConfigError({"safety.gama=1"}, "trust.safety.gama");
  expectConfigError({"bogus.x=1"}, "trust.bogus");
  expectConfigError({"sampling.ewma_decay=0"}, "trust.sampling.ewma_decay");
  expectConfigError({"sampling.window_samples=65"}, "trust.sampling.window_samples");
  expectConfigError({"visibility.spheres=abc"}, "trust.visibility.spheres");
  expectConfigError({"safety.approach_mode=sometimes"}, "trust.safety.approach_mode");
  expectConfigError({"performance.weight_safety=0.7"}, "weight");  // ω_S + ω_F != 1
  expectConfigError({"novalue"}, "key=value");
  // And a good override changes exactly that field.
  const TrustConfig c = trustConfigWithOverrides({"performance.weight_safety=0.7",
                                                  "performance.weight_visibility=0.3",
                                                  "safety.approach_mode=literal"});
  EXPECT_EQ(c.weight_safety, 0.7);
  EXPECT_EQ(c.approach_mode, ApproachMode::kLiteral);
}

}  // namespace
}  // namespace trustfly::trust
