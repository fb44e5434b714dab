// DDS Security through the real participant factory (trustfly::dds::Participant), with the
// material of orchestration/security/make_security.sh:
//   (a) the operator identity's OperatorInput reaches a reader with the planner identity;
//   (b) an unauthenticated publisher, (c) the intruder (other CA), (d) the observer (right CA,
//       no publish permission) and (e) the trust service's identity (authenticated, granted other
//       topics, not this one) get no sample through; an unauthenticated reader cannot listen in;
//   and the control: the same exchange works with security off on both sides, so (b)-(d) can fail.
// Also: the bulk zero-copy topics keep data sharing under the default governance (and lose it
// under --strict), security leaves the loopback transports alone, bad set-ups name the file.
// The reader lives in this process; publishers are separate processes configured only through
// the environment (TRUSTFLY_DDS_SECURITY_DIR / TRUSTFLY_DDS_IDENTITY), as the services are.
#include "../dds/shm_address.hpp"
#include "security_material.hpp"
#include "trustfly/dds/endpoint.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace trustfly::dds {
namespace {

namespace fs = std::filesystem;
using security_test::childEnvironment;
using security_test::EnvOverrides;

constexpr const char* kDomain = "61";  // this suite's DDS domain (helper "security": 60-64)

int runScript(const std::vector<std::string>& args) {
  std::string cmd;
  for (const auto& a : args) cmd += "'" + a + "' ";
  return std::system((cmd + ">/dev/null").c_str());
}

// `output`: a file for the child's stdout and stderr (Fast DDS logs to stdout); empty: inherited.
pid_t spawn(const std::vector<std::string>& args, const EnvOverrides& overrides,
            const std::string& output = "") {
  std::vector<std::string> env_strings = childEnvironment(overrides);
  std::vector<char*> envp, argv;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<std::string> args_copy = args;
  for (auto& a : args_copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!output.empty()) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, output.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  }
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data()), 0);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

int waitExit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

class Security : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    setenv("ROS_DOMAIN_ID", kDomain, 1);
    unsetenv("TRUSTFLY_DDS_SECURITY_DIR");  // this process chooses per participant (options)
    unsetenv("TRUSTFLY_DDS_IDENTITY");
    char tmpl[] = "/tmp/trustfly_security_test_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    root_ = tmpl;
    ASSERT_EQ(runScript({TRUSTFLY_MAKE_SECURITY, root_ + "/default"}), 0);
    ASSERT_EQ(runScript({TRUSTFLY_MAKE_SECURITY, root_ + "/strict", "--strict"}), 0);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  static std::string dir(bool strict = false) { return root_ + (strict ? "/strict" : "/default"); }

  static ParticipantOptions readerOptions(const std::string& security_dir,
                                          const std::string& identity) {
    ParticipantOptions o = ParticipantOptions::named("security_test_reader");
    o.security_dir = security_dir;
    o.security_identity = identity;
    return o;
  }
  // Environment of a peer process: secured as `identity` in `security_dir`, or not at all.
  static EnvOverrides peerEnv(const std::string& security_dir, const std::string& identity) {
    if (security_dir.empty()) {
      return {{"TRUSTFLY_DDS_SECURITY_DIR", std::nullopt}, {"TRUSTFLY_DDS_IDENTITY", std::nullopt}};
    }
    return {{"TRUSTFLY_DDS_SECURITY_DIR", security_dir}, {"TRUSTFLY_DDS_IDENTITY", identity}};
  }

  struct Exchange {
    uint64_t received = 0;
    int peer_exit = -1;
    int32_t writers_matched_ever = 0;  // the reader's SubscriptionMatchedStatus.total_count
    std::string peer_output;           // stdout + stderr of the publisher, when captured
  };
  // A reader on rt/trustfly/operator_input here; a publisher process that waits up to 8 s for a
  // match, then publishes for 3 s (the same chance for the refused cases as for the allowed).
  // `capture`: keep the publisher's output in Exchange::peer_output instead of passing it on.
  static Exchange operatorInputExchange(const ParticipantOptions& reader_options,
                                        const EnvOverrides& peer_env, bool capture = false) {
    Participant participant(reader_options);
    Reader<trustfly_msgs::msg::OperatorInputPubSubType> reader(participant,
                                                               topics::kOperatorInput);
    const std::string output = capture ? root_ + "/peer_output.txt" : "";
    const pid_t pid = spawn({TRUSTFLY_SECURITY_PEER, "--wait-match", "8", "--seconds", "3", "--period-ms", "20"}, peer_env, output);
    Exchange e;
    e.peer_exit = waitExit(pid);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    e.received = reader.received();
    eprosima::fastdds::dds::SubscriptionMatchedStatus matched;
    if (reader.raw()->get_subscription_matched_status(matched) == ReturnCode_t::RETCODE_OK) {
      e.writers_matched_ever = matched.total_count;
    }
    if (capture) {
      std::ifstream in(output);
      std::stringstream text;
      text << in.rdbuf();
      e.peer_output = text.str();
    }
    return e;
  }

  static std::string root_;
};
std::string Security::root_;

TEST_F(Security, ControlWithoutSecurityTheExchangeWorks) {
  const Exchange e = operatorInputExchange(readerOptions("", ""), peerEnv("", ""));
  EXPECT_EQ(e.peer_exit, 0);
  EXPECT_GE(e.received, 20u) << "without security on both sides the command must get through";
}

TEST_F(Security, AuthorisedOperatorReachesThePlanner) {
  const Exchange e = operatorInputExchange(readerOptions(dir(), "planner"),
                                           peerEnv(dir(), "operator"));
  EXPECT_EQ(e.peer_exit, 0);
  EXPECT_GE(e.received, 20u) << "authentication + handshake should take well under a second";
}

TEST_F(Security, UnauthenticatedPublisherGetsNothingThrough) {
  const Exchange e = operatorInputExchange(readerOptions(dir(), "planner"), peerEnv("", ""));
  EXPECT_EQ(e.peer_exit, 0) << "the unsecured peer publishes; nobody must listen";
  EXPECT_EQ(e.received, 0u);
}

TEST_F(Security, IntruderSignedByAnotherCaGetsNothingThrough) {
  const Exchange e = operatorInputExchange(readerOptions(dir(), "planner"),
                                           peerEnv(dir(), "intruder"));
  EXPECT_EQ(e.peer_exit, 0) << "the intruder's own documents allow it to publish locally";
  EXPECT_EQ(e.received, 0u);
}

TEST_F(Security, ObserverWithoutPublishPermissionCannotCommand) {
  const Exchange e = operatorInputExchange(readerOptions(dir(), "planner"),
                                           peerEnv(dir(), "observer"));
  EXPECT_EQ(e.peer_exit, 3) << "local access control must refuse the observer's writer";
  EXPECT_EQ(e.received, 0u);
}

// (e) An authenticated service writing a topic it holds no grant for: the trust identity (it
// publishes rt/trustfly/trust_state) on the planner's input topic. Fast DDS 2.9 refuses the
// writer locally: create_datawriter fails (check_create_datawriter: "topic not found in allow
// rule"), so no writer is announced, the planner's reader never matches one and gets nothing.
TEST_F(Security, TrustIdentityCannotPublishTheOperatorInput) {
  const Exchange e = operatorInputExchange(readerOptions(dir(), "planner"),
                                           peerEnv(dir(), "trust"), /*capture=*/true);
  EXPECT_EQ(e.peer_exit, 3) << "local access control must refuse the writer:\n" << e.peer_output;
  EXPECT_NE(e.peer_output.find("identity 'trust'"), std::string::npos) << e.peer_output;
  EXPECT_NE(e.peer_output.find("rt/trustfly/operator_input topic not found in allow rule"),
            std::string::npos)
      << e.peer_output;
  EXPECT_NE(e.peer_output.find("writer refused: cannot create writer on "
                               "'rt/trustfly/operator_input'"),
            std::string::npos)
      << e.peer_output;
  EXPECT_EQ(e.writers_matched_ever, 0) << "no writer may be announced to the planner";
  EXPECT_EQ(e.received, 0u);
}

TEST_F(Security, UnauthenticatedReaderCannotListenIn) {
  const Exchange e = operatorInputExchange(readerOptions("", ""), peerEnv(dir(), "operator"));
  EXPECT_EQ(e.peer_exit, 0);
  EXPECT_EQ(e.received, 0u);
}

TEST_F(Security, StrictGovernanceAlsoCarriesTheCommand) {
  const Exchange e = operatorInputExchange(readerOptions(dir(true), "planner"),
                                           peerEnv(dir(true), "operator"));
  EXPECT_EQ(e.peer_exit, 0);
  EXPECT_GE(e.received, 20u);
}

// ---- the bulk topics and data sharing -------------------------------------------------------
struct Bulk {
  int samples = 0;
  int in_shared_segment = 0;
  int peer_exit = -1;
};

Bulk bulkExchange(const std::string& security_dir) {
  ParticipantOptions o = ParticipantOptions::named("security_test_esdf_reader");
  o.security_dir = security_dir;
  o.security_identity = "planner";
  Participant participant(o);
  Reader<trustfly_msgs::msg::LocalEsdfPubSubType> reader(participant, topics::kLocalEsdf);
  const pid_t pid = spawn({TRUSTFLY_ZERO_COPY_PEER, "--count", "20", "--period-ms", "30"},
                          {{"TRUSTFLY_DDS_SECURITY_DIR", security_dir},
                           {"TRUSTFLY_DDS_IDENTITY", std::string("perception")}});
  Bulk b;
  uint64_t seen = 0;
  while (b.samples < 20 && reader.waitForData(seen, 10.0)) {
    seen = reader.received();
    reader.takeLoaned([&](const trustfly_msgs::msg::LocalEsdf& m) {
      ++b.samples;
      b.in_shared_segment += addressInSharedMapping(&m, "/dev/shm/fast_datasharing") ? 1 : 0;
    });
  }
  b.peer_exit = waitExit(pid);
  return b;
}

TEST_F(Security, BulkEsdfKeepsZeroCopyUnderTheDefaultGovernance) {
  const Bulk b = bulkExchange(dir());
  EXPECT_EQ(b.peer_exit, 0);
  EXPECT_GE(b.samples, 15);
  EXPECT_EQ(b.in_shared_segment, b.samples) << "authenticated bulk topics must stay zero-copy";
}

TEST_F(Security, StrictGovernanceTurnsZeroCopyOff) {
  const Bulk b = bulkExchange(dir(true));
  EXPECT_EQ(b.peer_exit, 0);
  EXPECT_GE(b.samples, 10) << "encrypted ESDF still arrives, copied";
  EXPECT_EQ(b.in_shared_segment, 0) << "Fast DDS 2.9 disables data sharing for protected endpoints";
}

// ---- set-up errors and transports ------------------------------------------------------------
TEST_F(Security, SecurityAddsPropertiesButKeepsTheLoopbackTransports) {
  Participant plain(readerOptions("", ""));
  Participant secured(readerOptions(dir(), "planner"));
  EXPECT_EQ(plain.securityIdentity(), "");
  EXPECT_EQ(secured.securityIdentity(), "planner");
  EXPECT_EQ(secured.transportSummary(), plain.transportSummary());
  EXPECT_EQ(secured.transportSummary().rfind("builtin=0 ", 0), 0u) << secured.transportSummary();
  const auto props = secured.raw()->get_qos().properties().properties();
  int sec = 0;
  for (const auto& p : props) sec += p.name().rfind("dds.sec.", 0) == 0 ? 1 : 0;
  EXPECT_EQ(sec, 9);
}

TEST_F(Security, IdentityComesFromTheParticipantName) {
  EXPECT_EQ(identityFromParticipantName("trustfly-planner"), "planner");
  EXPECT_EQ(identityFromParticipantName("trustfly_sim"), "sim");
  EXPECT_EQ(identityFromParticipantName("trustfly-"), "");
  EXPECT_EQ(identityFromParticipantName("planner"), "");
  EXPECT_EQ(securityFiles(dir(), "", "trustfly_operator").identity, "operator");
}

TEST_F(Security, BadSetUpsNameWhatIsMissing) {
  const auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const DdsError& e) {
      return std::string(e.what());
    }
    return std::string("no DdsError");
  };
  EXPECT_NE(message([&] { Participant p(readerOptions(dir(), "nobody")); }).find("'nobody'"),
            std::string::npos);
  EXPECT_NE(message([&] { Participant p(readerOptions(dir(), "")); })
                .find("TRUSTFLY_DDS_IDENTITY"),
            std::string::npos);
  EXPECT_NE(message([&] { Participant p(readerOptions(root_ + "/absent", "planner")); })
                .find("/absent"),
            std::string::npos);
  // A copy of the planner's folder without its private key.
  const std::string broken = root_ + "/broken";
  fs::create_directories(broken);
  fs::copy(dir() + "/planner", broken + "/planner", fs::copy_options::recursive);
  fs::remove(broken + "/planner/key.pem");
  EXPECT_NE(message([&] { Participant p(readerOptions(broken, "planner")); })
                .find(broken + "/planner/key.pem"),
            std::string::npos);
}

}  // namespace
}  // namespace trustfly::dds
