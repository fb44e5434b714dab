#include "trustfly/common/service.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace trustfly::service {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void onStopSignal(int) { g_stop.store(true); }

void jsonString(std::ostringstream& out, const std::string& s) {
  out << '"';
  for (const char c : s) {
    switch (c) {
      case '"': out << "\\\""; break;
      case '\\': out << "\\\\"; break;
      case '\n': out << "\\n"; break;
      case '\t': out << "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          out << buf;
        } else {
          out << c;
        }
    }
  }
  out << '"';
}

void jsonObject(std::ostringstream& out,
                const std::vector<std::pair<std::string, std::uint64_t>>& fields) {
  out << '{';
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) out << ", ";
    jsonString(out, fields[i].first);
    out << ": " << fields[i].second;
  }
  out << '}';
}

}  // namespace

Flags::Flags(std::string program, std::string synopsis)
    : program_(std::move(program)), synopsis_(std::move(synopsis)) {}

void Flags::value(const std::string& name, const std::string& metavar, const std::string& help,
                  std::function<void(const std::string&)> set) {
  specs_.push_back({name, metavar, help, std::move(set), nullptr});
}

void Flags::flag(const std::string& name, const std::string& help, std::function<void()> set) {
  specs_.push_back({name, "", help, nullptr, std::move(set)});
}

const Flags::Spec* Flags::find(const std::string& name) const {
  for (const Spec& s : specs_) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

void Flags::usage(std::FILE* out) const {
  std::fprintf(out, "usage: %s %s\n", program_.c_str(), synopsis_.c_str());
  auto line = [&](const std::string& left, const std::string& help) {
    std::fprintf(out, "  %-24s %s\n", left.c_str(), help.c_str());
  };
  for (const Spec& s : specs_) line(s.metavar.empty() ? s.name : s.name + " " + s.metavar, s.help);
  line("--status-file PATH", "write the service's status JSON there (supervisor)");
  line("--status-period-s S", "status file period (default 0.5)");
  line("--help", "this text");
}

std::optional<int> Flags::parse(int argc, const char* const* argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    }
    const bool builtin_value = a == "--status-file" || a == "--status-period-s";
    const Spec* spec = builtin_value ? nullptr : find(a);
    if (!builtin_value && spec == nullptr) {
      std::fprintf(stderr, "%s: unknown argument '%s'\n", program_.c_str(), a.c_str());
      usage(stderr);
      return 2;
    }
    try {
      if (spec != nullptr && spec->set_flag) {
        spec->set_flag();
        continue;
      }
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s: %s needs a value\n", program_.c_str(), a.c_str());
        return 2;
      }
      const std::string v = argv[++i];
      if (a == "--status-file") {
        if (v.empty()) throw std::invalid_argument("empty path");
        status_file_ = v;
      } else if (a == "--status-period-s") {
        std::size_t used = 0;
        const double p = std::stod(v, &used);
        if (used != v.size() || !(p >= 0.01 && p <= 60.0)) {
          throw std::invalid_argument("must be a number in [0.01, 60]");
        }
        status_period_s_ = p;
      } else {
        spec->set_value(v);
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: bad value for %s: %s\n", program_.c_str(), a.c_str(), e.what());
      return 2;
    }
  }
  return std::nullopt;
}

std::vector<std::pair<std::string, std::uint64_t>> countersFromSummary(const std::string& line) {
  std::vector<std::pair<std::string, std::uint64_t>> out;
  std::istringstream in(line);
  std::string token;
  while (in >> token) {
    while (!token.empty() && token.front() == '(') token.erase(token.begin());
    while (!token.empty() && token.back() == ')') token.pop_back();
    const std::size_t eq = token.find('=');
    if (eq == 0 || eq == std::string::npos || eq + 1 == token.size()) continue;
    const std::string key = token.substr(0, eq), value = token.substr(eq + 1);
    if (value.find_first_not_of("0123456789") != std::string::npos || value.size() > 19) continue;
    bool seen = false;
    for (const auto& f : out) seen = seen || f.first == key;
    if (!seen) out.emplace_back(key, std::stoull(value));
  }
  return out;
}

std::string statusJson(const std::string& service, const std::string& state, double uptime_s,
                       const Health& health) {
  std::ostringstream out;
  out.precision(6);
  out << std::fixed;
  out << "{\"service\": ";
  jsonString(out, service);
  out << ", \"pid\": " << static_cast<long>(::getpid()) << ", \"state\": ";
  jsonString(out, state);
  out << ", \"uptime_s\": " << uptime_s << ", \"sim_time_s\": ";
  if (health.sim_time_s >= 0.0 && std::isfinite(health.sim_time_s)) {
    out << health.sim_time_s;
  } else {
    out << "null";
  }
  out << ", \"matched\": ";
  jsonObject(out, health.matched);
  out << ", \"counters\": ";
  jsonObject(out, health.counters);
  out << ", \"detail\": ";
  jsonString(out, health.detail);
  out << "}\n";
  return out.str();
}

bool writeFileAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp." + std::to_string(static_cast<long>(::getpid()));
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return false;
    f << text;
    f.flush();
    if (!f) {
      std::remove(tmp.c_str());
      return false;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

void installSignalHandlers() {
  struct sigaction action {};
  action.sa_handler = onStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

const std::atomic<bool>& stopFlag() { return g_stop; }

int runNode(const Flags& flags, const NodeHooks& hooks) {
  const std::string& name = flags.program();
  const auto t0 = std::chrono::steady_clock::now();
  std::mutex mutex;
  std::condition_variable cv;
  bool done = false;
  std::string state = "starting";
  bool status_error_reported = false;

  auto writeStatus = [&](const std::string& s, const std::string& error_detail) {
    if (flags.statusFile().empty()) return;
    Health health;
    try {
      if (hooks.health) health = hooks.health();
    } catch (const std::exception& e) {
      health.detail = std::string("health() failed: ") + e.what();
    }
    if (!error_detail.empty()) health.detail = error_detail;
    const double uptime =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!writeFileAtomically(flags.statusFile(), statusJson(name, s, uptime, health)) &&
        !status_error_reported) {
      std::fprintf(stderr, "%s: cannot write the status file %s\n", name.c_str(),
                   flags.statusFile().c_str());
      status_error_reported = true;
    }
  };

  std::thread status_thread;
  if (!flags.statusFile().empty()) {
    status_thread = std::thread([&] {
      std::unique_lock<std::mutex> lock(mutex);
      while (!done) {
        const std::string s = state;
        lock.unlock();
        writeStatus(s, "");
        lock.lock();
        cv.wait_for(lock, std::chrono::duration<double>(flags.statusPeriodS()),
                    [&] { return done; });
      }
    });
  }
  auto setState = [&](const char* s) {
    std::lock_guard<std::mutex> lock(mutex);
    state = s;
  };

  int code = 0;
  std::string error;
  try {
    if (hooks.start) hooks.start();
    setState("ready");
    std::printf("%s: ready\n", name.c_str());
    std::fflush(stdout);
    if (hooks.run) {
      code = hooks.run(g_stop);
    } else {
      while (!g_stop.load() && !(hooks.failed && hooks.failed())) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    setState("stopping");
    if (hooks.stop) hooks.stop();
    if (hooks.failed && hooks.failed()) {
      code = 1;
      error = hooks.failure ? hooks.failure() : std::string("failed");
    }
  } catch (const std::exception& e) {
    code = 1;
    error = e.what();
    try {
      if (hooks.stop) hooks.stop();
    } catch (const std::exception&) {
    }
  }
  if (hooks.summary) {
    try {
      const std::string line = hooks.summary();
      if (line.rfind(name + ":", 0) == 0) {
        std::printf("%s\n", line.c_str());  // the node already names itself
      } else {
        std::printf("%s: %s\n", name.c_str(), line.c_str());
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: summary failed: %s\n", name.c_str(), e.what());
    }
  }
  std::fflush(stdout);
  if (!error.empty()) std::fprintf(stderr, "%s: %s\n", name.c_str(), error.c_str());

  {
    std::lock_guard<std::mutex> lock(mutex);
    done = true;
    state = code == 0 ? "stopped" : "failed";
  }
  cv.notify_all();
  if (status_thread.joinable()) status_thread.join();
  writeStatus(code == 0 ? "stopped" : "failed", error);
  return code;
}

double parseNumber(const std::string& text, double lo, double hi) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    throw std::invalid_argument("'" + text + "' is not a number");
  }
  if (used != text.size() || !std::isfinite(v)) {
    throw std::invalid_argument("'" + text + "' is not a number");
  }
  if (v < lo || v > hi) {
    std::ostringstream m;
    m << text << " is outside [" << lo << ", " << hi << "]";
    throw std::invalid_argument(m.str());
  }
  return v;
}

long long parseInteger(const std::string& text, long long lo, long long hi) {
  if (text.empty() || text.find_first_not_of("-0123456789") != std::string::npos) {
    throw std::invalid_argument("'" + text + "' is not an integer");
  }
  long long v = 0;
  try {
    v = std::stoll(text);
  } catch (const std::exception&) {
    throw std::invalid_argument("'" + text + "' is not an integer in range");
  }
  if (v < lo || v > hi) {
    throw std::invalid_argument(text + " is outside [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "]");
  }
  return v;
}

}  // namespace trustfly::service
