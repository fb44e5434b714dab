#include "trustfly/trust/replay.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>

namespace trustfly::trust {

ReplayError::ReplayError(const std::string& source, int line, const std::string& message)
    : std::runtime_error(source + ":" + std::to_string(line) + ": " + message), line_(line) {}

namespace {

std::string trim(const std::string& s) {
  const char* ws = " \t\r\n";
  const size_t b = s.find_first_not_of(ws);
  if (b == std::string::npos) {
    return "";
  }
  const size_t e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

std::vector<std::string> splitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, ',')) {
    cells.push_back(trim(cell));
  }
  if (!line.empty() && line.back() == ',') {
    cells.emplace_back();  // trailing empty cell counts as a column
  }
  return cells;
}

// Whole-cell strtod; nullopt if anything but a number is present.
std::optional<double> parseNumber(const std::string& cell) {
  if (cell.empty()) {
    return std::nullopt;
  }
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (end != cell.c_str() + cell.size()) {
    return std::nullopt;
  }
  return v;
}

}  // namespace

std::vector<ReplaySample> readReplayCsv(std::istream& in, const std::string& source) {
  static const char* kColumns[3] = {"t", "S", "F"};
  std::vector<ReplaySample> samples;
  std::string raw;
  int line_number = 0;
  bool header_seen = false;
  double last_t = -std::numeric_limits<double>::infinity();
  while (std::getline(in, raw)) {
    ++line_number;
    const std::string line = trim(raw);
    if (line.empty() || line[0] == '#') {
      continue;
    }
    const std::vector<std::string> cells = splitCells(line);
    if (!header_seen) {
      if (cells.size() != 3 || cells[0] != "t" || cells[1] != "S" || cells[2] != "F") {
        throw ReplayError(source, line_number, "expected the header 't,S,F', got '" + line + "'");
      }
      header_seen = true;
      continue;
    }
    if (cells.size() != 3) {
      throw ReplayError(source, line_number,
                        "expected 3 columns (t,S,F), got " + std::to_string(cells.size()));
    }
    double values[3];
    for (int c = 0; c < 3; ++c) {
      const std::optional<double> v = parseNumber(cells[static_cast<size_t>(c)]);
      if (!v) {
        throw ReplayError(source, line_number,
                          std::string("column ") + kColumns[c] + ": '" +
                              cells[static_cast<size_t>(c)] + "' is not a number");
      }
      if (!std::isfinite(*v)) {
        throw ReplayError(source, line_number,
                          std::string("column ") + kColumns[c] + ": value '" +
                              cells[static_cast<size_t>(c)] + "' is not finite");
      }
      values[c] = *v;
    }
    for (int c = 1; c < 3; ++c) {
      if (values[c] < 0.0 || values[c] > 1.0) {
        throw ReplayError(source, line_number,
                          std::string("column ") + kColumns[c] + ": value " +
                              cells[static_cast<size_t>(c)] + " is outside [0, 1]");
      }
    }
    if (!(values[0] > last_t)) {
      std::ostringstream os;
      os << "column t: time " << cells[0] << " is not after the previous sample's " << last_t
         << " (times must strictly increase)";
      throw ReplayError(source, line_number, os.str());
    }
    last_t = values[0];
    samples.push_back(ReplaySample{values[0], values[1], values[2]});
  }
  if (!header_seen) {
    throw ReplayError(source, line_number, "empty input: expected the header 't,S,F'");
  }
  return samples;
}

std::vector<ReplayRow> replayTrust(const TrustConfig& config,
                                   const std::vector<ReplaySample>& samples) {
  TrustFilter filter(config);
  std::vector<ReplayRow> rows;
  rows.reserve(samples.size());
  for (const ReplaySample& s : samples) {
    rows.push_back(ReplayRow{s, filter.addSample(s.safety, s.visibility, s.t_s)});
  }
  return rows;
}

void writeReplayCsv(std::ostream& out, const std::vector<ReplayRow>& rows) {
  out << "t,S,F,P_S,P_F,P,C,T,alpha_star,update\n";
  char buf[512];
  for (const ReplayRow& r : rows) {
    const TrustUpdate& u = r.update;
    std::snprintf(buf, sizeof buf, "%.6f,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%d\n",
                  r.sample.t_s, r.sample.safety, r.sample.visibility, u.performance_safety,
                  u.performance_visibility, u.performance, u.capability, u.trust, u.alpha_star,
                  u.updated ? 1 : 0);
    out << buf;
  }
}

namespace {

void printUsage(std::ostream& os) {
  os << "usage: trustfly-trust --replay IN.csv --out OUT.csv [--config trust.yaml]"
        " [--set key=value ...]\n"
        "  IN.csv : header 't,S,F', one sample per line at the sampling period\n"
        "  OUT.csv: t,S,F,P_S,P_F,P,C,T,alpha_star,update ('-' = stdout)\n"
        "  --set  : override a key of the 'trust:' section, e.g. human.rate_decrease=0.3\n";
}

}  // namespace

std::optional<int> runTrustCli(int argc, char** argv) {
  bool replay_requested = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--replay") == 0) {
      replay_requested = true;
    }
  }
  if (!replay_requested) {
    return std::nullopt;
  }
  std::string in_path, out_path, config_path;
  std::vector<std::string> overrides;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if ((arg == "--replay" || arg == "--out" || arg == "--config" || arg == "--set") &&
        !has_value) {
      std::cerr << "trustfly-trust: " << arg << " needs a value\n";
      printUsage(std::cerr);
      return 2;
    }
    if (arg == "--replay") {
      in_path = argv[++i];
    } else if (arg == "--out") {
      out_path = argv[++i];
    } else if (arg == "--config") {
      config_path = argv[++i];
    } else if (arg == "--set") {
      overrides.emplace_back(argv[++i]);
    } else if (arg == "--help" || arg == "-h") {
      printUsage(std::cout);
      return 0;
    } else {
      std::cerr << "trustfly-trust: unknown argument '" << arg << "'\n";
      printUsage(std::cerr);
      return 2;
    }
  }
  if (out_path.empty()) {
    std::cerr << "trustfly-trust: --replay needs --out OUT.csv\n";
    printUsage(std::cerr);
    return 2;
  }
  try {
    const TrustConfig config = config_path.empty() ? trustConfigWithOverrides(overrides)
                                                   : loadTrustConfigFile(config_path, overrides);
    std::ifstream in(in_path);
    if (!in) {
      std::cerr << "trustfly-trust: cannot open '" << in_path << "'\n";
      return 1;
    }
    const std::vector<ReplaySample> samples = readReplayCsv(in, in_path);
    const std::vector<ReplayRow> rows = replayTrust(config, samples);
    if (out_path == "-") {
      writeReplayCsv(std::cout, rows);
    } else {
      std::ofstream out(out_path);
      if (!out) {
        std::cerr << "trustfly-trust: cannot write '" << out_path << "'\n";
        return 1;
      }
      writeReplayCsv(out, rows);
      out.flush();
      if (!out) {
        std::cerr << "trustfly-trust: write error on '" << out_path << "'\n";
        return 1;
      }
    }
    int updates = 0;
    for (const ReplayRow& r : rows) {
      updates += r.update.updated ? 1 : 0;
    }
    std::cerr << "trustfly-trust: replayed " << rows.size() << " samples, " << updates
              << " trust updates"
              << (rows.empty() ? "" : ", final T = " + std::to_string(rows.back().update.trust))
              << "\n";
    return 0;
  } catch (const ReplayError& e) {
    std::cerr << "trustfly-trust: " << e.what() << "\n";
    return 1;
  } catch (const ConfigError& e) {
    std::cerr << "trustfly-trust: config error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "trustfly-trust: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace trustfly::trust
