#include "security_material.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#ifndef TRUSTFLY_MAKE_SECURITY
#error "TRUSTFLY_MAKE_SECURITY must be defined by the build"
#endif

extern char** environ;

namespace trustfly::dds::security_test {

namespace fs = std::filesystem;

namespace {

// Runs a command quietly (the arguments single-quoted: test paths never hold a quote).
bool quietly(const std::vector<std::string>& args) {
  std::string cmd;
  for (const auto& a : args) cmd += "'" + a + "' ";
  return std::system((cmd + ">/dev/null 2>&1").c_str()) == 0;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TempDir::TempDir(const std::string& prefix) {
  std::string tmpl = "/tmp/" + prefix + "_XXXXXX";
  if (mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
}

TempDir::~TempDir() {
  std::error_code ignored;
  if (!path_.empty()) fs::remove_all(path_, ignored);
}

bool makeSecurity(const std::string& out_dir) { return quietly({TRUSTFLY_MAKE_SECURITY, out_dir}); }

std::string copyIdentity(const std::string& from_dir, const std::string& identity,
                         const std::string& to_dir) {
  const std::string to = to_dir + "/" + identity;
  fs::create_directories(to_dir);
  fs::copy(from_dir + "/" + identity, to,
           fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  return to;
}

bool issueCertificate(const std::string& ca_dir, const std::string& identity_dir,
                      const std::string& common_name, const std::string& start_date,
                      const std::string& end_date) {
  const std::string db = identity_dir + "/.issue";
  fs::create_directories(db);
  std::ofstream(db + "/index.txt").close();
  std::ofstream(db + "/serial") << "1000\n";
  std::ofstream(db + "/ca.cnf") << "[ca]\ndefault_ca = issuer\n"
                                   "[issuer]\n"
                                   "database = " << db << "/index.txt\n"
                                   "new_certs_dir = " << db << "\n"
                                   "serial = " << db << "/serial\n"
                                   "default_md = sha256\n"
                                   "policy = any_name\n"
                                   "unique_subject = no\n"
                                   "[any_name]\ncommonName = supplied\n";
  const std::string csr = db + "/request.csr";
  return quietly({"openssl", "req", "-new", "-newkey", "ec", "-pkeyopt",
                  "ec_paramgen_curve:prime256v1", "-nodes", "-keyout",
                  identity_dir + "/key.pem", "-subj", "/C=XX/O=trustfly/CN=" + common_name,
                  "-out", csr}) &&
         quietly({"openssl", "ca", "-batch", "-config", db + "/ca.cnf", "-preserveDN",
                  "-notext", "-cert", ca_dir + "/ca.cert.pem", "-keyfile",
                  ca_dir + "/ca.key.pem", "-in", csr, "-startdate", start_date, "-enddate",
                  end_date, "-out", identity_dir + "/cert.pem"});
}

bool flipByteAt(const std::string& path, const std::string& marker) {
  std::string text = readFile(path);
  const size_t at = text.find(marker);
  if (marker.empty() || at == std::string::npos) return false;
  text[at] = static_cast<char>(text[at] ^ 0x20);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  return true;
}

std::vector<std::string> childEnvironment(const EnvOverrides& overrides) {
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string kv(*e);
    if (overrides.count(kv.substr(0, kv.find('='))) == 0) env_strings.push_back(kv);
  }
  for (const auto& [k, v] : overrides) {
    if (v) env_strings.push_back(k + "=" + *v);
  }
  return env_strings;
}

RunResult runToEnd(const std::vector<std::string>& args, const EnvOverrides& env,
                   double timeout_s, const std::string& scratch_dir) {
  std::vector<std::string> env_strings = childEnvironment(env);
  std::vector<char*> envp, argv;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<std::string> args_copy = args;
  for (auto& a : args_copy) argv.push_back(a.data());
  argv.push_back(nullptr);

  const std::string err_path = scratch_dir + "/stderr.txt";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  RunResult r;
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    r.err = "cannot start " + args[0];
    return r;
  }
  const auto deadline = t0 + std::chrono::duration<double>(timeout_s);
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) != pid) {
    if (std::chrono::steady_clock::now() > deadline) {
      r.timed_out = true;
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!r.timed_out && WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  r.err = readFile(err_path);
  return r;
}

}  // namespace trustfly::dds::security_test
