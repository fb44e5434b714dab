// Preflight of a participant's DDS Security material (docs/security.md, "Preflight"), run by
// trustfly::dds::Participant before Fast DDS sees the files. Fast DDS refuses bad material with
// an error that names neither the identity nor what is wrong ("cannot create participant"), so
// the checks the built-in plugins make at participant creation are made here first, with
// OpenSSL's libcrypto, and fail as a DdsConfigError (a service exits 2) naming the file, the
// identity and the fault:
//   - identity_ca.cert.pem, permissions_ca.cert.pem: PEM certificates within their validity;
//   - cert.pem: within its validity (notBefore <= now <= notAfter) and signed by the identity CA;
//   - key.pem: an unencrypted PEM private key that belongs to cert.pem;
//   - governance.p7s, permissions.p7s: S/MIME documents (clear-signed, as make_security.sh
//     writes them) whose signature verifies with the permissions CA as the only trust anchor.
// What it does not check: the documents' XML (grants, validity, subject name), which Fast DDS
// parses and reports itself.
#pragma once

#include "trustfly/dds/participant.hpp"

#include <ctime>

namespace trustfly::dds {

// Throws DdsConfigError on the first fault found, e.g.
//   "certificate /sec/planner/cert.pem of identity 'planner' expired on 2020-01-02 00:00:00 UTC
//    (now ...); renew the material with orchestration/security/make_security.sh /sec"
//   "permissions /sec/trust/permissions.p7s of identity 'trust': signature does not verify
//    against /sec/trust/permissions_ca.cert.pem (...)"
// `now_s` (seconds since the epoch, UTC) is the time the validity periods are checked against.
// Leaves OpenSSL's error queue empty.
void checkSecurityMaterial(const SecurityFiles& files, std::time_t now_s = std::time(nullptr));

}  // namespace trustfly::dds
