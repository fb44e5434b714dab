#include "trustfly/perception/perception_config.hpp"

#include "trustfly/common/config.hpp"

namespace trustfly::perception {

PerceptionConfig loadPerceptionConfig(const YAML::Node& root) {
  PerceptionConfig c;
  ConfigReader top(root, "");
  ConfigReader r = top.child("perception");
  r.read("esdf_period_s", &c.esdf_period_s, 1e-3, 10.0);
  r.read("occupancy_display_period_s", &c.occupancy_display_period_s, 1e-3, 60.0);
  r.read("octomap_save_path", &c.octomap_save_path);
  r.read("save_octomap_on_exit", &c.save_octomap_on_exit);

  LocalMapper::Config& m = c.local_map;
  ConfigReader l = r.child("local_map");
  l.read("size_x_voxels", &m.size_x_voxels, 2, 1024);
  l.read("size_y_voxels", &m.size_y_voxels, 2, 1024);
  l.read("size_z_voxels", &m.size_z_voxels, 2, 1024);
  l.read("resolution_m", &m.resolution_m, 0.01, 2.0);
  l.read("z_min_m", &m.z_min_m, -100.0, 100.0);
  l.read("follow_z", &m.follow_z);
  l.read("max_range_m", &m.max_range_m, 0.1, 100.0);
  l.read("min_range_m", &m.min_range_m, 0.0, 10.0);
  l.read("ray_early_stop_voxels", &m.ray_early_stop_voxels, 0, 1000);
  l.read("dedupe_rays", &m.dedupe_rays);
  l.read("log_odds_hit", &m.log_odds_hit, 1e-3, 10.0);
  l.read("log_odds_miss", &m.log_odds_miss, -10.0, -1e-3);
  l.read("log_odds_min", &m.log_odds_min, -20.0, 0.0);
  l.read("log_odds_max", &m.log_odds_max, 0.0, 20.0);
  l.read("occupied_threshold_log_odds", &m.occupied_threshold_log_odds, -20.0, 20.0);
  l.readChoice("unknown_as", &m.unknown_as, {"free", "occupied"});
  l.read("unknown_near_obstacle_m", &m.unknown_near_obstacle_m, 0.0, 2.0);
  l.read("ground_as_obstacle", &m.ground_as_obstacle);
  l.read("ground_z_m", &m.ground_z_m, -100.0, 100.0);
  l.read("ground_hit_tolerance_m", &m.ground_hit_tolerance_m, 0.0, 1.0);
  l.read("max_distance_m", &m.max_distance_m, 0.01, 1000.0);
  l.read("max_points", &m.max_points, 1, 1 << 22);
  l.readChoice("non_finite_points", &m.non_finite_points, {"reject", "skip"});
  l.finish();
  const std::size_t n = static_cast<std::size_t>(m.size_x_voxels) * m.size_y_voxels *
                        static_cast<std::size_t>(m.size_z_voxels);
  if (n > kLocalEsdfCapacityFloats) {
    throw ConfigError(l.fullKey("size_x_voxels") + ": window of " + std::to_string(n) +
                      " voxels exceeds the LocalEsdf capacity of " +
                      std::to_string(kLocalEsdfCapacityFloats));
  }
  if (!(m.min_range_m < m.max_range_m)) {
    throw ConfigError(l.fullKey("min_range_m") + ": must be below max_range_m");
  }
  if (!(m.log_odds_min < m.occupied_threshold_log_odds &&
        m.occupied_threshold_log_odds < m.log_odds_max)) {
    throw ConfigError(l.fullKey("occupied_threshold_log_odds") +
                      ": must lie strictly between log_odds_min and log_odds_max");
  }

  GlobalMap::Config& g = m.global_map;
  ConfigReader gr = r.child("global_map");
  gr.read("enabled", &g.enabled);
  gr.read("occupied_log_odds", &g.occupied_log_odds, 0.0, 20.0);
  gr.read("free_log_odds", &g.free_log_odds, -20.0, 0.0);
  gr.read("store_free_space", &g.store_free_space);
  gr.read("max_writes_per_cloud", &g.max_writes_per_cloud, 1, 1 << 24);
  gr.read("sweep_voxels_per_cloud", &g.sweep_voxels_per_cloud, 1, 1 << 24);
  gr.finish();
  r.finish();
  top.finish();
  return c;
}

PerceptionConfig loadPerceptionConfigFile(const std::string& path) {
  return loadPerceptionConfig(loadYamlFile(path));
}

}  // namespace trustfly::perception
