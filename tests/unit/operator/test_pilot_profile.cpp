#include "trustfly/operator/pilot_profile.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

#include "trustfly/common/config.hpp"

namespace trustfly::op {
namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string errorOf(const std::string& yaml) {
  try {
    parsePilotProfiles(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(PilotProfiles, GeneratorIsDeterministicAndWithinTheModelRanges) {
  const std::vector<PilotProfile> a = generatePilotProfiles();
  const std::vector<PilotProfile> b = generatePilotProfiles();
  ASSERT_EQ(a.size(), 15u);
  std::set<int> seeds;
  double mean_alpha_p = 0.0, mean_alpha_minus = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i] == b[i]);
    EXPECT_EQ(a[i].id, static_cast<int>(i) + 1);
    EXPECT_GE(a[i].reaction_time_s, 0.2);
    EXPECT_LE(a[i].reaction_time_s, 0.5);
    EXPECT_LE(a[i].cruise_speed_mps, 2.0);
    EXPECT_LT(a[i].cautious_speed_mps, a[i].cruise_speed_mps);
    seeds.insert(a[i].seed);
    mean_alpha_p += a[i].trust.alpha_p / 15.0;
    mean_alpha_minus += a[i].trust.alpha_minus / 15.0;
  }
  EXPECT_EQ(seeds.size(), 15u) << "every pilot has its own seed";
  // Drawn around Table 2: the sample mean of 15 draws lies near the paper's value.
  EXPECT_NEAR(mean_alpha_p, 0.92, 0.03);
  EXPECT_NEAR(mean_alpha_minus, 0.42, 0.05);
  // Pilots differ (a generator returning one profile 15 times would pass the checks above).
  EXPECT_NE(a[0].reaction_time_s, a[1].reaction_time_s);
  EXPECT_FALSE(generatePilotProfiles(15, 1)[0] == a[0]);
}

TEST(PilotProfiles, ConfigFileEqualsTheGeneratorOutput) {
  // GIVEN the committed services/operator/config/pilots.yaml
  const std::string text = readFile(TRUSTFLY_PILOTS_YAML);
  ASSERT_FALSE(text.empty()) << TRUSTFLY_PILOTS_YAML;
  // THEN it is byte-for-byte what the generator writes, and it loads back to the same values
  EXPECT_EQ(text, pilotProfilesToYaml(generatePilotProfiles()))
      << "regenerate with trustfly-pilot-profiles > services/operator/config/pilots.yaml";
  const std::vector<PilotProfile> loaded = loadPilotProfiles(TRUSTFLY_PILOTS_YAML);
  const std::vector<PilotProfile> generated = generatePilotProfiles();
  ASSERT_EQ(loaded.size(), generated.size());
  for (std::size_t i = 0; i < loaded.size(); ++i) EXPECT_TRUE(loaded[i] == generated[i]) << i;
}

TEST(PilotProfiles, LoaderErrorsNameTheKey) {
  const std::string good = pilotProfilesToYaml(generatePilotProfiles(2));
  EXPECT_EQ(errorOf(good), "");
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  EXPECT_NE(errorOf(replace("reaction_time_s:", "reaction_time_s: 9 #"))
                .find("pilots[0].reaction_time_s: value 9 is out of range"),
            std::string::npos);
  EXPECT_NE(errorOf(replace("    turn_lead_s:", "    turn_lead_ms:")).find("pilots[0].turn_lead"),
            std::string::npos);
  EXPECT_NE(errorOf(replace("      rate_decrease:", "      rate_decrease_typo:"))
                .find("pilots[0].trust.rate_decrease"),
            std::string::npos);
  EXPECT_NE(errorOf(replace("  - id: 2", "  - id: 1")).find("duplicate pilot id"),
            std::string::npos);
  EXPECT_NE(errorOf("generator_seed: 1\n").find("pilots"), std::string::npos);
  EXPECT_NE(errorOf(good + "extra_key: 1\n").find("extra_key"), std::string::npos);
}

}  // namespace
}  // namespace trustfly::op
