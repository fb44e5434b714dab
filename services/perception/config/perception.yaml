# trustfly-perception configuration (loader: services/perception/core/src/perception_config.cpp).
# Every key is optional (defaults shown); unknown keys and out-of-range values are errors.
perception:
  esdf_period_s: 0.05              # LocalEsdf every 50 ms of sim time
  occupancy_display_period_s: 0.5  # occupied voxels as PointCloud2
  octomap_save_path: trustfly_map.bt
  save_octomap_on_exit: true
  local_map:
    size_x_voxels: 128             # 12.8 m at 0.1 m; x * y * z <= 128 * 128 * 32
    size_y_voxels: 128
    size_z_voxels: 32
    resolution_m: 0.1
    z_min_m: -0.1                  # window z = [-0.1, 3.1] m (flight band 0.3..2.7 m)
    follow_z: false
    max_range_m: 10.0
    min_range_m: 0.05
    ray_early_stop_voxels: 0       # 0 = exact ray casting (see README)
    dedupe_rays: true              # one ray per voxel of ray ends
    log_odds_hit: 0.85
    log_odds_miss: -0.4
    log_odds_min: -0.8
    log_odds_max: 2.0
    occupied_threshold_log_odds: 0.0
    unknown_as: free               # free | occupied
    unknown_near_obstacle_m: 0.3   # with free: unknown voxels this close to an obstacle count as
                                   # occupied in the ESDF (a trunk's unseen side); 0 = off
    ground_as_obstacle: false      # true: the ESDF is min(EDT, z - ground_z_m). false: obstacles
                                   # only (the trees as perceived), what the trust model's S and F
                                   # measure; the planner keeps the altitude band itself. Ground
                                   # returns (within ground_hit_tolerance_m) are never hits.
    ground_z_m: 0.0
    ground_hit_tolerance_m: 0.05
    max_distance_m: 10.0           # ESDF clamp [m]; the EDT is exact up to it (no truncation)
    max_points: 65536
    non_finite_points: reject      # reject (whole cloud) | skip (the point)
  global_map:
    enabled: true
    occupied_log_odds: 2.0
    free_log_odds: -2.0
    store_free_space: false
    max_writes_per_cloud: 4096
    sweep_voxels_per_cloud: 131072
