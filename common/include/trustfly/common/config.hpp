// Strict YAML config reading shared by every component's loader. Missing keys, unknown keys,
// wrong types and out-of-range values throw ConfigError with the full key path, e.g.
//   "trust.safety.gamma_s: value -1 is out of range [0, inf)".
// Components keep their own Config structs (defaults in the header, units in field names) and
// one loader function each that uses ConfigReader.
#pragma once

#include <yaml-cpp/yaml.h>

#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace trustfly {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Loads a YAML file; throws ConfigError naming the file on I/O or syntax errors.
YAML::Node loadYamlFile(const std::string& path);

class ConfigReader {
 public:
  // `path` is the dotted prefix used in messages ("" for the document root). A null node
  // behaves as an empty map (every key takes its default).
  ConfigReader(const YAML::Node& node, std::string path);

  // Optional key: keeps *value (the default) when absent. Range checks are inclusive.
  void read(const std::string& key, double* value,
            double min = -std::numeric_limits<double>::infinity(),
            double max = std::numeric_limits<double>::infinity());
  void read(const std::string& key, int* value, int min = std::numeric_limits<int>::min(),
            int max = std::numeric_limits<int>::max());
  void read(const std::string& key, bool* value);
  void read(const std::string& key, std::string* value);
  // Optional string restricted to `allowed`.
  void readChoice(const std::string& key, std::string* value,
                  const std::vector<std::string>& allowed);
  void read(const std::string& key, std::vector<double>* value);

  // Required variants: throw when absent.
  template <typename T, typename... Args>
  void require(const std::string& key, T* value, Args... args) {
    if (!has(key)) {
      throw ConfigError(fullKey(key) + ": required key is missing");
    }
    read(key, value, args...);
  }

  bool has(const std::string& key) const;
  // Sub-section reader (absent section -> empty map, so defaults apply).
  ConfigReader child(const std::string& key);
  const YAML::Node& node() const { return node_; }
  std::string fullKey(const std::string& key) const;

  // Throws ConfigError naming every key of this section that no read() consumed. Call last.
  void finish() const;

 private:
  YAML::Node scalar(const std::string& key);

  YAML::Node node_;
  std::string path_;
  std::set<std::string> used_;
};

}  // namespace trustfly
