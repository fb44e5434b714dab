#include "trustfly/operator/pilot_profile.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "trustfly/common/config.hpp"
#include "trustfly/common/prng.hpp"

namespace trustfly::op {

namespace {

double round4(double v) { return std::round(v * 1e4) / 1e4; }

double uniform4(Prng* rng, double lo, double hi) { return round4(rng->uniform(lo, hi)); }

double gaussian4(Prng* rng, double mean, double stddev, double lo, double hi) {
  return round4(std::clamp(rng->gaussian(mean, stddev), lo, hi));
}

// One table drives the writer and the loader, so they cannot disagree on keys or ranges.
// Ranges are the loader's validation bounds (wider than the generator's draws, so hand-made
// profiles are possible, but physically sensible).
struct Field {
  const char* key;
  double PilotProfile::*scalar;
  double min;
  double max;
};

const Field kFields[] = {
    {"reaction_time_s", &PilotProfile::reaction_time_s, 0.05, 2.0},
    {"cruise_speed_mps", &PilotProfile::cruise_speed_mps, 0.1, 2.0},
    {"cautious_speed_mps", &PilotProfile::cautious_speed_mps, 0.0, 2.0},
    {"heading_tolerance_rad", &PilotProfile::heading_tolerance_rad, 0.01, 1.0},
    {"turn_gain_per_s", &PilotProfile::turn_gain_per_s, 0.1, 10.0},
    {"turn_lead_s", &PilotProfile::turn_lead_s, 0.0, 3.0},
    {"clearance_tolerance_m", &PilotProfile::clearance_tolerance_m, 0.0, 5.0},
    {"time_to_contact_tolerance_s", &PilotProfile::time_to_contact_tolerance_s, 0.0, 10.0},
    {"stall_window_s", &PilotProfile::stall_window_s, 0.5, 30.0},
    {"stall_progress_fraction", &PilotProfile::stall_progress_fraction, 0.0, 1.0},
    {"altitude_target_m", &PilotProfile::altitude_target_m, 0.3, 2.7},
    {"altitude_tolerance_m", &PilotProfile::altitude_tolerance_m, 0.01, 2.0},
    {"tree_noise_per_m", &PilotProfile::tree_noise_per_m, 0.0, 0.5},
    {"heading_noise_rad", &PilotProfile::heading_noise_rad, 0.0, 0.5},
    {"stick_noise_fraction", &PilotProfile::stick_noise_fraction, 0.0, 0.5},
};

struct DeadBandField {
  const char* key;
  double StickDeadBand::*scalar;
};
const DeadBandField kDeadBandFields[] = {
    {"forward_mps", &StickDeadBand::forward_mps},
    {"yaw_rate_radps", &StickDeadBand::yaw_rate_radps},
    {"vertical_mps", &StickDeadBand::vertical_mps},
};

struct TrustField {
  const char* key;
  double PilotTrustParams::*scalar;
  double min;
  double max;
};
// Keys follow trustfly::trust's `human.*` names where they exist.
const TrustField kTrustFields[] = {
    {"trust_initial", &PilotTrustParams::initial_trust, 0.0, 10.0},
    {"performance_factor", &PilotTrustParams::alpha_p, 0.0, 10.0},
    {"rate_increase", &PilotTrustParams::alpha_plus, 0.0, 1.0},
    {"rate_decrease", &PilotTrustParams::alpha_minus, 0.0, 1.0},
};

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.4f", v);
  return text;
}

}  // namespace

std::vector<PilotProfile> generatePilotProfiles(int count, std::uint64_t generator_seed) {
  std::vector<PilotProfile> profiles;
  for (int i = 1; i <= count; ++i) {
    Prng rng(hashMix(generator_seed, static_cast<std::uint64_t>(i)));
    PilotProfile p;
    p.id = i;
    p.seed = static_cast<int>(rng.next() >> 34);  // 30 bits: fits an int in YAML
    p.reaction_time_s = uniform4(&rng, 0.2, 0.5);
    p.cruise_speed_mps = uniform4(&rng, 1.7, 2.0);
    p.cautious_speed_mps = uniform4(&rng, 0.6, 1.0);
    p.heading_tolerance_rad = uniform4(&rng, 0.08, 0.2);
    p.turn_gain_per_s = uniform4(&rng, 0.8, 1.6);
    p.turn_lead_s = uniform4(&rng, 0.2, 0.6);
    p.clearance_tolerance_m = uniform4(&rng, 0.5, 0.9);
    p.time_to_contact_tolerance_s = uniform4(&rng, 1.3, 2.2);
    p.stall_window_s = uniform4(&rng, 2.5, 4.0);
    p.stall_progress_fraction = uniform4(&rng, 0.3, 0.5);
    p.altitude_target_m = uniform4(&rng, 0.9, 1.2);
    p.altitude_tolerance_m = uniform4(&rng, 0.25, 0.4);
    p.tree_noise_per_m = uniform4(&rng, 0.02, 0.06);
    p.heading_noise_rad = uniform4(&rng, 0.01, 0.03);
    p.stick_noise_fraction = uniform4(&rng, 0.03, 0.08);
    p.dead_band.forward_mps = uniform4(&rng, 0.08, 0.15);
    p.dead_band.yaw_rate_radps = uniform4(&rng, 0.04, 0.08);
    p.dead_band.vertical_mps = uniform4(&rng, 0.05, 0.1);
    // Around the paper's Table 2 (alpha_h^C = 0.5, alpha_h^P = 0.92, alpha_h^+ = 0.09,
    // alpha_h^- = 0.42), truncated to keep each pilot plausible.
    p.trust.initial_trust = gaussian4(&rng, 0.5, 0.05, 0.35, 0.65);
    p.trust.alpha_p = gaussian4(&rng, 0.92, 0.03, 0.85, 0.99);
    p.trust.alpha_plus = gaussian4(&rng, 0.09, 0.015, 0.05, 0.13);
    p.trust.alpha_minus = gaussian4(&rng, 0.42, 0.05, 0.3, 0.55);
    profiles.push_back(p);
  }
  return profiles;
}

std::string pilotProfilesToYaml(const std::vector<PilotProfile>& profiles,
                                std::uint64_t generator_seed) {
  std::ostringstream out;
  out << "# Synthetic pilot profiles (SPEC 4). GENERATED: do not edit by hand.\n"
      << "# Regenerate with: trustfly-pilot-profiles > services/operator/config/pilots.yaml\n"
      << "# (generatePilotProfiles(" << profiles.size() << ", " << generator_seed
      << ")); a unit test checks this file equals the generator's output.\n"
      << "# Units are in the key names. trust.* are the pilot's own MPD parameters (eqs. 5-8, 19)\n"
      << "# drawn around Table 2: trust_initial = alpha_h^C, performance_factor = alpha_h^P,\n"
      << "# rate_increase = alpha_h^+, rate_decrease = alpha_h^-.\n"
      << "generator_seed: " << generator_seed << "\n"
      << "pilots:\n";
  for (const PilotProfile& p : profiles) {
    out << "  - id: " << p.id << "\n"
        << "    seed: " << p.seed << "\n";
    for (const Field& f : kFields) {
      out << "    " << f.key << ": " << number(p.*(f.scalar)) << "\n";
    }
    out << "    dead_band:\n";
    for (const DeadBandField& f : kDeadBandFields) {
      out << "      " << f.key << ": " << number(p.dead_band.*(f.scalar)) << "\n";
    }
    out << "    trust:\n";
    for (const TrustField& f : kTrustFields) {
      out << "      " << f.key << ": " << number(p.trust.*(f.scalar)) << "\n";
    }
  }
  return out.str();
}

namespace {

std::vector<PilotProfile> parseRoot(const YAML::Node& root) {
  ConfigReader reader(root, "");
  double generator_seed = 0.0;
  reader.read("generator_seed", &generator_seed, 0.0);
  if (!reader.has("pilots") || !root["pilots"].IsSequence() || root["pilots"].size() == 0) {
    throw ConfigError("pilots: required non-empty list of pilot profiles");
  }
  std::vector<PilotProfile> profiles;
  std::set<int> ids;
  const YAML::Node list = root["pilots"];
  for (std::size_t i = 0; i < list.size(); ++i) {
    ConfigReader r(list[i], "pilots[" + std::to_string(i) + "]");
    PilotProfile p;
    r.require("id", &p.id, 1, 1000);
    r.require("seed", &p.seed, 0);
    for (const Field& f : kFields) {
      r.require(f.key, &(p.*(f.scalar)), f.min, f.max);
    }
    ConfigReader db = r.child("dead_band");
    for (const DeadBandField& f : kDeadBandFields) {
      db.require(f.key, &(p.dead_band.*(f.scalar)), 0.0, 1.0);
    }
    db.finish();
    ConfigReader tr = r.child("trust");
    for (const TrustField& f : kTrustFields) {
      tr.require(f.key, &(p.trust.*(f.scalar)), f.min, f.max);
    }
    tr.finish();
    r.finish();
    if (p.cautious_speed_mps > p.cruise_speed_mps) {
      throw ConfigError(r.fullKey("cautious_speed_mps") + ": must not exceed cruise_speed_mps");
    }
    if (!ids.insert(p.id).second) {
      throw ConfigError(r.fullKey("id") + ": duplicate pilot id " + std::to_string(p.id));
    }
    profiles.push_back(p);
  }
  // The root holds a list, which ConfigReader does not read: check its keys by hand.
  for (const auto& kv : root) {
    if (!kv.first.IsScalar()) {
      throw ConfigError("<root>: a key is a list or a map, not a name");
    }
    const std::string key = kv.first.as<std::string>();
    if (key != "generator_seed" && key != "pilots") {
      throw ConfigError("unknown config key(s): " + key);
    }
  }
  std::sort(profiles.begin(), profiles.end(),
            [](const PilotProfile& a, const PilotProfile& b) { return a.id < b.id; });
  return profiles;
}

}  // namespace

std::vector<PilotProfile> loadPilotProfiles(const std::string& path) {
  return parseRoot(loadYamlFile(path));
}

std::vector<PilotProfile> parsePilotProfiles(const std::string& yaml_text) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(std::string("pilot profiles: YAML syntax error: ") + e.what());
  }
  return parseRoot(root);
}

bool operator==(const PilotProfile& a, const PilotProfile& b) {
  if (a.id != b.id || a.seed != b.seed) return false;
  for (const Field& f : kFields) {
    if (a.*(f.scalar) != b.*(f.scalar)) return false;
  }
  for (const DeadBandField& f : kDeadBandFields) {
    if (a.dead_band.*(f.scalar) != b.dead_band.*(f.scalar)) return false;
  }
  for (const TrustField& f : kTrustFields) {
    if (a.trust.*(f.scalar) != b.trust.*(f.scalar)) return false;
  }
  return true;
}

}  // namespace trustfly::op
