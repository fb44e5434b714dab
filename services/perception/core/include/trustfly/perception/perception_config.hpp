// Perception service configuration: the one loader (strict, keys with units) for
// services/perception/config/perception.yaml. Layout: a root section `perception` with the node's
// timing keys, `local_map` (LocalMapper::Config) and `global_map` (GlobalMap::Config).
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

#include "trustfly/perception/local_mapper.hpp"

namespace trustfly::perception {

struct PerceptionConfig {
  double esdf_period_s{0.05};              // LocalEsdf publication period (sim time)
  double occupancy_display_period_s{0.5};  // occupied-voxel PointCloud2 period
  std::string octomap_save_path{"trustfly_map.bt"};
  bool save_octomap_on_exit{true};
  LocalMapper::Config local_map;
};

// Throws trustfly::ConfigError naming the key (unknown, wrong type, out of range, inconsistent).
PerceptionConfig loadPerceptionConfig(const YAML::Node& root);
PerceptionConfig loadPerceptionConfigFile(const std::string& path);

}  // namespace trustfly::perception
