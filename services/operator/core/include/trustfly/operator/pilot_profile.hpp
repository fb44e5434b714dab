// The 15 synthetic pilot profiles (SPEC 4). They are generated deterministically
// from one seed, rounded to 4 decimals so the YAML file (services/operator/config/pilots.yaml)
// holds them exactly, and loaded back with validation. The ranges below are the model's design:
// a novice FPV pilot (paper sec. 6.1: 15 students, no drone experience, 5 min familiarisation).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "trustfly/operator/stick_command.hpp"

namespace trustfly::op {

// The pilot's own MPD trust parameters (eqs. 5-8, 19), drawn around Table 2.
struct PilotTrustParams {
  double initial_trust{0.5};  // alpha_h^C, T(0)
  double alpha_p{0.92};       // alpha_h^P
  double alpha_plus{0.09};    // alpha_h^+
  double alpha_minus{0.42};   // alpha_h^-
};

struct PilotProfile {
  int id{1};
  int seed{1};                         // the pilot's own PRNG seed (perception and stick noise)
  double reaction_time_s{0.3};         // delay between what happens and what the pilot acts on
  double cruise_speed_mps{2.0};        // forward stick when the way looks clear
  double cautious_speed_mps{0.8};      // forward stick while it perceives collision risk
  double heading_tolerance_rad{0.12};  // accepted |intent - heading| before it re-deflects
  double turn_gain_per_s{1.0};         // yaw stick per heading error: omega = gain * error
  double turn_lead_s{0.4};             // how early it releases a turn (misjudged -> overshoot)
  double clearance_tolerance_m{0.7};   // perceived trunk-surface clearance that feels unsafe
  double time_to_contact_tolerance_s{1.6};
  double stall_window_s{3.0};           // progress is judged over this window
  double stall_progress_fraction{0.4};  // stall: x progress < fraction * cruise * window
  double altitude_target_m{1.0};
  double altitude_tolerance_m{0.3};
  double tree_noise_per_m{0.04};      // std of perceived tree position error per metre of range
  double heading_noise_rad{0.02};     // std of the perceived own heading, per observation
  double stick_noise_fraction{0.05};  // relative std of a new deflection
  StickDeadBand dead_band;
  PilotTrustParams trust;
};

constexpr std::uint64_t kDefaultPilotGeneratorSeed = 20250876;  // Machines 13, 876 (2025)
constexpr int kDefaultPilotCount = 15;

// Deterministic: the same (count, generator_seed) always gives the same profiles, values rounded
// to 4 decimals.
std::vector<PilotProfile> generatePilotProfiles(
    int count = kDefaultPilotCount, std::uint64_t generator_seed = kDefaultPilotGeneratorSeed);

// The YAML document written to services/operator/config/pilots.yaml.
std::string pilotProfilesToYaml(const std::vector<PilotProfile>& profiles,
                                std::uint64_t generator_seed = kDefaultPilotGeneratorSeed);

// Loads and validates a profiles file (unknown, missing and out-of-range keys throw ConfigError
// naming the key; ids must be 1..N, unique). Throws ConfigError on failure.
std::vector<PilotProfile> loadPilotProfiles(const std::string& path);
std::vector<PilotProfile> parsePilotProfiles(const std::string& yaml_text);

bool operator==(const PilotProfile& a, const PilotProfile& b);

}  // namespace trustfly::op
