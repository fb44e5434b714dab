#include "checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace trustfly::sim {

namespace {

constexpr const char* kMagic = "trustfly-sim-checkpoint";
constexpr int kVersion = 2;

void putDouble(std::string* out, double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), " %a", v);
  *out += buf;
}
void putUint(std::string* out, std::uint64_t v) {
  *out += ' ';
  *out += std::to_string(v);
}

// Equal values, or both NaN (NaN marks "not available" in the diagnostics).
bool sameValue(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

void putDiagnostics(std::string* out, const mission::CycleDiagnostics& d) {
  putDouble(out, d.safety);
  putDouble(out, d.visibility);
  putDouble(out, d.performance);
  putDouble(out, d.capability);
  putUint(out, d.planned ? 1 : 0);
  putDouble(out, d.lambda_t);
  putDouble(out, d.lambda_o);
  putDouble(out, d.safety_distance_m);
  putDouble(out, d.trust_spread);
  putUint(out, d.selected ? 1 : 0);
  putUint(out, d.trust_decided ? 1 : 0);
  putUint(out, static_cast<std::uint64_t>(std::max(0, d.optimizer_samples)));
  putUint(out, static_cast<std::uint64_t>(std::max(0, d.obstacle_active_samples)));
  putDouble(out, d.intent_distance_m);
}

// Whitespace-separated fields of one line.
class Fields {
 public:
  explicit Fields(const std::string& line) : in_(line) {}
  bool word(std::string* w) { return static_cast<bool>(in_ >> *w); }
  bool number(double* v) {
    std::string w;
    if (!word(&w)) return false;
    char* end = nullptr;
    *v = std::strtod(w.c_str(), &end);  // reads the hex floats formatDouble wrote
    return end != w.c_str() && *end == '\0';
  }
  bool uint(std::uint64_t* v) {
    std::string w;
    if (!word(&w) || w.empty() || w[0] == '-') return false;
    char* end = nullptr;
    errno = 0;
    *v = std::strtoull(w.c_str(), &end, 10);
    return errno == 0 && *end == '\0';
  }
  bool flag(bool* v) {
    std::uint64_t u = 0;
    if (!uint(&u) || u > 1) return false;
    *v = u == 1;
    return true;
  }
  bool count(int* v) {
    std::uint64_t u = 0;
    if (!uint(&u) || u > static_cast<std::uint64_t>(std::numeric_limits<int>::max())) return false;
    *v = static_cast<int>(u);
    return true;
  }
  bool atEnd() {
    std::string w;
    return !(in_ >> w);
  }

 private:
  std::istringstream in_;
};

bool parseEvent(const std::string& line, JournalEvent* e) {
  Fields f(line);
  std::string kind;
  if (!f.word(&kind) || !f.uint(&e->tick)) return false;
  if (kind == "T") {
    std::string phase;
    if (!f.word(&phase) || phase.size() != 1 || (phase[0] != 'a' && phase[0] != 'b')) return false;
    e->kind = static_cast<JournalEvent::Kind>(phase[0]);
    double start = 0.0;
    std::uint64_t pieces = 0;
    if (!f.uint(&e->planned_from) || !f.number(&start) || !f.uint(&pieces) ||
        pieces > static_cast<std::uint64_t>(kMaxTrajectoryPieces)) {
      return false;
    }
    std::vector<PolynomialPiece> ps(pieces);
    for (PolynomialPiece& p : ps) {
      if (!f.number(&p.duration_s)) return false;
      for (int axis = 0; axis < 3; ++axis) {
        for (int k = 0; k < kNumPolynomialCoeffs; ++k) {
          if (!f.number(&p.coeffs_W(axis, k))) return false;
        }
      }
    }
    e->trajectory = Trajectory(start, std::move(ps));
  } else if (kind == "P") {
    e->kind = JournalEvent::Kind::kPlannerCycle;
    std::uint64_t result = 0;
    if (!f.number(&e->total_ms) || !f.uint(&result) || result > 255) return false;
    e->result = static_cast<int>(result);
  } else if (kind == "R") {
    e->kind = JournalEvent::Kind::kRecord;
    std::uint64_t has = 0;
    if (!f.uint(&has) || has > 1) return false;
    e->has_status = has == 1;
    if (e->has_status) {
      CycleStatus& s = e->status;
      if (!f.number(&s.trust_used) || !f.uint(&s.input_count) || !f.number(&s.command.x()) ||
          !f.number(&s.command.y()) || !f.number(&s.command.z()) || !f.number(&s.lambda_t) ||
          !f.number(&s.lambda_o) || !f.number(&s.total_ms)) {
        return false;
      }
    }
    mission::CycleDiagnostics& d = e->diagnostics;
    if (!f.number(&d.safety) || !f.number(&d.visibility) || !f.number(&d.performance) ||
        !f.number(&d.capability) || !f.flag(&d.planned) || !f.number(&d.lambda_t) ||
        !f.number(&d.lambda_o) || !f.number(&d.safety_distance_m) || !f.number(&d.trust_spread) ||
        !f.flag(&d.selected) || !f.flag(&d.trust_decided) || !f.count(&d.optimizer_samples) ||
        !f.count(&d.obstacle_active_samples) || !f.number(&d.intent_distance_m)) {
      return false;
    }
  } else {
    return false;
  }
  return f.atEnd();
}

bool sameTrajectory(const Trajectory& a, const Trajectory& b) {
  if (a.startTime() != b.startTime() || a.pieces().size() != b.pieces().size()) return false;
  for (size_t i = 0; i < a.pieces().size(); ++i) {
    if (a.pieces()[i].duration_s != b.pieces()[i].duration_s ||
        a.pieces()[i].coeffs_W != b.pieces()[i].coeffs_W) {
      return false;
    }
  }
  return true;
}

// One write(2) in the common case; false on an error (errno set).
bool writeAll(int fd, const std::string& data) {
  size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

bool CycleStatus::operator==(const CycleStatus& o) const {
  return trust_used == o.trust_used && input_count == o.input_count && command == o.command &&
         lambda_t == o.lambda_t && lambda_o == o.lambda_o && total_ms == o.total_ms;
}

bool CheckpointHeader::operator==(const CheckpointHeader& o) const {
  return forest == o.forest && seed == o.seed && method == o.method && pilot == o.pilot &&
         lockstep == o.lockstep;
}

std::string CheckpointHeader::describe() const {
  return forest + " forest, seed " + std::to_string(seed) + ", " + method + ", pilot " +
         std::to_string(pilot) + ", " + (lockstep ? "lockstep" : "realtime");
}

bool JournalEvent::operator==(const JournalEvent& o) const {
  if (kind != o.kind || tick != o.tick) return false;
  switch (kind) {
    case Kind::kTrajectoryBeforeState:
    case Kind::kTrajectoryAfterStatus:
      return planned_from == o.planned_from && sameTrajectory(trajectory, o.trajectory);
    case Kind::kPlannerCycle:
      return total_ms == o.total_ms && result == o.result;
    case Kind::kRecord: {
      const mission::CycleDiagnostics& a = diagnostics;
      const mission::CycleDiagnostics& b = o.diagnostics;
      const bool same_diagnostics =
          sameValue(a.safety, b.safety) && sameValue(a.visibility, b.visibility) &&
          sameValue(a.performance, b.performance) && sameValue(a.capability, b.capability) &&
          a.planned == b.planned && sameValue(a.lambda_t, b.lambda_t) &&
          sameValue(a.lambda_o, b.lambda_o) && sameValue(a.safety_distance_m, b.safety_distance_m) &&
          sameValue(a.trust_spread, b.trust_spread) && a.selected == b.selected &&
          a.trust_decided == b.trust_decided && a.optimizer_samples == b.optimizer_samples &&
          a.obstacle_active_samples == b.obstacle_active_samples &&
          sameValue(a.intent_distance_m, b.intent_distance_m);
      return has_status == o.has_status && (!has_status || status == o.status) &&
             same_diagnostics;
    }
  }
  return false;
}

std::string formatHeader(const CheckpointHeader& h) {
  std::string out = std::string(kMagic) + " " + std::to_string(kVersion) + " " + h.forest;
  putUint(&out, h.seed);
  out += " " + h.method + " " + std::to_string(h.pilot) + (h.lockstep ? " lockstep" : " realtime");
  return out;
}

std::string formatEvent(const JournalEvent& e) {
  std::string out;
  switch (e.kind) {
    case JournalEvent::Kind::kTrajectoryBeforeState:
    case JournalEvent::Kind::kTrajectoryAfterStatus: {
      out = "T";
      putUint(&out, e.tick);
      out += ' ';
      out += static_cast<char>(e.kind);
      putUint(&out, e.planned_from);
      putDouble(&out, e.trajectory.startTime());
      putUint(&out, e.trajectory.pieces().size());
      for (const PolynomialPiece& p : e.trajectory.pieces()) {
        putDouble(&out, p.duration_s);
        for (int axis = 0; axis < 3; ++axis) {
          for (int k = 0; k < kNumPolynomialCoeffs; ++k) putDouble(&out, p.coeffs_W(axis, k));
        }
      }
      break;
    }
    case JournalEvent::Kind::kPlannerCycle:
      out = "P";
      putUint(&out, e.tick);
      putDouble(&out, e.total_ms);
      putUint(&out, static_cast<std::uint64_t>(e.result));
      break;
    case JournalEvent::Kind::kRecord:
      out = "R";
      putUint(&out, e.tick);
      putUint(&out, e.has_status ? 1 : 0);
      if (e.has_status) {
        const CycleStatus& s = e.status;
        putDouble(&out, s.trust_used);
        putUint(&out, s.input_count);
        putDouble(&out, s.command.x());
        putDouble(&out, s.command.y());
        putDouble(&out, s.command.z());
        putDouble(&out, s.lambda_t);
        putDouble(&out, s.lambda_o);
        putDouble(&out, s.total_ms);
      }
      putDiagnostics(&out, e.diagnostics);
      break;
  }
  return out;
}

std::optional<Checkpoint> loadCheckpoint(const std::string& path, std::string* why) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *why = "cannot read " + path;
    return std::nullopt;
  }
  Checkpoint cp;
  std::string line;
  if (!std::getline(in, line) || in.eof()) {
    *why = path + ": no header line";
    return std::nullopt;
  }
  {
    Fields f(line);
    std::string magic, mode;
    std::uint64_t version = 0, pilot = 0;
    if (!f.word(&magic) || magic != kMagic || !f.uint(&version) || version != kVersion ||
        !f.word(&cp.header.forest) || !f.uint(&cp.header.seed) || !f.word(&cp.header.method) ||
        !f.uint(&pilot) || !f.word(&mode) || (mode != "lockstep" && mode != "realtime") ||
        !f.atEnd()) {
      *why = path + ": not a trustfly-sim checkpoint (version " + std::to_string(kVersion) + ")";
      return std::nullopt;
    }
    cp.header.pilot = static_cast<int>(pilot);
    cp.header.lockstep = mode == "lockstep";
  }
  std::uint64_t offset = line.size() + 1;
  cp.valid_bytes = offset;
  std::vector<JournalEvent> pending;
  std::uint64_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    const bool complete = !in.eof();  // a last line without '\n' is torn
    offset += line.size() + (complete ? 1 : 0);
    if (!complete) break;
    if (line.size() > 2 && line[0] == 'C' && line[1] == ' ') {
      Fields f(line);
      std::string c;
      std::uint64_t tick = 0;
      if (!f.word(&c) || !f.uint(&tick) || !f.atEnd() || (cp.committed && tick <= *cp.committed)) {
        *why = path + ":" + std::to_string(line_no) + ": bad commit record";
        return std::nullopt;
      }
      for (JournalEvent& e : pending) cp.events.push_back(std::move(e));
      pending.clear();
      cp.committed = tick;
      cp.valid_bytes = offset;
      continue;
    }
    JournalEvent e;
    if (!parseEvent(line, &e)) {
      // Only the uncommitted tail may be damaged; anything before a later C line is corrupt.
      pending.clear();
      std::string rest;
      bool later_commit = false;
      while (std::getline(in, rest)) later_commit = later_commit || (rest.rfind("C ", 0) == 0);
      if (later_commit) {
        *why = path + ":" + std::to_string(line_no) + ": malformed record";
        return std::nullopt;
      }
      break;
    }
    pending.push_back(std::move(e));
  }
  return cp;
}

CheckpointWriter::~CheckpointWriter() {
  if (fd_ >= 0) ::close(fd_);
}

bool CheckpointWriter::open(const std::string& path, const CheckpointHeader& header,
                            const Checkpoint* resume, std::string* why) {
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (resume == nullptr ? O_TRUNC : 0);
  fd_ = ::open(path.c_str(), flags, 0644);
  if (fd_ < 0) {
    *why = "cannot open " + path + ": " + std::strerror(errno);
    return false;
  }
  if (resume != nullptr) {
    // Drop a torn tail, then append after the last commit.
    if (::ftruncate(fd_, static_cast<off_t>(resume->valid_bytes)) != 0 ||
        ::lseek(fd_, 0, SEEK_END) < 0) {
      *why = "cannot truncate " + path + ": " + std::strerror(errno);
      ::close(fd_);
      fd_ = -1;
      return false;
    }
    return true;
  }
  // The header goes out alone, so even a flight killed before its first cycle leaves a file.
  commits_ = 0;
  if (!writeAll(fd_, formatHeader(header) + "\n")) {
    *why = "cannot write " + path + ": " + std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    return false;
  }
  return true;
}

void CheckpointWriter::add(const JournalEvent& e) {
  if (fd_ < 0) return;
  buffer_ += formatEvent(e);
  buffer_ += '\n';
}

void CheckpointWriter::commit(std::uint64_t tick) {
  if (fd_ < 0) return;
  buffer_ += "C " + std::to_string(tick) + "\n";
  if (!writeAll(fd_, buffer_)) {
    if (write_failures_++ == 0) {
      std::fprintf(stderr, "trustfly-sim: checkpoint write failed (%s); continuing without\n",
                   std::strerror(errno));
    }
    ::close(fd_);
    fd_ = -1;
  }
  buffer_.clear();
  ++commits_;
}

}  // namespace trustfly::sim
