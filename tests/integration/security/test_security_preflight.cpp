// Tests of the DDS Security material check (trustfly/dds/security_check.hpp, docs/security.md
// "Preflight"). The material of orchestration/security/make_security.sh passes for every
// identity. Each of these faults in a copy of one identity's folder is refused with a
// DdsConfigError naming the file, the identity and the fault: an expired certificate, a
// not-yet-valid certificate (both issued by `openssl ca` with fixed dates), a certificate of
// another CA, a key of another identity, one byte flipped in the signed text of permissions.p7s
// and of governance.p7s, a governance signed by another CA. A Participant on expired material
// throws DdsConfigError (a service exits 2), so Fast DDS never reads the files.
#include "security_material.hpp"
#include "trustfly/dds/participant.hpp"
#include "trustfly/dds/security_check.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

namespace trustfly::dds {
namespace {

namespace fs = std::filesystem;
using security_test::TempDir;

class SecurityPreflight : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    setenv("ROS_DOMAIN_ID", "62", 1);  // helper "security" domains 60-64; no participant is made
    unsetenv("TRUSTFLY_DDS_SECURITY_DIR");
    unsetenv("TRUSTFLY_DDS_IDENTITY");
    root_ = std::make_unique<TempDir>("trustfly_security_preflight");
    ASSERT_FALSE(root_->path().empty());
    ASSERT_TRUE(security_test::makeSecurity(good()));
  }
  static void TearDownTestSuite() { root_.reset(); }

  static std::string good() { return root_->path() + "/good"; }
  // A folder of its own for this test, holding a copy of `identity` from the good material.
  static std::string copyOf(const std::string& identity) {
    const std::string dir =
        root_->path() + "/" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    security_test::copyIdentity(good(), identity, dir);
    return dir;
  }
  // The preflight's message for <dir>/<identity>, or "accepted".
  static std::string refusal(const std::string& dir, const std::string& identity) {
    try {
      checkSecurityMaterial(securityFiles(dir, identity, ""));
    } catch (const DdsConfigError& e) {
      return e.what();
    }
    return "accepted";
  }

  static std::unique_ptr<TempDir> root_;
};
std::unique_ptr<TempDir> SecurityPreflight::root_;

TEST_F(SecurityPreflight, MaterialOfMakeSecurityPassesForEveryIdentity) {
  for (const char* identity :
       {"sim", "perception", "trust", "planner", "operator", "teleop", "observer", "intruder"}) {
    EXPECT_EQ(refusal(good(), identity), "accepted") << identity;
  }
}

TEST_F(SecurityPreflight, ExpiredCertificateNamesFileIdentityAndDate) {
  const std::string dir = copyOf("planner");
  ASSERT_TRUE(security_test::issueCertificate(good() + "/ca", dir + "/planner", "planner",
                                              "20200101000000Z", "20200102000000Z"));
  const std::string message = refusal(dir, "planner");
  EXPECT_NE(message.find("certificate " + dir +
                         "/planner/cert.pem of identity 'planner' expired on "
                         "2020-01-02 00:00:00 UTC"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("make_security.sh " + dir), std::string::npos) << message;
}

TEST_F(SecurityPreflight, NotYetValidCertificateNamesItsStart) {
  const std::string dir = copyOf("planner");
  ASSERT_TRUE(security_test::issueCertificate(good() + "/ca", dir + "/planner", "planner",
                                              "20300101000000Z", "20310101000000Z"));
  const std::string message = refusal(dir, "planner");
  EXPECT_NE(message.find("certificate " + dir +
                         "/planner/cert.pem of identity 'planner' is not valid before "
                         "2030-01-01 00:00:00 UTC"),
            std::string::npos)
      << message;
}

TEST_F(SecurityPreflight, CertificateOfAnotherCaIsNotSignedByTheIdentityCa) {
  const std::string dir = copyOf("planner");
  // The intruder's certificate and key (rogue CA) in the planner's folder.
  for (const char* file : {"cert.pem", "key.pem"}) {
    fs::copy_file(good() + "/intruder/" + file, dir + "/planner/" + file,
                  fs::copy_options::overwrite_existing);
  }
  const std::string message = refusal(dir, "planner");
  EXPECT_NE(message.find("certificate " + dir +
                         "/planner/cert.pem of identity 'planner' is not signed by the identity "
                         "CA " + dir + "/planner/identity_ca.cert.pem"),
            std::string::npos)
      << message;
}

TEST_F(SecurityPreflight, KeyOfAnotherIdentityDoesNotBelongToTheCertificate) {
  const std::string dir = copyOf("planner");
  fs::copy_file(good() + "/sim/key.pem", dir + "/planner/key.pem",
                fs::copy_options::overwrite_existing);
  const std::string message = refusal(dir, "planner");
  EXPECT_NE(message.find("private key " + dir + "/planner/key.pem of identity 'planner' does "
                         "not belong to certificate " + dir + "/planner/cert.pem"),
            std::string::npos)
      << message;
}

TEST_F(SecurityPreflight, GarbageCertificateIsNotPem) {
  const std::string dir = copyOf("planner");
  std::ofstream(dir + "/planner/cert.pem", std::ios::trunc) << "not a certificate\n";
  const std::string message = refusal(dir, "planner");
  EXPECT_NE(message.find("certificate " + dir +
                         "/planner/cert.pem of identity 'planner' is not a PEM certificate"),
            std::string::npos)
      << message;
}

TEST_F(SecurityPreflight, OneFlippedByteInThePermissionsBreaksTheirSignature) {
  const std::string dir = copyOf("trust");
  // The grant's name, inside the signed clear text: trustfly_trust -> Trustfly_trust.
  ASSERT_TRUE(security_test::flipByteAt(dir + "/trust/permissions.p7s", "trustfly_trust"));
  const std::string message = refusal(dir, "trust");
  EXPECT_NE(message.find("permissions " + dir +
                         "/trust/permissions.p7s of identity 'trust': signature does not verify "
                         "against " + dir + "/trust/permissions_ca.cert.pem"),
            std::string::npos)
      << message;
}

TEST_F(SecurityPreflight, TamperedGovernanceBreaksItsSignature) {
  const std::string dir = copyOf("trust");
  // allow_unauthenticated_participants false -> False: still well-formed text, not signed.
  ASSERT_TRUE(security_test::flipByteAt(dir + "/trust/governance.p7s",
                                        "false</allow_unauthenticated_participants>"));
  const std::string message = refusal(dir, "trust");
  EXPECT_NE(message.find("governance " + dir +
                         "/trust/governance.p7s of identity 'trust': signature does not verify "
                         "against " + dir + "/trust/permissions_ca.cert.pem"),
            std::string::npos)
      << message;
}

TEST_F(SecurityPreflight, GovernanceSignedByAnotherCaDoesNotVerify) {
  const std::string dir = copyOf("trust");
  fs::copy_file(good() + "/rogue_ca/governance.p7s", dir + "/trust/governance.p7s",
                fs::copy_options::overwrite_existing);
  const std::string message = refusal(dir, "trust");
  EXPECT_NE(message.find("governance " + dir +
                         "/trust/governance.p7s of identity 'trust': signature does not verify"),
            std::string::npos)
      << message;
}

TEST_F(SecurityPreflight, ValidityIsCheckedAgainstTheGivenTime) {
  const SecurityFiles files = securityFiles(good(), "planner", "");
  EXPECT_NO_THROW(checkSecurityMaterial(files, std::time(nullptr) + 24 * 3600));
  try {
    checkSecurityMaterial(files, std::time(nullptr) + 2 * 366 * 24 * 3600);
    ADD_FAILURE() << "material of 365 days accepted two years from now";
  } catch (const DdsConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("of identity 'planner' expired on "), std::string::npos)
        << e.what();
  }
}

TEST_F(SecurityPreflight, ParticipantOnExpiredMaterialIsAConfigError) {
  const std::string dir = copyOf("trust");
  ASSERT_TRUE(security_test::issueCertificate(good() + "/ca", dir + "/trust", "trust",
                                              "20200101000000Z", "20200102000000Z"));
  ParticipantOptions options = ParticipantOptions::named("trustfly-trust");
  options.security_dir = dir;
  std::string message = "no DdsConfigError";
  try {
    Participant participant(options);
  } catch (const DdsConfigError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("certificate " + dir +
                         "/trust/cert.pem of identity 'trust' expired on 2020-01-02 00:00:00 UTC"),
            std::string::npos)
      << message;
}

}  // namespace
}  // namespace trustfly::dds
