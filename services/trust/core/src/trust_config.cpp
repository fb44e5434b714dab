// Loader for TrustConfig: the only file of the trust core that touches YAML.
#include <cmath>
#include <sstream>

#include "trustfly/trust/trust_model.hpp"

namespace trustfly::trust {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void check(bool ok, const std::string& key, const std::string& what) {
  if (!ok) {
    throw ConfigError("trust." + key + ": " + what);
  }
}

template <typename T>
std::string str(T v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// Strictly-positive lower bounds are expressed as 1e-9, since
// ConfigReader's ranges are inclusive.
constexpr double kTiny = 1e-9;

// "a.b.c=value" -> root[a][b][c] = "value" (kept as a string scalar; ConfigReader converts and
// range-checks it like any YAML scalar, and finish() rejects unknown keys).
void applyOverride(YAML::Node root, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("--set '" + assignment + "': expected key=value");
  }
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string part; std::getline(ss, part, '.');) {
    if (part.empty()) {
      throw ConfigError("--set '" + assignment + "': empty key component");
    }
    parts.push_back(part);
  }
  YAML::Node node = root;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    if (!node[parts[i]] || !node[parts[i]].IsMap()) {
      node[parts[i]] = YAML::Node(YAML::NodeType::Map);
    }
    YAML::Node child = node[parts[i]];
    node.reset(child);  // rebind (operator= would copy content)
  }
  node[parts.back()] = value;
}

}  // namespace

void validateTrustConfig(const TrustConfig& c) {
  check(std::isfinite(c.sample_period_s) && c.sample_period_s > 0 && c.sample_period_s <= 10,
        "sampling.sample_period_s", "value " + str(c.sample_period_s) + " is out of range (0, 10]");
  check(c.window_samples >= 1 && c.window_samples <= kMaxWindowSamples, "sampling.window_samples",
        "value " + str(c.window_samples) + " is out of range [1, " + str(kMaxWindowSamples) + "]");
  check(c.ewma_decay > 0 && c.ewma_decay <= 1, "sampling.ewma_decay",
        "value " + str(c.ewma_decay) + " is out of range (0, 1]");
  check(c.weight_safety >= 0 && c.weight_safety <= 1, "performance.weight_safety",
        "value " + str(c.weight_safety) + " is out of range [0, 1]");
  check(c.weight_visibility >= 0 && c.weight_visibility <= 1, "performance.weight_visibility",
        "value " + str(c.weight_visibility) + " is out of range [0, 1]");
  check(std::abs(c.weight_safety + c.weight_visibility - 1.0) <= 1e-9,
        "performance.weight_visibility",
        "weight_safety + weight_visibility must be 1 (eq. (17)), got " +
            str(c.weight_safety + c.weight_visibility));
  check(std::isfinite(c.safety_gamma_s2pm) && c.safety_gamma_s2pm >= 0, "safety.gamma_s2pm",
        "value " + str(c.safety_gamma_s2pm) + " is out of range [0, inf)");
  check(c.safety_min_distance_m > 0 && c.safety_min_distance_m <= 10, "safety.min_distance_m",
        "value " + str(c.safety_min_distance_m) + " is out of range (0, 10]");
  check(c.visibility_spheres >= 1 && c.visibility_spheres <= kMaxVisibilitySpheres,
        "visibility.spheres",
        "value " + str(c.visibility_spheres) + " is out of range [1, " +
            str(kMaxVisibilitySpheres) + "]");
  check(c.visibility_rho > 0 && c.visibility_rho <= 10, "visibility.rho",
        "value " + str(c.visibility_rho) + " is out of range (0, 10]");
  check(c.visibility_range_m > 0 && c.visibility_range_m <= 100, "visibility.range_m",
        "value " + str(c.visibility_range_m) + " is out of range (0, 100]");
  check(c.capability_initial > 0 && c.capability_initial <= 10, "capability.initial",
        "value " + str(c.capability_initial) + " is out of range (0, 10]");
  check(c.capability_rate >= 0 && c.capability_rate <= 1, "capability.rate",
        "value " + str(c.capability_rate) + " is out of range [0, 1]");
  check(c.trust_initial >= 0 && c.trust_initial <= 10, "human.trust_initial",
        "value " + str(c.trust_initial) + " is out of range [0, 10]");
  check(c.performance_factor >= 0 && c.performance_factor <= 10, "human.performance_factor",
        "value " + str(c.performance_factor) + " is out of range [0, 10]");
  check(c.rate_increase >= 0 && c.rate_increase <= 1, "human.rate_increase",
        "value " + str(c.rate_increase) + " is out of range [0, 1]");
  check(c.rate_decrease >= 0 && c.rate_decrease <= 1, "human.rate_decrease",
        "value " + str(c.rate_decrease) + " is out of range [0, 1]");
  check(c.dead_band >= 0 && c.dead_band <= 1, "human.dead_band",
        "value " + str(c.dead_band) + " is out of range [0, 1]");
}

TrustConfig loadTrustConfig(ConfigReader& reader) {
  TrustConfig c;
  {
    ConfigReader r = reader.child("sampling");
    r.read("sample_period_s", &c.sample_period_s, kTiny, 10.0);
    r.read("window_samples", &c.window_samples, 1, kMaxWindowSamples);
    r.read("ewma_decay", &c.ewma_decay, kTiny, 1.0);
    r.finish();
  }
  {
    ConfigReader r = reader.child("performance");
    r.read("weight_safety", &c.weight_safety, 0.0, 1.0);
    r.read("weight_visibility", &c.weight_visibility, 0.0, 1.0);
    r.finish();
  }
  {
    ConfigReader r = reader.child("safety");
    r.read("gamma_s2pm", &c.safety_gamma_s2pm, 0.0, kInf);
    r.read("min_distance_m", &c.safety_min_distance_m, kTiny, 10.0);
    std::string mode = "approach_only";
    r.readChoice("approach_mode", &mode, {"approach_only", "literal"});
    c.approach_mode = mode == "literal" ? ApproachMode::kLiteral : ApproachMode::kApproachOnly;
    r.read("zero_in_collision", &c.safety_zero_in_collision);
    r.finish();
  }
  {
    ConfigReader r = reader.child("visibility");
    r.read("spheres", &c.visibility_spheres, 1, kMaxVisibilitySpheres);
    r.read("rho", &c.visibility_rho, kTiny, 10.0);
    r.read("range_m", &c.visibility_range_m, kTiny, 100.0);
    r.finish();
  }
  {
    ConfigReader r = reader.child("capability");
    r.read("initial", &c.capability_initial, kTiny, 10.0);
    r.read("rate", &c.capability_rate, 0.0, 1.0);
    r.finish();
  }
  {
    ConfigReader r = reader.child("human");
    r.read("trust_initial", &c.trust_initial, 0.0, 10.0);
    r.read("performance_factor", &c.performance_factor, 0.0, 10.0);
    r.read("rate_increase", &c.rate_increase, 0.0, 1.0);
    r.read("rate_decrease", &c.rate_decrease, 0.0, 1.0);
    r.read("dead_band", &c.dead_band, 0.0, 1.0);
    r.finish();
  }
  {
    ConfigReader r = reader.child("prediction");
    std::string mode = "fast";
    r.readChoice("mode", &mode, {"fast", "exact"});
    c.prediction = mode == "exact" ? PredictionMode::kExact : PredictionMode::kFast;
    r.finish();
  }
  reader.finish();
  validateTrustConfig(c);  // cross-field checks (ω_S + ω_F = 1)
  return c;
}

namespace {
TrustConfig loadFromTrustNode(YAML::Node trust_node, const std::vector<std::string>& overrides) {
  if (!trust_node || trust_node.IsNull()) {
    trust_node = YAML::Node(YAML::NodeType::Map);
  }
  for (const std::string& assignment : overrides) {
    applyOverride(trust_node, assignment);
  }
  ConfigReader reader(trust_node, "trust");
  return loadTrustConfig(reader);
}
}  // namespace

TrustConfig loadTrustConfigFile(const std::string& path) { return loadTrustConfigFile(path, {}); }

TrustConfig loadTrustConfigFile(const std::string& path,
                                const std::vector<std::string>& overrides) {
  YAML::Node root = loadYamlFile(path);
  if (root && !root.IsNull() && !root.IsMap()) {
    throw ConfigError(path + ": expected a map at the document root");
  }
  YAML::Node trust_node = (root && root.IsMap()) ? root["trust"] : YAML::Node();
  return loadFromTrustNode(trust_node, overrides);
}

TrustConfig trustConfigWithOverrides(const std::vector<std::string>& overrides) {
  return loadFromTrustNode(YAML::Node(YAML::NodeType::Map), overrides);
}

}  // namespace trustfly::trust
