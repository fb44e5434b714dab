#include "trustfly/common/config.hpp"

#include <gtest/gtest.h>

#include <functional>

namespace trustfly {
namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigReader, ReadsValuesAndKeepsDefaults) {
  ConfigReader r(YAML::Load("a_m: 2.5\nn: 3\nflag: true\nsection: {x_s: 0.1}"), "root");
  double a = 0.0, missing = 7.0, x = 0.0;
  int n = 0;
  bool flag = false;
  r.read("a_m", &a, 0.0, 10.0);
  r.read("missing_m", &missing);
  r.read("n", &n, 1, 5);
  r.read("flag", &flag);
  ConfigReader s = r.child("section");
  s.read("x_s", &x);
  s.finish();
  r.finish();
  EXPECT_DOUBLE_EQ(a, 2.5);
  EXPECT_DOUBLE_EQ(missing, 7.0);
  EXPECT_EQ(n, 3);
  EXPECT_TRUE(flag);
  EXPECT_DOUBLE_EQ(x, 0.1);
}

TEST(ConfigReader, ErrorsNameTheKey) {
  EXPECT_NE(errorOf([] {
              ConfigReader r(YAML::Load("gain: -1"), "ctrl");
              double g = 0;
              r.read("gain", &g, 0.0);
            }).find("ctrl.gain: value -1 is out of range"),
            std::string::npos);
  EXPECT_NE(errorOf([] {
              ConfigReader r(YAML::Load("gain: abc"), "ctrl");
              double g = 0;
              r.read("gain", &g);
            }).find("ctrl.gain: 'abc' is not a number"),
            std::string::npos);
  EXPECT_NE(errorOf([] {
              ConfigReader r(YAML::Load("gain: 1\ntypo_key: 2"), "ctrl");
              double g = 0;
              r.read("gain", &g);
              r.finish();
            }).find("ctrl.typo_key"),
            std::string::npos);
  EXPECT_NE(errorOf([] {
              ConfigReader r(YAML::Load("{}"), "ctrl");
              double g = 0;
              r.require("gain", &g);
            }).find("ctrl.gain: required key is missing"),
            std::string::npos);
  EXPECT_NE(errorOf([] {
              ConfigReader r(YAML::Load("mode: fast"), "");
              std::string m = "slow";
              r.readChoice("mode", &m, {"slow", "lockstep"});
            }).find("mode: 'fast' is not one of {slow, lockstep}"),
            std::string::npos);
  EXPECT_NE(errorOf([] { loadYamlFile("/nonexistent/trustfly.yaml"); }).find("cannot open"),
            std::string::npos);
}

TEST(ConfigReader, AComplexKeyIsAConfigErrorNotABadConversion) {
  // GIVEN a section whose key is a list (found by tests/fuzz/fuzz_config)
  ConfigReader r(YAML::Load("planner: {[1, 2]: 3}"), "");
  ConfigReader planner = r.child("planner");
  // THEN finish() names the section with a ConfigError (YAML::BadConversion escaped before)
  EXPECT_NE(errorOf([&] { planner.finish(); }).find("planner: a key is a list or a map"),
            std::string::npos);
}

}  // namespace
}  // namespace trustfly
