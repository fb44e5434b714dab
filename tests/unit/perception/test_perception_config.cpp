// Perception config loader: the shipped file is valid; every error names its key.
#include <gtest/gtest.h>

#include <string>

#include "trustfly/common/config.hpp"
#include "trustfly/perception/perception_config.hpp"

namespace trustfly::perception {
namespace {

std::string errorOf(const std::string& yaml) {
  try {
    loadPerceptionConfig(YAML::Load(yaml));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(PerceptionConfig, GivenShippedFileWhenLoadedThenItEqualsTheHeaderDefaults) {
  const PerceptionConfig c = loadPerceptionConfigFile(TRUSTFLY_PERCEPTION_CONFIG);
  const LocalMapper::Config d;
  EXPECT_EQ(c.local_map.size_x_voxels, d.size_x_voxels);
  EXPECT_EQ(c.local_map.size_z_voxels, d.size_z_voxels);
  EXPECT_EQ(c.local_map.resolution_m, d.resolution_m);
  EXPECT_EQ(c.local_map.z_min_m, d.z_min_m);
  EXPECT_EQ(c.local_map.log_odds_min, d.log_odds_min);
  EXPECT_EQ(c.local_map.log_odds_max, d.log_odds_max);
  EXPECT_EQ(c.local_map.unknown_as, d.unknown_as);
  EXPECT_EQ(c.local_map.ray_early_stop_voxels, d.ray_early_stop_voxels);
  EXPECT_EQ(c.local_map.dedupe_rays, d.dedupe_rays);
  EXPECT_EQ(c.local_map.ground_as_obstacle, d.ground_as_obstacle);
  EXPECT_EQ(c.local_map.max_points, d.max_points);
  EXPECT_EQ(c.local_map.global_map.max_writes_per_cloud, d.global_map.max_writes_per_cloud);
  EXPECT_EQ(c.esdf_period_s, 0.05);
  LocalMapper mapper(c.local_map);  // and a mapper accepts it
  EXPECT_EQ(mapper.numVoxels(), kLocalEsdfCapacityFloats);
}

TEST(PerceptionConfig, GivenPartialFileWhenLoadedThenValuesOverrideDefaults) {
  const PerceptionConfig c = loadPerceptionConfig(
      YAML::Load("perception: {local_map: {size_x_voxels: 64, unknown_as: occupied}, "
                 "global_map: {enabled: false}}"));
  EXPECT_EQ(c.local_map.size_x_voxels, 64);
  EXPECT_EQ(c.local_map.unknown_as, "occupied");
  EXPECT_FALSE(c.local_map.global_map.enabled);
  EXPECT_EQ(c.local_map.size_y_voxels, 128);
}

TEST(PerceptionConfig, GivenBadKeysWhenLoadedThenTheErrorNamesTheKey) {
  EXPECT_NE(errorOf("perception: {local_map: {bogus_m: 1}}").find("perception.local_map.bogus_m"),
            std::string::npos);
  EXPECT_NE(errorOf("perception: {local_map: {resolution_m: -0.1}}")
                .find("perception.local_map.resolution_m"),
            std::string::npos);
  EXPECT_NE(errorOf("perception: {local_map: {unknown_as: maybe}}")
                .find("perception.local_map.unknown_as"),
            std::string::npos);
  EXPECT_NE(errorOf("perception: {local_map: {size_x_voxels: 256}}")
                .find("perception.local_map.size_x_voxels"),
            std::string::npos);
  EXPECT_NE(errorOf("perception: {local_map: {min_range_m: 5, max_range_m: 4}}")
                .find("perception.local_map.min_range_m"),
            std::string::npos);
  EXPECT_NE(errorOf("perception: {global_map: {max_writes_per_cloud: 0}}")
                .find("perception.global_map.max_writes_per_cloud"),
            std::string::npos);
  EXPECT_NE(errorOf("perception: {esdf_period_s: fast}").find("perception.esdf_period_s"),
            std::string::npos);
  EXPECT_NE(errorOf("perceptoin: {}").find("perceptoin"), std::string::npos);
  EXPECT_NE(errorOf("perception: {local_map: {occupied_threshold_log_odds: 3.0}}")
                .find("perception.local_map.occupied_threshold_log_odds"),
            std::string::npos);
}

TEST(PerceptionConfig, GivenInconsistentStructWhenMapperConstructedThenConfigErrorNamesKey) {
  LocalMapper::Config c;
  c.size_z_voxels = 64;  // 128 * 128 * 64 exceeds the LocalEsdf capacity
  try {
    LocalMapper mapper(c);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("size_x_voxels"), std::string::npos);
  }
}

}  // namespace
}  // namespace trustfly::perception
