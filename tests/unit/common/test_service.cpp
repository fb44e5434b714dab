// The service runner every executable shares: flag errors, strict numbers, the status file.
#include "trustfly/common/service.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using trustfly::service::Flags;

std::optional<int> parse(Flags& flags, std::vector<const char*> args) {
  args.insert(args.begin(), "prog");
  return flags.parse(static_cast<int>(args.size()), args.data());
}

std::string readFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct Parsed {
  double gain = 0.0;
  bool lockstep = false;
};

Flags makeFlags(Parsed* p) {
  Flags flags("prog", "[--gain G] [--lockstep]");
  flags.value("--gain", "G", "a gain in [0, 10]",
              [p](const std::string& v) { p->gain = trustfly::service::parseNumber(v, 0, 10); });
  flags.flag("--lockstep", "lockstep", [p] { p->lockstep = true; });
  return flags;
}

TEST(ServiceFlags, ParsesValuesFlagsAndBuiltins) {
  Parsed p;
  Flags flags = makeFlags(&p);
  const auto rc = parse(flags, {"--gain", "2.5", "--lockstep", "--status-file", "/tmp/x.json",
                                "--status-period-s", "0.2"});
  EXPECT_FALSE(rc.has_value());
  EXPECT_DOUBLE_EQ(p.gain, 2.5);
  EXPECT_TRUE(p.lockstep);
  EXPECT_EQ(flags.statusFile(), "/tmp/x.json");
  EXPECT_DOUBLE_EQ(flags.statusPeriodS(), 0.2);
}

TEST(ServiceFlags, ErrorsExitTwoAndNameTheFlag) {
  struct Case {
    std::vector<const char*> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--bogus"}, "unknown argument '--bogus'"},
      {{"--gain"}, "--gain needs a value"},
      {{"--gain", "3x"}, "bad value for --gain: '3x' is not a number"},
      {{"--gain", "11"}, "bad value for --gain: 11 is outside [0, 10]"},
      {{"--gain", "nan"}, "bad value for --gain: 'nan' is not a number"},
      {{"--status-period-s", "0"}, "bad value for --status-period-s"},
      {{"--status-file", ""}, "bad value for --status-file: empty path"},
  };
  for (const Case& c : cases) {
    Parsed p;
    Flags flags = makeFlags(&p);
    testing::internal::CaptureStderr();
    const auto rc = parse(flags, c.args);
    const std::string err = testing::internal::GetCapturedStderr();
    ASSERT_TRUE(rc.has_value()) << c.message;
    EXPECT_EQ(*rc, 2) << c.message;
    EXPECT_NE(err.find(c.message), std::string::npos) << "stderr: " << err;
  }
}

TEST(ServiceFlags, HelpExitsZero) {
  Parsed p;
  Flags flags = makeFlags(&p);
  testing::internal::CaptureStdout();
  const auto rc = parse(flags, {"--help"});
  const std::string out = testing::internal::GetCapturedStdout();
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 0);
  EXPECT_NE(out.find("--gain G"), std::string::npos);
  EXPECT_NE(out.find("--status-file PATH"), std::string::npos);
}

TEST(ServiceNumbers, StrictIntegers) {
  using trustfly::service::parseInteger;
  EXPECT_EQ(parseInteger("42", 0, 100), 42);
  EXPECT_EQ(parseInteger("-3", -5, 5), -3);
  EXPECT_THROW(parseInteger("4.2", 0, 100), std::invalid_argument);
  EXPECT_THROW(parseInteger("", 0, 100), std::invalid_argument);
  EXPECT_THROW(parseInteger("101", 0, 100), std::invalid_argument);
  EXPECT_THROW(parseInteger("99999999999999999999999", 0, 100), std::invalid_argument);
}

TEST(ServiceStatus, JsonHoldsEveryFieldAndEscapes) {
  trustfly::service::Health h;
  h.counters = {{"cycles", 7}, {"rejected", 2}};
  h.matched = {{"rt/trustfly/vehicle_state", 1}};
  h.sim_time_s = 1.5;
  h.detail = "say \"hi\"\n";
  const std::string j = trustfly::service::statusJson("trustfly-x", "ready", 2.0, h);
  EXPECT_NE(j.find("\"service\": \"trustfly-x\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"state\": \"ready\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"pid\": " + std::to_string(::getpid())), std::string::npos) << j;
  EXPECT_NE(j.find("\"sim_time_s\": 1.500000"), std::string::npos) << j;
  EXPECT_NE(j.find("\"counters\": {\"cycles\": 7, \"rejected\": 2}"), std::string::npos) << j;
  EXPECT_NE(j.find("\"matched\": {\"rt/trustfly/vehicle_state\": 1}"), std::string::npos) << j;
  EXPECT_NE(j.find("\"detail\": \"say \\\"hi\\\"\\n\""), std::string::npos) << j;
  h.sim_time_s = -1.0;
  EXPECT_NE(trustfly::service::statusJson("x", "starting", 0, h).find("\"sim_time_s\": null"),
            std::string::npos);
}

TEST(ServiceStatus, CountersFromSummaryLine) {
  const auto c = trustfly::service::countersFromSummary(
      "trustfly-trust: samples=12 valid=10 (malformed=2 oversize=0) update_ms_mean=8.25 "
      "pilot=synthetic:1 malformed=5 empty= =3");
  const std::vector<std::pair<std::string, std::uint64_t>> expected = {
      {"samples", 12}, {"valid", 10}, {"malformed", 2}, {"oversize", 0}};
  EXPECT_EQ(c, expected);
}

std::string tempPath(const char* name) {
  return testing::TempDir() + "/trustfly_service_" + std::to_string(::getpid()) + "_" + name;
}

TEST(ServiceRunner, RunHookCodeAndFinalStatus) {
  Parsed p;
  Flags flags = makeFlags(&p);
  const std::string path = tempPath("ok.json");
  const std::string path_arg = path;
  ASSERT_FALSE(parse(flags, {"--status-file", path_arg.c_str(), "--status-period-s", "0.01"}));
  trustfly::service::NodeHooks hooks;
  int ran = 0;
  hooks.run = [&](const std::atomic<bool>&) {
    ++ran;
    return 0;
  };
  hooks.health = [] {
    trustfly::service::Health h;
    h.counters = {{"cycles", 3}};
    return h;
  };
  testing::internal::CaptureStdout();
  const int rc = trustfly::service::runNode(flags, hooks);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(ran, 1);
  EXPECT_NE(out.find("prog: ready"), std::string::npos);
  const std::string status = readFile(path);
  EXPECT_NE(status.find("\"state\": \"stopped\""), std::string::npos) << status;
  EXPECT_NE(status.find("\"cycles\": 3"), std::string::npos) << status;
  std::remove(path.c_str());
}

TEST(ServiceRunner, FailureAndExceptionsGiveCodeOneWithDetail) {
  Parsed p;
  Flags flags = makeFlags(&p);
  const std::string path = tempPath("fail.json");
  ASSERT_FALSE(parse(flags, {"--status-file", path.c_str()}));
  trustfly::service::NodeHooks failing;
  bool stopped = false;
  failing.start = [] {};
  failing.failed = [] { return true; };
  failing.failure = [] { return std::string("lost the ESDF writer"); };
  failing.stop = [&] { stopped = true; };
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(trustfly::service::runNode(flags, failing), 1);
  testing::internal::GetCapturedStdout();
  EXPECT_NE(testing::internal::GetCapturedStderr().find("prog: lost the ESDF writer"),
            std::string::npos);
  EXPECT_TRUE(stopped);
  const std::string status = readFile(path);
  EXPECT_NE(status.find("\"state\": \"failed\""), std::string::npos) << status;
  EXPECT_NE(status.find("lost the ESDF writer"), std::string::npos) << status;

  trustfly::service::NodeHooks throwing;
  throwing.run = [](const std::atomic<bool>&) -> int { throw std::runtime_error("boom"); };
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EXPECT_EQ(trustfly::service::runNode(flags, throwing), 1);
  testing::internal::GetCapturedStdout();
  EXPECT_NE(testing::internal::GetCapturedStderr().find("prog: boom"), std::string::npos);
  std::remove(path.c_str());
}

TEST(ServiceStatus, AtomicWriteReplacesAndFailsCleanly) {
  const std::string path = tempPath("atomic.txt");
  ASSERT_TRUE(trustfly::service::writeFileAtomically(path, "one"));
  ASSERT_TRUE(trustfly::service::writeFileAtomically(path, "two"));
  EXPECT_EQ(readFile(path), "two");
  EXPECT_FALSE(trustfly::service::writeFileAtomically("/nonexistent-dir/x.json", "three"));
  std::remove(path.c_str());
}

}  // namespace
