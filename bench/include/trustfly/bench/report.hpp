// Benchmark reporting shared by every bench executable: percentiles, a Markdown table on stdout
// and a JSON file {"benchmark": name, "metrics": {key: number}, "rows": [...]}.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace trustfly::bench {

inline double nowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Nearest-rank percentile (q in [0, 100]) of a copy of the samples; NaN when empty.
inline double percentile(std::vector<double> samples, double q) {
  if (samples.empty()) {
    return std::nan("");
  }
  std::sort(samples.begin(), samples.end());
  const double rank = std::ceil(q / 100.0 * static_cast<double>(samples.size()));
  const size_t index = static_cast<size_t>(std::clamp(rank, 1.0, double(samples.size()))) - 1;
  return samples[index];
}

inline double median(const std::vector<double>& s) { return percentile(s, 50.0); }

// `--json PATH` from argv, or "" when absent.
inline std::string jsonPathFromArgs(int argc, char** argv) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--json") == 0) {
      return argv[i + 1];
    }
  }
  return "";
}

class Report {
 public:
  explicit Report(std::string name) : name_(std::move(name)) {}

  // Headline and secondary figures (SPEC section 7 keys).
  void metric(const std::string& key, double value) { metrics_[key] = value; }

  // One table row: column -> cell text. Columns print in first-seen order.
  void row(const std::vector<std::pair<std::string, std::string>>& cells) {
    for (const auto& c : cells) {
      if (std::find(columns_.begin(), columns_.end(), c.first) == columns_.end()) {
        columns_.push_back(c.first);
      }
    }
    rows_.push_back(cells);
  }

  static std::string fmt(double v, int precision = 3) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", precision, v);
    return buf;
  }

  void print() const {
    std::printf("\n### benchmark: %s\n\n", name_.c_str());
    if (!rows_.empty()) {
      std::string header = "|", rule = "|";
      for (const auto& c : columns_) {
        header += " " + c + " |";
        rule += "---|";
      }
      std::printf("%s\n%s\n", header.c_str(), rule.c_str());
      for (const auto& r : rows_) {
        std::string line = "|";
        for (const auto& c : columns_) {
          line += " " + cell(r, c) + " |";
        }
        std::printf("%s\n", line.c_str());
      }
      std::printf("\n");
    }
    std::printf("| headline | value |\n|---|---|\n");
    for (const auto& [k, v] : metrics_) {
      std::printf("| %s | %.6g |\n", k.c_str(), v);
    }
    std::fflush(stdout);
  }

  void writeJson(const std::string& path) const {
    if (path.empty()) {
      return;
    }
    std::ofstream out(path);
    if (!out) {
      throw std::runtime_error("cannot write benchmark JSON to " + path);
    }
    out << "{\n  \"benchmark\": \"" << name_ << "\",\n  \"metrics\": {";
    bool first = true;
    for (const auto& [k, v] : metrics_) {
      out << (first ? "\n" : ",\n") << "    \"" << k << "\": " << number(v);
      first = false;
    }
    out << "\n  },\n  \"rows\": [";
    for (size_t i = 0; i < rows_.size(); ++i) {
      out << (i ? ",\n" : "\n") << "    {";
      for (size_t j = 0; j < rows_[i].size(); ++j) {
        out << (j ? ", " : "") << "\"" << rows_[i][j].first << "\": \"" << rows_[i][j].second
            << "\"";
      }
      out << "}";
    }
    out << "\n  ]\n}\n";
  }

  // print() then writeJson(jsonPathFromArgs(...)).
  int finish(int argc, char** argv) const {
    print();
    writeJson(jsonPathFromArgs(argc, argv));
    return 0;
  }

 private:
  static std::string number(double v) {
    if (!std::isfinite(v)) {
      return "null";
    }
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
  }
  static std::string cell(const std::vector<std::pair<std::string, std::string>>& r,
                          const std::string& c) {
    for (const auto& kv : r) {
      if (kv.first == c) return kv.second;
    }
    return "";
  }

  std::string name_;
  std::map<std::string, double> metrics_;
  std::vector<std::string> columns_;
  std::vector<std::vector<std::pair<std::string, std::string>>> rows_;
};

}  // namespace trustfly::bench
