// YAML loader of the planner config (the only planner file that sees yaml-cpp). Unknown,
// missing-required and out-of-range keys throw trustfly::ConfigError naming the key, e.g.
//   "planner.trust_weights.obstacle_weight_gain: must exceed time_weight_gain (Lambda_o >
//   Lambda_t)".
#pragma once

#include <trustfly/common/config.hpp>
#include <trustfly/planner/planner.hpp>

#include <string>

namespace trustfly::planner {

// Reads the `planner` section of a YAML file (see services/planner/config/planner.yaml).
PlannerConfig loadPlannerConfig(const std::string& path);
// Reads a node holding the planner keys (the content of the `planner` section).
PlannerConfig plannerConfigFromYaml(const YAML::Node& planner_node);

}  // namespace trustfly::planner
