// The project's participants: localhost-only transports by default, profile selection from the
// environment, named-profile errors, and the zero-copy path refusing unsuitable types.
#include "trustfly/dds/endpoint.hpp"
#include "trustfly_test_msgs/msg/KeyedSamplePubSubTypes.h"

#include <gtest/gtest.h>

#include <spawn.h>
#include <sys/wait.h>

#include <cstdlib>
#include <string>
#include <vector>

extern char** environ;

namespace trustfly::dds {
namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const DdsError& e) {
    return e.what();
  }
  return "";
}

class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    value ? setenv(name, value, 1) : unsetenv(name);
  }
  ~ScopedEnv() { old_.empty() ? unsetenv(name_) : setenv(name_, old_.c_str(), 1); }

 private:
  const char* name_;
  std::string old_;
};

TEST(Participant, DefaultIsLocalhostOnlyWithSharedMemory) {
  ScopedEnv a("TRUSTFLY_DDS_NETWORK", nullptr);
  ScopedEnv b("TRUSTFLY_DDS_PARTICIPANT_PROFILE", nullptr);
  Participant p;
  EXPECT_EQ(p.profile(), "trustfly_localhost");
  // The effective QoS, not the file: a misspelt XML tag would silently fall back to defaults.
  // It listens on UDP loopback only (no SHM port listener); SHM stays for output to
  // vendor-default participants.
  EXPECT_EQ(p.transportSummary(),
            "builtin=0 user=[SHM,UDPv4(127.0.0.1)] unicast=[UDPv4(127.0.0.1)] "
            "meta_unicast=[UDPv4(127.0.0.1)]");
}

TEST(Participant, TheShmProfileStillListensOnTheTransportsDefaults) {
  // The opt-in SHM profile (docs/reliability.md, "Shared memory and restarts"): no listening
  // locators set, so both transports listen (SHM ports included).
  ParticipantOptions o = ParticipantOptions::named("shm");
  o.participant_profile = "trustfly_localhost_shm";
  Participant p(o);
  EXPECT_EQ(p.transportSummary(),
            "builtin=0 user=[SHM,UDPv4(127.0.0.1)] unicast=[] meta_unicast=[]");
}

TEST(Participant, EnvironmentSelectsTheNetworkMode) {
  ScopedEnv b("TRUSTFLY_DDS_PARTICIPANT_PROFILE", nullptr);
  {
    ScopedEnv n("TRUSTFLY_DDS_NETWORK", "multihost");
    ScopedEnv l("ROS_LOCALHOST_ONLY", nullptr);
    EXPECT_EQ(participantProfileFromEnvironment(), "trustfly_multihost");
  }
  {
    ScopedEnv n("TRUSTFLY_DDS_NETWORK", "multihost");
    ScopedEnv l("ROS_LOCALHOST_ONLY", "1");
    EXPECT_EQ(participantProfileFromEnvironment(), "trustfly_localhost");
  }
  {
    ScopedEnv n("TRUSTFLY_DDS_NETWORK", "everywhere");
    EXPECT_NE(errorOf([] { participantProfileFromEnvironment(); }).find("everywhere"),
              std::string::npos);
  }
}

TEST(Participant, UnknownProfileNamesAreErrorsNamingThem) {
  EXPECT_NE(errorOf([] {
              ParticipantOptions o;
              o.participant_profile = "no_such_participant";
              Participant p(o);
            }).find("unknown QoS profile 'no_such_participant'"),
            std::string::npos);
  Participant p;
  EXPECT_NE(errorOf([&] { p.writerQos("state_strem_writer"); })
                .find("unknown QoS profile 'state_strem_writer'"),
            std::string::npos);
  EXPECT_NE(errorOf([&] {
              Writer<trustfly_msgs::msg::VehicleStatePubSubType> w(p, topics::kVehicleState,
                                                                   "typo_writer");
            }).find("typo_writer"),
            std::string::npos);
  EXPECT_NE(errorOf([] { loadProfiles("/nonexistent/profiles.xml"); }).find("/nonexistent"),
            std::string::npos);
}

TEST(Participant, TwoLocalhostParticipantsDiscoverAndExchange) {
  Participant a(trustfly::dds::ParticipantOptions::named("a"));
  Participant b(trustfly::dds::ParticipantOptions::named("b"));
  Writer<trustfly_msgs::msg::VehicleStatePubSubType> writer(a, topics::kVehicleState);
  Reader<trustfly_msgs::msg::VehicleStatePubSubType> reader(b, topics::kVehicleState);
  ASSERT_TRUE(writer.waitForMatched(1, 10.0));
  ASSERT_TRUE(reader.waitForMatched(1, 10.0));
  trustfly_msgs::msg::VehicleState s;
  s.sequence_number(42);
  s.position().x(1.25);
  s.yaw(0.5);
  ASSERT_TRUE(writer.write(s));
  ASSERT_TRUE(reader.waitForData(0, 5.0));
  const auto got = reader.latest();
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->sequence_number(), 42u);
  EXPECT_DOUBLE_EQ(got->position().x(), 1.25);
  EXPECT_DOUBLE_EQ(got->yaw(), 0.5);
}

// A ROS 2 tool or any Fast DDS program left at vendor defaults (built-in transports) on the same
// host must see trustfly's topics and reach its readers, both ways. DISABLED_: the peer multicasts
// out of every interface, so this runs only inside the namespace of
// tests/integration/loopback/loopback_only_test.sh (--gtest_also_run_disabled_tests).
// Both sides match before any echo counts: this test sends once its writer and reader have
// matched, the peer echoes once its own writer and reader have (the echo topic is volatile), so
// every one of the peer's 5 echoes must arrive.
TEST(Participant, DISABLED_ExchangesWithAVendorDefaultParticipantOnTheHost) {
  const TopicSpec<trustfly_msgs::msg::VehicleStatePubSubType> echo{
      "/trustfly_test/echo", "ros2_default", false, "as received", "vendor_default_peer"};
  Participant participant(trustfly::dds::ParticipantOptions::named("vendor_interop"));
  Writer<trustfly_msgs::msg::VehicleStatePubSubType> writer(participant, topics::kVehicleState);
  Reader<trustfly_msgs::msg::VehicleStatePubSubType> reader(participant, echo);
  std::vector<std::string> args = {TRUSTFLY_VENDOR_DEFAULT_PEER, "--count", "5", "--timeout-s",
                                   "40", "--domain", std::to_string(participant.domainId())};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ), 0);
  const bool matched = writer.waitForMatched(1, 30.0) && reader.waitForMatched(1, 30.0);
  std::uint64_t last_echo = 0;
  for (std::uint64_t n = 1; matched && n <= 200 && reader.received() < 5; ++n) {
    trustfly_msgs::msg::VehicleState s;
    s.sequence_number(1000 + n);
    s.position().x(0.5 * static_cast<double>(n));
    const std::uint64_t before = reader.received();
    writer.write(s);
    if (reader.waitForData(before, 0.1)) {
      if (const auto got = reader.latest()) {
        last_echo = got->sequence_number();
        EXPECT_DOUBLE_EQ(got->position().x(), 0.5 * static_cast<double>(last_echo - 1000));
      }
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(matched) << "the vendor-default participant and trustfly's did not match both ways";
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "vendor_default_peer exit status " << status << " (3: fewer echoes than asked, 4: its "
      << "endpoints never matched)";
  EXPECT_GE(reader.received(), 5u) << "echoes received of the 5 the peer sent";
  EXPECT_GT(last_echo, 1000u);
}

TEST(ZeroCopy, RefusesNonPlainType) {
  Participant p;
  const TopicSpec<trustfly_msgs::msg::TrajectoryPubSubType> spec{
      "/trustfly/test/trajectory_zero_copy", "bulk_zero_copy", true, "", ""};
  const std::string err = errorOf([&] { Writer<trustfly_msgs::msg::TrajectoryPubSubType> w(p, spec); });
  EXPECT_NE(err.find("plain"), std::string::npos) << err;
  EXPECT_NE(err.find("Trajectory_"), std::string::npos) << err;
  const std::string err_reader =
      errorOf([&] { Reader<trustfly_msgs::msg::TrajectoryPubSubType> r(p, spec); });
  EXPECT_NE(err_reader.find("plain"), std::string::npos) << err_reader;
}

TEST(ZeroCopy, RefusesKeyedType) {
  Participant p;
  const TopicSpec<trustfly_test_msgs::msg::KeyedSamplePubSubType> spec{
      "/trustfly/test/keyed", "bulk_zero_copy", true, "", ""};
  const std::string err =
      errorOf([&] { Writer<trustfly_test_msgs::msg::KeyedSamplePubSubType> w(p, spec); });
  EXPECT_NE(err.find("key"), std::string::npos) << err;
}

}  // namespace
}  // namespace trustfly::dds
