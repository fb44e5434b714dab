#include "trustfly/mission/mission.hpp"

#include "trustfly/common/config.hpp"
#include "trustfly/common/wire_time.hpp"
#include "trustfly/simulator/forest_generator.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace trustfly::mission {

LoopConfig loadLoopConfig(const std::string& path) {
  const YAML::Node root = loadYamlFile(path);
  ConfigReader top(root, "");
  ConfigReader r = top.child("mission");
  LoopConfig c;
  r.read("state_period_s", &c.state_period_s, 1e-3, 0.1);
  r.read("cycle_every_states", &c.cycle_every_states, 1, 100);
  r.read("timeout_s", &c.timeout_s, 1.0, 3600.0);
  r.read("replan_latency_s", &c.planner_stage.replan_latency_s, 0.0, 0.5);
  r.read("max_esdf_age_s", &c.planner_stage.max_esdf_age_s, 0.01, 5.0);
  r.finish();
  top.finish();
  return c;
}

MissionConfigs loadMissionConfigs(const std::string& root) {
  MissionConfigs c;
  c.simulator = simulator::loadSimulatorConfig(root + "/simulator/config/simulator.yaml");
  c.perception = perception::loadPerceptionConfigFile(root + "/services/perception/config/perception.yaml");
  c.trust = trust::loadTrustConfigFile(root + "/services/trust/config/trust.yaml");
  c.planner = planner::loadPlannerConfig(root + "/services/planner/config/planner.yaml");
  c.pilots = op::loadPilotProfiles(root + "/services/operator/config/pilots.yaml");
  c.loop = loadLoopConfig(root + "/services/mission/config/mission.yaml");
  return c;
}

std::vector<ScriptedCommand> loadCommandScript(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::invalid_argument(path + ": cannot read the command script");
  }
  std::vector<ScriptedCommand> script;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#' ||
        std::isalpha(static_cast<unsigned char>(line[first])) != 0) {
      continue;  // blank, comment or header line
    }
    std::istringstream fields(line);
    ScriptedCommand c;
    char comma1 = 0, comma2 = 0, comma3 = 0;
    fields >> c.t_s >> comma1 >> c.forward_mps >> comma2 >> c.yaw_rate_radps >> comma3 >>
        c.vertical_mps;
    bool parsed = !fields.fail();
    bool finite_heading = true;
    char comma4 = 0;
    if (parsed && (fields >> comma4)) {
      fields >> c.heading_rad;
      parsed = comma4 == ',' && !fields.fail();
      finite_heading = std::isfinite(c.heading_rad);
    }
    std::string rest;
    fields.clear();
    fields >> rest;
    const bool finite = std::isfinite(c.t_s) && std::isfinite(c.forward_mps) &&
                        std::isfinite(c.yaw_rate_radps) && std::isfinite(c.vertical_mps) &&
                        finite_heading;
    if (!parsed || comma1 != ',' || comma2 != ',' || comma3 != ',' || !rest.empty() || !finite) {
      throw std::invalid_argument(path + ":" + std::to_string(line_no) +
                                  ": expected t_s,forward_mps,yaw_rate_radps,vertical_mps"
                                  "[,heading_rad] (finite numbers)");
    }
    if (!script.empty() && !(c.t_s > script.back().t_s)) {
      throw std::invalid_argument(path + ":" + std::to_string(line_no) +
                                  ": times must increase strictly");
    }
    script.push_back(c);
  }
  if (script.empty()) {
    throw std::invalid_argument(path + ": the command script has no command");
  }
  return script;
}

ScriptedCommand scriptedStick(const ScriptedCommand& step, double yaw_rad) {
  ScriptedCommand stick = step;
  if (std::isfinite(step.heading_rad) && std::isfinite(yaw_rad)) {
    constexpr double kTwoPi = 6.283185307179586;
    const double error = std::remainder(step.heading_rad - yaw_rad, kTwoPi);
    const double limit = std::abs(step.yaw_rate_radps);
    stick.yaw_rate_radps = std::clamp(kScriptHeadingGainPerS * error, -limit, limit);
  }
  return stick;
}

planner::PlannerMode parseMethod(const std::string& method) {
  if (method == "trust-aware") return planner::PlannerMode::kTrustAware;
  if (method == "trust-unaware") return planner::PlannerMode::kTrustUnaware;
  throw std::invalid_argument("method '" + method + "' is not one of {trust-aware, trust-unaware}");
}

VehicleStateSample vehicleStateOf(const simulator::Simulator& sim, std::uint64_t sequence) {
  const simulator::SimulatorState s = sim.state();
  VehicleStateSample v;
  v.time_s = s.time_s;
  v.sequence = sequence;
  v.position_W = s.position_W;
  v.velocity_W = s.velocity_W;
  v.acceleration_W = s.acceleration_W;
  v.attitude_WB = s.attitude_WB;
  v.body_rates_B = s.body_rates_B;
  v.yaw_rad = yawOf(s.attitude_WB);
  v.collision_count = static_cast<std::uint32_t>(sim.collisionCount());
  v.failsafe_hover = sim.followerMode() != simulator::FollowerMode::kTracking;
  return v;
}

MissionResult runBatchMission(const MissionSetup& setup, const MissionConfigs& configs) {
  if (setup.id.pilot < 1 || setup.id.pilot > static_cast<int>(configs.pilots.size())) {
    throw std::invalid_argument("pilot " + std::to_string(setup.id.pilot) + " is not in 1.." +
                                std::to_string(configs.pilots.size()));
  }
  MissionResult result;
  result.world = simulator::generateForest(simulator::parseDensity(setup.id.forest), setup.id.seed);
  const LoopConfig& loop = configs.loop;

  simulator::Simulator sim(configs.simulator, result.world);
  sim.setTrackMinClearance(true);
  // The global map (the OctoMap the service saves as map.bt) is write-only for the ESDF: batch
  // writes no map.bt, so it keeps none (the ESDF is the same, bit for bit; ~4 % of a flight).
  perception::LocalMapper::Config local_map = configs.perception.local_map;
  local_map.global_map.enabled = false;
  PerceptionStage perception(local_map);
  std::vector<float> esdf(perception::kLocalEsdfCapacityFloats);
  EsdfMeta meta;
  EsdfView view;
  bool have_esdf = false;
  TrustEstimator trust(configs.trust);
  planner::PlannerConfig planner_config = configs.planner;
  planner_config.mode = parseMethod(setup.id.method);
  PlannerStage planner(planner_config, loop.planner_stage, configs.trust);
  op::PilotConfig pilot_config = configs.pilot;
  pilot_config.style = op::parsePilotStyle(setup.id.pilot_style);
  pilot_config.trust_coupling = setup.id.pilot_trust_coupling;
  op::SyntheticPilot pilot(configs.pilots[static_cast<size_t>(setup.id.pilot - 1)], result.world,
                           setup.id.seed, pilot_config);
  MetricsRecorder recorder(setup.goal_x_m > 0.0 ? setup.goal_x_m : result.world.length_m);
  if (planner_config.mode == planner::PlannerMode::kTrustAware) {
    recorder.setLambdaObstacleSpan(planner_config.trust_weights.obstacle_weight_gain);
  }
  const bool pinned = std::isfinite(setup.trust_pin);
  std::size_t script_step = 0;  // next script command to take
  simulator::DepthFrame frame;

  const int steps_per_state =
      std::max(1, static_cast<int>(std::lround(loop.state_period_s / sim.stepSize())));
  std::string error;
  for (std::uint64_t n = 0;; ++n) {
    // The stages see the state as the services read it off the wire (its stamp split into
    // seconds + nanoseconds); the metrics see the sim's own time, as the sim service records it.
    const VehicleStateSample truth = vehicleStateOf(sim, n);
    VehicleStateSample state = truth;
    state.time_s = wireTime(truth.time_s);
    const bool done = recorder.onState(truth.time_s, truth.position_W);
    recorder.onClearance(sim.clearance());
    recorder.onCollisions(sim.collisionCount());
    if (done || truth.time_s >= loop.timeout_s || !sim.ok()) {
      break;
    }
    if (n % static_cast<std::uint64_t>(loop.cycle_every_states) == 0) {
      // The data flow of one 20 Hz cycle, in the order the services see it (docs/loop.md):
      // cloud -> ESDF -> trust sample; pilot; planner -> trajectory to the simulator.
      sim.captureDepth(&frame);
      const double cloud_stamp_s = wireTime(frame.time_s);
      if (perception.integrate(cloud_stamp_s, frame.position_W,
                               frame.points_W.empty() ? nullptr : frame.points_W.front().data(),
                               frame.points_W.size(), frame.position_W, &error) &&
          perception.computeEsdf(cloud_stamp_s, n, esdf.data(), esdf.size(), &meta)) {
        have_esdf = view.reset(esdf.data(), meta.size, meta.origin_W, meta.resolution_m);
      }
      const TrustSnapshot& estimate =
          trust.sample(state.time_s, n, state, have_esdf ? &view : nullptr);
      recorder.onTrust(estimate.trust);
      TrustSnapshot pinned_trust;
      if (pinned) {
        pinned_trust = estimate;
        pinned_trust.trust = setup.trust_pin;
      }
      const TrustSnapshot& t = pinned ? pinned_trust : estimate;

      op::StickCommand stick;
      std::uint64_t inputs = 0;
      double pilot_trust = std::numeric_limits<double>::quiet_NaN();
      if (setup.script.empty()) {
        op::VehicleObservation obs;
        obs.stamp_s = state.time_s;
        obs.position_W = state.position_W;
        obs.velocity_W = state.velocity_W;
        obs.yaw_rad = state.yaw_rad;
        stick = pilot.update(state.time_s, obs);
        inputs = pilot.inputCount();
        pilot_trust = pilot.trust();
        recorder.onPilotTrust(pilot_trust);
      } else {
        while (script_step < setup.script.size() &&
               setup.script[script_step].t_s <= state.time_s + 1e-9) {
          ++script_step;
        }
        if (script_step > 0) {
          const ScriptedCommand c = scriptedStick(setup.script[script_step - 1], state.yaw_rad);
          stick.forward_mps = c.forward_mps;
          stick.yaw_rate_radps = c.yaw_rate_radps;
          stick.vertical_mps = c.vertical_mps;
        }
        inputs = script_step;
      }
      recorder.onInputs(inputs);

      planner::UnicycleCommand command;
      command.forward_velocity_mps = stick.forward_mps;
      command.yaw_rate_radps = stick.yaw_rate_radps;
      command.vertical_velocity_mps = stick.vertical_mps;
      const CycleOutput& out = planner.cycle(state.time_s, state, have_esdf ? &view : nullptr,
                                             meta.stamp_s, command, t);
      recorder.onPlannerCycle(out.status.total_ms, static_cast<int>(out.result));
      const CycleDiagnostics diagnostics =
          cycleDiagnostics(estimate, out, sim.clearance());
      recorder.onDiagnostics(diagnostics);
      if (out.has_trajectory) {
        sim.setTrajectory(out.trajectory, &error);
      }
      sim.setOperatorYawRate(command.yaw_rate_radps);  // as the sim service takes it off the status
      if (setup.keep_timeline) {
        TimelineRow row;
        row.t_s = truth.time_s;
        row.position_W = state.position_W;
        row.velocity_W = state.velocity_W;
        row.yaw_rad = state.yaw_rad;
        row.command = {stick.forward_mps, stick.yaw_rate_radps, stick.vertical_mps};
        row.input_count = inputs;
        row.trust = estimate.trust;
        row.pilot_trust = pilot_trust;
        row.lambda_t = out.status.lambda_time;
        row.lambda_o = out.status.lambda_obstacle;
        row.planner_ms = out.status.total_ms;
        row.clearance_m = sim.clearance();
        row.collisions = sim.collisionCount();
        row.failsafe = state.failsafe_hover;
        setRowDiagnostics(diagnostics, &row);
        recorder.addRow(row);
      }
    }
    for (int s = 0; s < steps_per_state; ++s) {
      sim.step();
      recorder.onPhysicsStep(sim.stepSize(), sim.lastReference().jerk_W);
    }
  }
  recorder.onCollisions(sim.collisionCount());
  result.metrics = recorder.finish(setup.id);
  result.timeline = recorder.rows();
  return result;
}

}  // namespace trustfly::mission
