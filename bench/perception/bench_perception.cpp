// trustfly_bench_perception: one perception update = recenter + integrate a 15360-point cloud
// (ray casting, log-odds, incremental OctoMap) + exact signed ESDF over the 128 x 128 x 32 window,
// flown through a dense forest at 2 m/s with 20 Hz clouds. In the same run, the naive pipeline
// (OctoMap insertPointCloud + DynamicEDTOctomap over the same window) for the ratio.
// Usage: trustfly_bench_perception [--json PATH] [--frames N] [--naive-frames N] [--only-default]
// --only-default runs the headline series alone (and the naive one unless --naive-frames 0), e.g.
// for an instruction count that does not depend on the machine's load:
//   valgrind --tool=callgrind --toggle-collect='*LocalMapper::integrate*'
//     --toggle-collect='*LocalMapper::recenter*' --toggle-collect='*LocalMapper::computeEsdf*'
//     trustfly_bench_perception --frames 150 --naive-frames 0 --only-default   (one line)
#include <dynamicEDT3D/dynamicEDTOctomap.h>
#include <octomap/OcTree.h>

#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "forest_sensor.hpp"
#include "trustfly/bench/report.hpp"
#include "trustfly/perception/local_mapper.hpp"

namespace {

using trustfly::bench::nowSeconds;
using trustfly::bench::percentile;
using trustfly::bench::Report;
using trustfly::perception::LocalMapper;
using trustfly::perception::PointCloudInput;

bool flagArg(int argc, char** argv, const char* name) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], name) == 0) return true;
  }
  return false;
}

int intArg(int argc, char** argv, const char* name, int fallback) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], name) == 0) return std::atoi(argv[i + 1]);
  }
  return fallback;
}

// Vehicle pose along a gentle slalom through the forest at 2 m/s (0.1 m per 50 ms frame).
void poseAt(int frame, Eigen::Vector3d* p, double* yaw) {
  const double x = 2.0 + 0.1 * frame;
  const double y = 3.0 * std::sin(0.15 * x);
  *p = Eigen::Vector3d(x, y, 1.5 + 0.3 * std::sin(0.05 * x));
  *yaw = std::atan(0.45 * std::cos(0.15 * x));
}

// CPU time of this thread: the machine is shared, so wall time also shows other processes.
double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Series {
  std::vector<double> integrate_ms, esdf_ms, total_ms, display_ms, cpu_total_ms, cpu_esdf_ms;
  std::vector<double> voxel_visits;
  double observed_voxels{0.0};  // mean over frames of the window voxels observed (not unknown)
};

double observedVoxels(const LocalMapper& mapper) {
  int n = 0;
  for (int z = 0; z < mapper.size().z(); ++z)
    for (int y = 0; y < mapper.size().y(); ++y)
      for (int x = 0; x < mapper.size().x(); ++x) n += mapper.voxelState(x, y, z) >= 0;
  return double(n);
}

Series runOurs(const LocalMapper::Config& cfg, const trustfly::ForestWorld& world, int frames,
               std::uint64_t* octomap_writes, std::size_t* occupied_last,
               bool far_plane_points = true, double* points_per_cloud = nullptr) {
  LocalMapper mapper(cfg);
  trustfly::bench::DepthSensor sensor;
  sensor.far_plane_points = far_plane_points;
  double points = 0.0;
  std::vector<float> cloud;
  std::vector<float> esdf(trustfly::perception::kLocalEsdfCapacityFloats);
  std::vector<Eigen::Vector3f> occupied;
  occupied.reserve(1 << 16);
  Series s;
  std::uint64_t visits_before = 0;
  for (int f = 0; f < frames; ++f) {
    Eigen::Vector3d p;
    double yaw = 0.0;
    poseAt(f, &p, &yaw);
    trustfly::bench::renderCloud(world, sensor, p, yaw, &cloud);
    PointCloudInput in;
    in.stamp_s = 0.05 * f;
    in.sensor_origin_W = p;
    in.points_xyz = cloud.data();
    in.num_points = cloud.size() / 3;
    points += double(in.num_points);
    std::string err;
    const double c0 = threadCpuSeconds();
    const double t0 = nowSeconds();
    mapper.recenter(p);
    if (!mapper.integrate(in, &err)) {
      std::fprintf(stderr, "integrate failed: %s\n", err.c_str());
      std::exit(1);
    }
    const double t1 = nowSeconds();
    const double c1 = threadCpuSeconds();
    mapper.computeEsdf(esdf.data(), esdf.size());
    const double t2 = nowSeconds();
    const double c2 = threadCpuSeconds();
    s.cpu_total_ms.push_back((c2 - c0) * 1e3);
    s.cpu_esdf_ms.push_back((c2 - c1) * 1e3);
    if (f % 10 == 0) {
      mapper.occupiedVoxels(&occupied);
      s.display_ms.push_back((nowSeconds() - t2) * 1e3);
      s.observed_voxels += observedVoxels(mapper);
    }
    s.integrate_ms.push_back((t1 - t0) * 1e3);
    s.esdf_ms.push_back((t2 - t1) * 1e3);
    s.total_ms.push_back((t2 - t0) * 1e3);
    s.voxel_visits.push_back(double(mapper.stats().voxel_visits - visits_before));
    visits_before = mapper.stats().voxel_visits;
  }
  s.observed_voxels /= double(s.display_ms.size());
  *octomap_writes = mapper.stats().octomap_writes;
  if (points_per_cloud != nullptr) *points_per_cloud = points / frames;
  mapper.occupiedVoxels(&occupied);
  *occupied_last = occupied.size();
  return s;
}

void addRow(Report* report, const std::string& name, const Series& s) {
  report->row({{"pipeline", name},
               {"frames", std::to_string(s.total_ms.size())},
               {"integrate p50 ms", Report::fmt(percentile(s.integrate_ms, 50))},
               {"integrate p99 ms", Report::fmt(percentile(s.integrate_ms, 99))},
               {"esdf p50 ms", Report::fmt(percentile(s.esdf_ms, 50))},
               {"esdf p99 ms", Report::fmt(percentile(s.esdf_ms, 99))},
               {"total p50 ms", Report::fmt(percentile(s.total_ms, 50))},
               {"total p99 ms", Report::fmt(percentile(s.total_ms, 99))},
               {"total cpu p50 ms", Report::fmt(percentile(s.cpu_total_ms, 50))},
               {"total cpu p99 ms", Report::fmt(percentile(s.cpu_total_ms, 99))},
               {"esdf cpu p50 ms", Report::fmt(percentile(s.cpu_esdf_ms, 50))},
               {"voxel visits p50", Report::fmt(percentile(s.voxel_visits, 50), 0)},
               {"observed voxels", Report::fmt(s.observed_voxels, 0)}});
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = intArg(argc, argv, "--frames", 300);
  const int naive_frames = intArg(argc, argv, "--naive-frames", 5);
  const bool only_default = flagArg(argc, argv, "--only-default");
  const trustfly::ForestWorld world = trustfly::bench::denseForest(7, 200);
  Report report("perception");

  // ---- ours, default config (the headline) ------------------------------------------------
  LocalMapper::Config cfg;
  std::uint64_t writes = 0;
  std::size_t occupied = 0;
  const Series ours = runOurs(cfg, world, frames, &writes, &occupied);
  addRow(&report, "local grid + FH EDT (default: deduplicated + bundled rays)", ours);
  report.metric("update_ms_p50", percentile(ours.total_ms, 50));
  report.metric("update_ms_p99", percentile(ours.total_ms, 99));
  report.metric("update_cpu_ms_p50", percentile(ours.cpu_total_ms, 50));
  report.metric("update_cpu_ms_p99", percentile(ours.cpu_total_ms, 99));
  report.metric("integrate_ms_p50", percentile(ours.integrate_ms, 50));
  report.metric("integrate_ms_p99", percentile(ours.integrate_ms, 99));
  report.metric("esdf_ms_p50", percentile(ours.esdf_ms, 50));
  report.metric("esdf_ms_p99", percentile(ours.esdf_ms, 99));
  report.metric("esdf_cpu_ms_p50", percentile(ours.cpu_esdf_ms, 50));
  report.metric("integrate_cpu_ms_p50",
                percentile(ours.cpu_total_ms, 50) - percentile(ours.cpu_esdf_ms, 50));
  report.metric("display_extract_ms_p50", percentile(ours.display_ms, 50));
  report.metric("octomap_writes_per_cloud", double(writes) / frames);
  report.metric("occupied_voxels_in_window", double(occupied));
  report.metric("points_per_cloud", 160.0 * 96.0);

  // ---- ours, every ray cast in full (no end dedupe, no bundling): the coverage reference -----
  if (!only_default) {
    LocalMapper::Config exact = cfg;
    exact.dedupe_rays = false;
    const Series ours_exact = runOurs(exact, world, std::max(20, frames / 5), &writes, &occupied);
    addRow(&report, "local grid + FH EDT (dedupe_rays false: every ray in full)", ours_exact);
    report.metric("exact_rays_update_ms_p50", percentile(ours_exact.total_ms, 50));
    report.metric("exact_rays_update_cpu_ms_p50", percentile(ours_exact.cpu_total_ms, 50));
    // Same frames (the first frames / 5) in both series: the default's coverage of the exact one.
    const Series head = runOurs(cfg, world, std::max(20, frames / 5), &writes, &occupied);
    report.metric("default_observed_over_exact", head.observed_voxels / ours_exact.observed_voxels);

    // ---- ours, unknown next to obstacles left free (no shadow dilation): its cost ------------
    LocalMapper::Config no_shadow = cfg;
    no_shadow.unknown_near_obstacle_m = 0.0;
    const Series ours_no_shadow =
        runOurs(no_shadow, world, std::max(20, frames / 5), &writes, &occupied);
    addRow(&report, "local grid + FH EDT (unknown_near_obstacle_m 0: no shadow)", ours_no_shadow);
    report.metric("no_shadow_update_ms_p50", percentile(ours_no_shadow.total_ms, 50));
    report.metric("no_shadow_esdf_ms_p50", percentile(ours_no_shadow.esdf_ms, 50));
    report.metric("shadow_esdf_ms_p50_same_frames", percentile(head.esdf_ms, 50));

    // ---- ours, hits-only clouds (the simulator's sensor format) ------------------------------
    double hit_points = 0.0;
    const Series ours_hits =
        runOurs(cfg, world, std::max(20, frames / 5), &writes, &occupied, false, &hit_points);
    addRow(&report, "local grid + FH EDT (default, hits-only cloud)", ours_hits);
    report.metric("hits_only_update_ms_p50", percentile(ours_hits.total_ms, 50));
    report.metric("hits_only_points_per_cloud", hit_points);

    // ---- ours, stopping at the first shared voxel (fastest, most approximate) --------------
    LocalMapper::Config eager = cfg;
    eager.ray_early_stop_voxels = 1;
    const Series ours_eager = runOurs(eager, world, std::max(20, frames / 5), &writes, &occupied);
    addRow(&report, "local grid + FH EDT (approximate rays, ray_early_stop_voxels 1)", ours_eager);
    report.metric("early_stop1_update_ms_p50", percentile(ours_eager.total_ms, 50));
  }

  // ---- naive: OctoMap insertPointCloud + DynamicEDTOctomap over the same window ------------
  if (naive_frames > 0) {
    octomap::OcTree tree(cfg.resolution_m);
    trustfly::bench::DepthSensor sensor;
    std::vector<float> cloud;
    Series naive;
    const LocalMapper layout(cfg);
    const Eigen::Vector3d half =
        0.5 * cfg.resolution_m *
        Eigen::Vector3d(cfg.size_x_voxels, cfg.size_y_voxels, cfg.size_z_voxels);
    for (int f = 0; f < naive_frames; ++f) {
      Eigen::Vector3d p;
      double yaw = 0.0;
      poseAt(f, &p, &yaw);
      trustfly::bench::renderCloud(world, sensor, p, yaw, &cloud);
      octomap::Pointcloud pc;
      pc.reserve(cloud.size() / 3);
      for (size_t i = 0; i + 2 < cloud.size(); i += 3)
        pc.push_back(cloud[i], cloud[i + 1], cloud[i + 2]);
      const double t0 = nowSeconds();
      tree.insertPointCloud(pc, octomap::point3d(p.x(), p.y(), p.z()), cfg.max_range_m);
      const double t1 = nowSeconds();
      const Eigen::Vector3d c(p.x(), p.y(), cfg.z_min_m + half.z());
      const octomap::point3d lo(c.x() - half.x(), c.y() - half.y(), c.z() - half.z());
      const octomap::point3d hi(c.x() + half.x(), c.y() + half.y(), c.z() + half.z());
      DynamicEDTOctomap edt(static_cast<float>(cfg.max_distance_m), &tree, lo, hi, false);
      edt.update();
      const double t2 = nowSeconds();
      naive.integrate_ms.push_back((t1 - t0) * 1e3);
      naive.esdf_ms.push_back((t2 - t1) * 1e3);
      naive.total_ms.push_back((t2 - t0) * 1e3);
      naive.voxel_visits.push_back(0.0);
      naive.cpu_total_ms.push_back(naive.total_ms.back());
    }
    addRow(&report, "naive: OctoMap insertPointCloud + DynamicEDTOctomap", naive);
    report.metric("naive_update_ms_p50", percentile(naive.total_ms, 50));
    report.metric("naive_update_ms_p99", percentile(naive.total_ms, 99));
    report.metric("naive_insert_ms_p50", percentile(naive.integrate_ms, 50));
    report.metric("naive_edt_ms_p50", percentile(naive.esdf_ms, 50));
    report.metric("naive_over_ours_p50_ratio",
                  percentile(naive.total_ms, 50) / percentile(ours.total_ms, 50));
  }
  return report.finish(argc, argv);
}
