#include "trustfly/dds/security_check.hpp"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

namespace trustfly::dds {

namespace {

template <typename T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
void freeBio(BIO* b) { BIO_free(b); }
using Bio = std::unique_ptr<BIO, Deleter<BIO, freeBio>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;

// OpenSSL's queued errors as one line ("reason: detail; ..."), emptying the queue.
std::string takeOpensslErrors() {
  std::string out;
  const char* data = nullptr;
  int flags = 0;
  while (const unsigned long e = ERR_get_error_all(nullptr, nullptr, nullptr, &data, &flags)) {
    const char* reason = ERR_reason_error_string(e);
    std::string item = reason != nullptr ? reason : "OpenSSL error " + std::to_string(e);
    if ((flags & ERR_TXT_STRING) != 0 && data != nullptr && *data != '\0') {
      item += std::string(": ") + data;
    }
    if (out.find(item) == std::string::npos) {
      out += (out.empty() ? "" : "; ") + item;
    }
  }
  return out.empty() ? std::string("no detail from OpenSSL") : out;
}

std::string utc(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%d %H:%M:%S UTC", &tm);
  return text;
}

std::optional<std::time_t> secondsOf(const ASN1_TIME* t) {
  std::tm tm{};
  if (t == nullptr || ASN1_TIME_to_tm(t, &tm) != 1) {
    return std::nullopt;
  }
  return timegm(&tm);  // ASN1_TIME_to_tm yields UTC
}

// The checks of one identity's files; every message starts with the file and the identity.
class Preflight {
 public:
  Preflight(const SecurityFiles& files, std::time_t now_s) : files_(files), now_s_(now_s) {}

  void run() {
    const Cert identity_ca = certificate("identity CA", files_.identity_ca);
    const Cert cert = certificate("certificate", files_.certificate);
    signedBy(cert.get(), identity_ca.get());
    keyBelongsTo(cert.get());
    const Cert permissions_ca = certificate("permissions CA", files_.permissions_ca);
    signedDocument("governance", files_.governance, permissions_ca.get());
    signedDocument("permissions", files_.permissions, permissions_ca.get());
  }

 private:
  std::string subject(const std::string& what, const std::string& path) const {
    return what + " " + path + " of identity '" + files_.identity + "'";
  }
  [[noreturn]] void fail(const std::string& message) const {
    ERR_clear_error();  // nothing of ours left for Fast DDS or the next caller to misread
    throw DdsConfigError(message);
  }
  std::string renewHint() const {
    const std::string dir =
        std::filesystem::path(files_.certificate).parent_path().parent_path().string();
    return "renew the material with orchestration/security/make_security.sh " + dir;
  }

  static Bio open(const std::string& path) { return Bio(BIO_new_file(path.c_str(), "r")); }

  // A PEM certificate within its validity period at now_s_.
  Cert certificate(const std::string& what, const std::string& path) const {
    Bio in = open(path);
    Cert cert(in ? PEM_read_bio_X509(in.get(), nullptr, nullptr, nullptr) : nullptr);
    if (!cert) {
      fail(subject(what, path) + " is not a PEM certificate (" + takeOpensslErrors() + ")");
    }
    const std::optional<std::time_t> not_before = secondsOf(X509_get0_notBefore(cert.get()));
    const std::optional<std::time_t> not_after = secondsOf(X509_get0_notAfter(cert.get()));
    if (!not_before || !not_after) {
      fail(subject(what, path) + " has an unreadable validity period");
    }
    if (now_s_ < *not_before) {
      fail(subject(what, path) + " is not valid before " + utc(*not_before) + " (now " +
           utc(now_s_) + "); check this machine's clock or " + renewHint());
    }
    if (now_s_ > *not_after) {
      fail(subject(what, path) + " expired on " + utc(*not_after) + " (now " + utc(now_s_) +
           "); " + renewHint());
    }
    return cert;
  }

  // The identity certificate chains to the identity CA (PKI-DH's check, done at now_s_).
  void signedBy(X509* cert, X509* ca) const {
    Store store(X509_STORE_new());
    StoreCtx ctx(X509_STORE_CTX_new());
    if (!store || !ctx || X509_STORE_add_cert(store.get(), ca) != 1 ||
        X509_STORE_CTX_init(ctx.get(), store.get(), cert, nullptr) != 1) {
      fail("cannot check " + subject("certificate", files_.certificate) + ": " +
           takeOpensslErrors());
    }
    X509_STORE_CTX_set_time(ctx.get(), 0, now_s_);
    if (X509_verify_cert(ctx.get()) != 1) {
      fail(subject("certificate", files_.certificate) + " is not signed by the identity CA " +
           files_.identity_ca + " (" +
           X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get())) + ")");
    }
  }

  // key.pem: unencrypted (the factory passes no password) and the key of the certificate.
  void keyBelongsTo(X509* cert) const {
    Bio in = open(files_.private_key);
    // A callback that supplies no password, so an encrypted key fails instead of prompting.
    pem_password_cb* no_password = [](char*, int, int, void*) { return 0; };
    Key key(in ? PEM_read_bio_PrivateKey(in.get(), nullptr, no_password, nullptr) : nullptr);
    if (!key) {
      fail(subject("private key", files_.private_key) +
           " is not an unencrypted PEM private key (" + takeOpensslErrors() + ")");
    }
    if (X509_check_private_key(cert, key.get()) != 1) {
      fail(subject("private key", files_.private_key) + " does not belong to certificate " +
           files_.certificate);
    }
  }

  // An S/MIME document whose signature verifies with `ca` as the only trust anchor, at now_s_;
  // the same call as Fast DDS's Access-Permissions plugin (PKCS7_verify, PKCS7_TEXT).
  void signedDocument(const std::string& what, const std::string& path, X509* ca) const {
    Bio in = open(path);
    BIO* content_raw = nullptr;  // the signed clear text of a detached signature
    Pkcs7 p7(in ? SMIME_read_PKCS7(in.get(), &content_raw) : nullptr);
    const Bio content(content_raw);
    if (!p7) {
      fail(subject(what, path) + " is not an S/MIME signed document (" + takeOpensslErrors() +
           ")");
    }
    Store store(X509_STORE_new());
    Bio out(BIO_new(BIO_s_mem()));
    if (!store || !out || X509_STORE_add_cert(store.get(), ca) != 1) {
      fail("cannot check " + subject(what, path) + ": " + takeOpensslErrors());
    }
    X509_VERIFY_PARAM_set_time(X509_STORE_get0_param(store.get()), now_s_);
    if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
      fail(subject(what, path) + ": signature does not verify against " + files_.permissions_ca +
           " (" + takeOpensslErrors() + ")");
    }
  }

  const SecurityFiles& files_;
  std::time_t now_s_;
};

}  // namespace

void checkSecurityMaterial(const SecurityFiles& files, std::time_t now_s) {
  Preflight(files, now_s).run();
  ERR_clear_error();
}

}  // namespace trustfly::dds
