// One mission (SPEC 5): a seeded forest flown by a pilot with one planning method, composed in one
// deterministic process (batch mode). The DDS services run the same stages (stages.hpp) in the same
// order, one process each (docs/loop.md).
#pragma once

#include "trustfly/mission/metrics.hpp"
#include "trustfly/mission/stages.hpp"
#include "trustfly/operator/pilot_profile.hpp"
#include "trustfly/operator/synthetic_pilot.hpp"
#include "trustfly/perception/perception_config.hpp"
#include "trustfly/planner/planner_config.hpp"
#include "trustfly/simulator/simulator.hpp"

#include <limits>
#include <string>
#include <vector>

namespace trustfly::mission {

// Loop timing and limits (services/mission/config/mission.yaml, root key `mission`).
struct LoopConfig {
  double state_period_s{0.01};   // vehicle state / clock tick (100 Hz)
  int cycle_every_states{5};     // sensor frame, ESDF, trust sample, pilot, planner: 20 Hz
  double timeout_s{300.0};       // sim time after which an unfinished mission stops
  PlannerStageConfig planner_stage;
};

struct MissionConfigs {
  simulator::SimulatorConfig simulator;
  perception::PerceptionConfig perception;
  trust::TrustConfig trust;
  planner::PlannerConfig planner;
  std::vector<op::PilotProfile> pilots;
  op::PilotConfig pilot;
  LoopConfig loop;
};

// Loads every component's YAML from the repository's default locations under `root`
// (simulator/config, services/*/config, services/mission/config). Throws ConfigError naming
// the file and key.
MissionConfigs loadMissionConfigs(const std::string& root);
LoopConfig loadLoopConfig(const std::string& path);

// One step of a scripted operator: from t_s on (sim time), this stick is held. With a finite
// heading_rad the yaw rate instead holds that world heading, as an autopilot's heading hold
// does (no perception, no trust, no gap choice): omega = clamp(kScriptHeadingGainPerS *
// wrap(heading - yaw), +-|yaw_rate_radps|). The unicycle frame of eq. 20 is re-based on the
// velocity heading every cycle, so an open-loop stick drifts in heading round trunks.
struct ScriptedCommand {
  double t_s{0.0};
  double forward_mps{0.0};
  double yaw_rate_radps{0.0};
  double vertical_mps{0.0};
  double heading_rad{std::numeric_limits<double>::quiet_NaN()};
};
inline constexpr double kScriptHeadingGainPerS = 1.0;

// The stick a script step gives at vehicle yaw `yaw_rad`.
ScriptedCommand scriptedStick(const ScriptedCommand& step, double yaw_rad);

// Reads a script: CSV lines `t_s,forward_mps,yaw_rate_radps,vertical_mps[,heading_rad]` ('#'
// comments and a header line starting with a letter are skipped), times strictly increasing,
// every value finite. Throws std::invalid_argument naming the file and line otherwise.
std::vector<ScriptedCommand> loadCommandScript(const std::string& path);

struct MissionSetup {
  FlightIdentity id;          // forest density, method, pilot number (1-based), seed, pilot style
  bool keep_timeline{true};   // fill MissionResult::timeline (20 Hz rows)
  double goal_x_m{0.0};       // goal line; 0 = the forest's far end (tests fly shorter missions)
  // Mechanism studies: the planner's trust input held at this value (NaN: the estimate); the
  // trust estimator still runs and is reported.
  double trust_pin{std::numeric_limits<double>::quiet_NaN()};
  // Non-empty: this command sequence replaces the synthetic pilot (no pilot in the loop; the
  // input count is the number of script steps reached).
  std::vector<ScriptedCommand> script;
};

struct MissionResult {
  FlightMetrics metrics;
  std::vector<TimelineRow> timeline;
  ForestWorld world;
};

// "trust-aware" | "trust-unaware" -> planner mode; throws std::invalid_argument otherwise.
planner::PlannerMode parseMethod(const std::string& method);

// Flies one mission in this process; deterministic for the same setup and configs.
MissionResult runBatchMission(const MissionSetup& setup, const MissionConfigs& configs);

// The state the simulator publishes (VehicleState) at tick `sequence`.
VehicleStateSample vehicleStateOf(const simulator::Simulator& sim, std::uint64_t sequence);

}  // namespace trustfly::mission
