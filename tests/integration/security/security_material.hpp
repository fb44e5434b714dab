// Test helpers for the DDS Security preflight (test_security_preflight.cpp,
// test_security_services.cpp): the material of orchestration/security/make_security.sh, broken
// one way at a time in a copy, and a child process with its stderr captured.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace trustfly::dds::security_test {

// A fresh folder under /tmp, removed with everything in it when the object goes.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Runs make_security.sh OUT_DIR; true on exit 0.
bool makeSecurity(const std::string& out_dir);

// Copies <from_dir>/<identity>/ to <to_dir>/<identity>/ (to_dir created); returns the new folder.
std::string copyIdentity(const std::string& from_dir, const std::string& identity,
                         const std::string& to_dir);

// Replaces <identity_dir>/cert.pem and key.pem by a new P-256 key and a certificate
// "CN=<common_name>,O=trustfly,C=XX" that the CA of <ca_dir> (ca.cert.pem, ca.key.pem) signs
// with the given validity, dates as openssl ca takes them (YYYYMMDDHHMMSSZ, UTC). Uses
// `openssl ca -startdate/-enddate` in a scratch database inside identity_dir/.issue/ (Debian
// 12's OpenSSL 3.0 has no -not_before/-not_after on req or x509). True on success.
bool issueCertificate(const std::string& ca_dir, const std::string& identity_dir,
                      const std::string& common_name, const std::string& start_date,
                      const std::string& end_date);

// Flips one bit (ASCII case) of the first character of the first occurrence of `marker` in
// the file: one byte of a signed document's clear text. False when the marker is absent.
bool flipByteAt(const std::string& path, const std::string& marker);

// A child process run to its end (or killed after timeout_s), stderr captured.
struct RunResult {
  int exit_code = -1;  // -1: killed by a signal, or still running at the timeout
  bool timed_out = false;
  double wall_s = 0.0;
  std::string err;
};
using EnvOverrides = std::map<std::string, std::optional<std::string>>;  // nullopt: unset
// This process's environment with the overrides applied, as "KEY=value" strings for a child.
std::vector<std::string> childEnvironment(const EnvOverrides& overrides);
RunResult runToEnd(const std::vector<std::string>& args, const EnvOverrides& env,
                   double timeout_s, const std::string& scratch_dir);

}  // namespace trustfly::dds::security_test
