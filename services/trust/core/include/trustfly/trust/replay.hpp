// Replay: runs the MPD trust filter over a CSV of recorded samples (t, S, F) and writes the
// trust series (SPEC 3.4). File I/O and parsing only; the maths is
// trust_model.hpp.
#pragma once

#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "trustfly/trust/trust_model.hpp"

namespace trustfly::trust {

// Malformed replay input. what() = "<source>:<line>: <what is wrong>".
class ReplayError : public std::runtime_error {
 public:
  ReplayError(const std::string& source, int line, const std::string& message);
  int line() const { return line_; }

 private:
  int line_;
};

struct ReplaySample {
  double t_s = 0.0;         // sample time [s]
  double safety = 1.0;      // S in [0, 1]
  double visibility = 1.0;  // F in [0, 1]
};

struct ReplayRow {
  ReplaySample sample;
  TrustUpdate update;  // filter output after this sample
};

// Parses "t,S,F" CSV: first non-comment line must be the header `t,S,F`; then one sample per
// line. Blank lines and lines starting with '#' are skipped; spaces around cells and CRLF are
// accepted. Throws ReplayError naming the 1-based line number for: wrong header, wrong column
// count, a cell that is not a number, a non-finite value, S or F outside [0, 1], time not
// strictly increasing. `source` names the input in messages (e.g. the file path).
std::vector<ReplaySample> readReplayCsv(std::istream& in, const std::string& source);

// Feeds every sample to a fresh filter (T(0) = α_h^C, C(0) = C_m^m) and returns one row per
// sample. Samples are assumed Δt apart (the filter counts samples, not seconds).
std::vector<ReplayRow> replayTrust(const TrustConfig& config,
                                   const std::vector<ReplaySample>& samples);

// Writes "t,S,F,P_S,P_F,P,C,T,alpha_star,update" with update = 1 at trust-update samples.
// P_S, P_F, P print as "nan" before the first update; values are the filter's current ones.
void writeReplayCsv(std::ostream& out, const std::vector<ReplayRow>& rows);

// Command-line entry shared by `trustfly-trust` (the DDS service main calls it first) and the
// standalone `trustfly-trust-replay`:
//   --replay IN.csv --out OUT.csv [--config trust.yaml] [--set key=value ...]
// `--out -` writes to stdout; --set keys are relative to the `trust:` section
// (e.g. --set human.rate_decrease=0.3). Returns std::nullopt when `--replay` is absent (the
// caller then runs the service), else the process exit code: 0 ok, 1 bad input data or config,
// 2 usage error. Messages go to stderr. Never throws.
std::optional<int> runTrustCli(int argc, char** argv);

}  // namespace trustfly::trust
