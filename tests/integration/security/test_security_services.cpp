// The real service executables on bad DDS Security material (docs/security.md, "Preflight"):
// started as `fly --secure` starts them (TRUSTFLY_DDS_SECURITY_DIR, the identity from the
// participant name), each exits 2 (a config error: the supervisor does not restart it) within
// seconds, with the preflight's message on stderr naming the file and the identity, and without
// Fast DDS ever being handed the material.
#include "security_material.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace trustfly::dds {
namespace {

using security_test::RunResult;
using security_test::TempDir;

constexpr double kExitWithin_s = 5.0;

class SecurityServices : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = std::make_unique<TempDir>("trustfly_security_services");
    ASSERT_FALSE(root_->path().empty());
    ASSERT_TRUE(security_test::makeSecurity(good()));
  }
  static void TearDownTestSuite() { root_.reset(); }

  static std::string good() { return root_->path() + "/good"; }
  static std::string caseDir() {
    return root_->path() + "/" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
  }
  // The service with DDS Security from `security_dir`, on this suite's domain, loopback only.
  static RunResult start(const std::vector<std::string>& command, const std::string& security_dir,
                         const std::string& scratch) {
    std::filesystem::create_directories(scratch);
    return security_test::runToEnd(command,
                                   {{"TRUSTFLY_DDS_SECURITY_DIR", security_dir},
                                    {"TRUSTFLY_DDS_IDENTITY", std::nullopt},
                                    {"ROS_DOMAIN_ID", std::string("63")},
                                    {"ROS_LOCALHOST_ONLY", std::string("1")}},
                                   kExitWithin_s * 4, scratch);
  }
  // The identity's folder from the good material, its certificate expired on 2020-01-02.
  static bool expire(const std::string& dir, const std::string& identity) {
    security_test::copyIdentity(good(), identity, dir);
    return security_test::issueCertificate(good() + "/ca", dir + "/" + identity, identity,
                                           "20200101000000Z", "20200102000000Z");
  }
  static void expectConfigExit(const RunResult& r, const std::string& program,
                               const std::string& message) {
    EXPECT_FALSE(r.timed_out) << program << " still running after " << kExitWithin_s * 4 << " s";
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_LT(r.wall_s, kExitWithin_s) << r.err;
    EXPECT_NE(r.err.find(program + ": config error: " + message), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("cannot create DDS participant"), std::string::npos)
        << "the preflight must refuse the material before Fast DDS does:\n" << r.err;
  }

  static std::unique_ptr<TempDir> root_;
};
std::unique_ptr<TempDir> SecurityServices::root_;

TEST_F(SecurityServices, TrustWithAnExpiredCertificateExitsTwo) {
  const std::string dir = caseDir();
  ASSERT_TRUE(expire(dir, "trust"));
  const RunResult r = start({TRUSTFLY_TRUST_BIN}, dir, dir + "/run");
  expectConfigExit(r, "trustfly-trust",
                   "certificate " + dir +
                       "/trust/cert.pem of identity 'trust' expired on 2020-01-02 00:00:00 UTC");
}

TEST_F(SecurityServices, TrustWithABrokenPermissionsSignatureExitsTwo) {
  const std::string dir = caseDir();
  security_test::copyIdentity(good(), "trust", dir);
  ASSERT_TRUE(security_test::flipByteAt(dir + "/trust/permissions.p7s", "trustfly_trust"));
  const RunResult r = start({TRUSTFLY_TRUST_BIN}, dir, dir + "/run");
  expectConfigExit(r, "trustfly-trust",
                   "permissions " + dir +
                       "/trust/permissions.p7s of identity 'trust': signature does not verify "
                       "against " + dir + "/trust/permissions_ca.cert.pem");
}

TEST_F(SecurityServices, EveryServiceRefusesItsExpiredCertificate) {
  struct Service {
    std::string identity;
    std::vector<std::string> command;
  };
  const std::vector<Service> services = {
      {"sim", {TRUSTFLY_SIM_BIN}},
      {"perception", {TRUSTFLY_PERCEPTION_BIN}},
      {"trust", {TRUSTFLY_TRUST_BIN}},
      {"planner", {TRUSTFLY_PLANNER_BIN}},
      {"operator", {TRUSTFLY_OPERATOR_BIN, "--pilot", "synthetic:1"}}};
  const std::string dir = caseDir();
  for (const Service& s : services) {
    ASSERT_TRUE(expire(dir, s.identity)) << s.identity;
  }
  for (const Service& s : services) {
    const RunResult r = start(s.command, dir, dir + "/run-" + s.identity);
    expectConfigExit(r, "trustfly-" + s.identity,
                     "certificate " + dir + "/" + s.identity + "/cert.pem of identity '" +
                         s.identity + "' expired on 2020-01-02 00:00:00 UTC");
  }
}

}  // namespace
}  // namespace trustfly::dds
