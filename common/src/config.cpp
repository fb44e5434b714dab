#include "trustfly/common/config.hpp"

#include <cmath>
#include <sstream>

namespace trustfly {

YAML::Node loadYamlFile(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open config file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": YAML syntax error: " + e.what());
  }
}

ConfigReader::ConfigReader(const YAML::Node& node, std::string path)
    : node_(node), path_(std::move(path)) {
  if (node_ && !node_.IsNull() && !node_.IsMap()) {
    throw ConfigError((path_.empty() ? std::string("<root>") : path_) + ": expected a map");
  }
}

std::string ConfigReader::fullKey(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

bool ConfigReader::has(const std::string& key) const {
  return node_ && node_.IsMap() && node_[key];
}

YAML::Node ConfigReader::scalar(const std::string& key) {
  used_.insert(key);
  YAML::Node value = node_[key];
  if (!value.IsScalar()) {
    throw ConfigError(fullKey(key) + ": expected a scalar value");
  }
  return value;
}

namespace {
std::string bound(double v) {
  if (std::isinf(v)) {
    return v < 0 ? "-inf" : "inf";
  }
  std::ostringstream os;
  os << v;
  return os.str();
}
}  // namespace

void ConfigReader::read(const std::string& key, double* value, double min, double max) {
  if (!has(key)) {
    used_.insert(key);
    return;
  }
  const YAML::Node n = scalar(key);
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    throw ConfigError(fullKey(key) + ": '" + n.Scalar() + "' is not a number");
  }
  if (!std::isfinite(v) || v < min || v > max) {
    throw ConfigError(fullKey(key) + ": value " + n.Scalar() + " is out of range [" +
                      bound(min) + ", " + bound(max) + "]");
  }
  *value = v;
}

void ConfigReader::read(const std::string& key, int* value, int min, int max) {
  if (!has(key)) {
    used_.insert(key);
    return;
  }
  const YAML::Node n = scalar(key);
  long long v = 0;
  try {
    v = n.as<long long>();
  } catch (const YAML::Exception&) {
    throw ConfigError(fullKey(key) + ": '" + n.Scalar() + "' is not an integer");
  }
  if (v < min || v > max) {
    throw ConfigError(fullKey(key) + ": value " + n.Scalar() + " is out of range [" +
                      std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  *value = static_cast<int>(v);
}

void ConfigReader::read(const std::string& key, bool* value) {
  if (!has(key)) {
    used_.insert(key);
    return;
  }
  const YAML::Node n = scalar(key);
  try {
    *value = n.as<bool>();
  } catch (const YAML::Exception&) {
    throw ConfigError(fullKey(key) + ": '" + n.Scalar() + "' is not a boolean");
  }
}

void ConfigReader::read(const std::string& key, std::string* value) {
  if (!has(key)) {
    used_.insert(key);
    return;
  }
  *value = scalar(key).Scalar();
}

void ConfigReader::readChoice(const std::string& key, std::string* value,
                              const std::vector<std::string>& allowed) {
  read(key, value);
  for (const auto& a : allowed) {
    if (*value == a) {
      return;
    }
  }
  std::string list;
  for (const auto& a : allowed) {
    list += (list.empty() ? "" : ", ") + a;
  }
  throw ConfigError(fullKey(key) + ": '" + *value + "' is not one of {" + list + "}");
}

void ConfigReader::read(const std::string& key, std::vector<double>* value) {
  used_.insert(key);
  if (!has(key)) {
    return;
  }
  const YAML::Node n = node_[key];
  if (!n.IsSequence()) {
    throw ConfigError(fullKey(key) + ": expected a list of numbers");
  }
  std::vector<double> out;
  for (size_t i = 0; i < n.size(); ++i) {
    try {
      out.push_back(n[i].as<double>());
    } catch (const YAML::Exception&) {
      throw ConfigError(fullKey(key) + "[" + std::to_string(i) + "]: not a number");
    }
    if (!std::isfinite(out.back())) {
      throw ConfigError(fullKey(key) + "[" + std::to_string(i) + "]: not finite");
    }
  }
  *value = std::move(out);
}

ConfigReader ConfigReader::child(const std::string& key) {
  used_.insert(key);
  return ConfigReader(has(key) ? node_[key] : YAML::Node(), fullKey(key));
}

void ConfigReader::finish() const {
  if (!node_ || !node_.IsMap()) {
    return;
  }
  std::string unknown;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) {
      // A complex key ({[1, 2]: 3}): as<std::string>() would throw YAML::BadConversion
      // (found by tests/fuzz/fuzz_config).
      throw ConfigError((path_.empty() ? std::string("<root>") : path_) +
                        ": a key is a list or a map, not a name");
    }
    const std::string key = kv.first.as<std::string>();
    if (used_.count(key) == 0) {
      unknown += (unknown.empty() ? "" : ", ") + fullKey(key);
    }
  }
  if (!unknown.empty()) {
    throw ConfigError("unknown config key(s): " + unknown);
  }
}

}  // namespace trustfly
