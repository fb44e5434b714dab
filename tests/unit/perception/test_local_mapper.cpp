// LocalMapper: ray-cast occupancy window, ESDF through the full path, scrolling, input checks,
// the analytic ground, the unknown policy and the incremental global OctoMap.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <vector>

#include "analytic_world.hpp"
#include "trustfly/common/esdf_view.hpp"
#include "trustfly/perception/local_mapper.hpp"

namespace trustfly::perception {
namespace {

using testing::Box;
using testing::Cylinder;
using testing::World;

LocalMapper::Config smallConfig(int sx = 64, int sy = 64) {
  LocalMapper::Config c;
  c.size_x_voxels = sx;
  c.size_y_voxels = sy;
  c.size_z_voxels = 32;
  return c;
}

// Full-sphere scan of an analytic world plus the ground plane z = 0 from `origin`; rays without a
// return within max_range give a point beyond it (clears space up to max_range, no hit).
std::vector<float> scan(const World& world, const Eigen::Vector3d& origin, int n_az, int n_el,
                        double max_range) {
  std::vector<float> pts;
  for (int i = 0; i < n_el; ++i) {
    const double el = -1.3 + 2.6 * (i + 0.5) / n_el;
    for (int j = 0; j < n_az; ++j) {
      const double az = 2.0 * M_PI * (j + 0.37) / n_az;
      const Eigen::Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                std::sin(el));
      double t = max_range + 1.0;
      if (const auto hit = world.raycast(origin, dir, max_range)) t = *hit;
      if (dir.z() < 0.0) t = std::min(t, -origin.z() / dir.z());
      const Eigen::Vector3d p = origin + t * dir;
      pts.insert(pts.end(), {float(p.x()), float(p.y()), float(p.z())});
    }
  }
  return pts;
}

PointCloudInput cloudOf(const std::vector<float>& pts, const Eigen::Vector3d& origin,
                        double stamp) {
  PointCloudInput c;
  c.stamp_s = stamp;
  c.sensor_origin_W = origin;
  c.points_xyz = pts.data();
  c.num_points = pts.size() / 3;
  return c;
}

// `steps` scans of `world` from poses stepping diagonally, the window recentred on each first.
void scanWhileScrolling(const World& world, int steps, LocalMapper* mapper) {
  std::string err;
  for (int k = 0; k < steps; ++k) {
    const Eigen::Vector3d o(0.37 * k, 0.11 * k - 0.3, 1.5);
    mapper->recenter(o);
    const auto pts = scan(world, o, 180, 60, 10.0);
    ASSERT_TRUE(mapper->integrate(cloudOf(pts, o, 0.1 * k), &err)) << err;
  }
}

// Points on the plane x = x_wall, |y| <= 0.6, z in [0.9, 2.1], seen from (0, 0, 1.5).
std::vector<float> wall(double x_wall) {
  std::vector<float> pts;
  for (double y = -0.6; y <= 0.6 + 1e-9; y += 0.05)
    for (double z = 0.9; z <= 2.1 + 1e-9; z += 0.05)
      pts.insert(pts.end(), {float(x_wall), float(y), float(z)});
  return pts;
}

TEST(LocalMapper, GivenRayCastScansOfAnalyticWorldWhenEsdfComputedThenObservedFreeSpaceIsAccurate) {
  // GIVEN a world of trees (ground to 3.5 m) and a box, scanned from 8 poses around and between
  const double res = 0.1;
  World world;
  world.cylinders = {{{1.6, 1.5}, 0.25, -1.0, 3.5},
                     {{4.6, 2.0}, 0.35, -1.0, 3.5},
                     {{2.4, 4.7}, 0.18, -1.0, 3.5},
                     {{4.2, 4.6}, 0.3, -1.0, 3.5}};
  world.boxes = {{Eigen::Vector3d(3.0, 3.0, 1.2), Eigen::Vector3d(0.4, 0.3, 0.5), 0.5}};
  LocalMapper::Config cfg = smallConfig();
  cfg.ground_as_obstacle = true;  // the field with the analytic ground plane
  LocalMapper mapper(cfg);
  mapper.recenter(Eigen::Vector3d(3.2, 3.2, 1.0));
  double stamp = 0.0;
  for (double z : {0.4, 2.0}) {  // below and above the box: every face is seen
    for (const Eigen::Vector2d& xy :
         {Eigen::Vector2d(0.6, 0.6), Eigen::Vector2d(5.8, 0.6), Eigen::Vector2d(0.6, 5.8),
          Eigen::Vector2d(5.8, 5.8), Eigen::Vector2d(3.2, 0.5), Eigen::Vector2d(3.2, 5.9),
          Eigen::Vector2d(0.5, 3.2), Eigen::Vector2d(5.9, 3.2)}) {
      const Eigen::Vector3d o(xy.x(), xy.y(), z);
      const auto pts = scan(world, o, 480, 120, 10.0);
      std::string err;
      ASSERT_TRUE(mapper.integrate(cloudOf(pts, o, stamp += 0.05), &err)) << err;
    }
  }
  // WHEN the ESDF is computed
  std::vector<float> esdf(mapper.numVoxels());
  ASSERT_TRUE(mapper.computeEsdf(esdf.data(), esdf.size()));
  // THEN at observed free voxels in the flight band the error vs the exact distance to trees,
  // box and ground is small (surface voxels are whole voxels, so the bound is one voxel RMSE/2)
  const Eigen::Vector3i s = mapper.size();
  double sq = 0.0, worst = 0.0;
  int count = 0, occupied_inside = 0, occupied = 0;
  for (int z = 0; z < s.z(); ++z)
    for (int y = 0; y < s.y(); ++y)
      for (int x = 0; x < s.x(); ++x) {
        const Eigen::Vector3d c = mapper.origin() + Eigen::Vector3d(x, y, z) * res;
        const double truth = std::min(world.sd(c), c.z());
        const int state = mapper.voxelState(x, y, z);
        if (state == 1) {
          ++occupied;
          occupied_inside += world.sd(c) < res;  // hits lie on the surface
        }
        if (state != 0 || c.z() < 0.3 || c.z() > 2.7 || truth < 0.5 * res) continue;
        const double e = esdf[x + s.x() * (y + s.y() * z)] - truth;
        sq += e * e;
        worst = std::max(worst, std::abs(e));
        ++count;
      }
  ASSERT_GT(count, 50000);
  std::printf("ray-cast path: rmse %.3f max %.3f voxels over %d free voxels\n",
              std::sqrt(sq / count) / res, worst / res, count);
  EXPECT_EQ(occupied_inside, occupied);
  EXPECT_LT(std::sqrt(sq / count), 0.5 * res);
  EXPECT_LT(worst, 1.0 * res);
}

TEST(LocalMapper, GivenWallWhenIntegratedThenRaysClearFreeSpaceAndNewObstacleAppearsNextUpdate) {
  // Exact ray casting (the default); the wall's unknown surroundings are not taken as occupied
  // here, so the ESDF measures the distance to the wall itself.
  LocalMapper::Config cfg = smallConfig();
  cfg.unknown_near_obstacle_m = 0.0;
  LocalMapper mapper(cfg);
  ASSERT_EQ(mapper.config().ray_early_stop_voxels, 0);
  const Eigen::Vector3d o(0.0, 0.0, 1.5);
  std::string err;
  // GIVEN one cloud on a wall at x = 2
  const auto far = wall(2.0);
  ASSERT_TRUE(mapper.integrate(cloudOf(far, o, 1.0), &err)) << err;
  // THEN voxels between the sensor and the wall are free, the wall is occupied, behind is unknown
  for (double t = 0.02; t < 0.97; t += 0.01) {
    EXPECT_EQ(mapper.stateAt(o + t * (Eigen::Vector3d(2.0, 0.01, 1.51) - o)), 0) << t;
    EXPECT_EQ(mapper.stateAt(o + t * (Eigen::Vector3d(2.0, 0.4, 1.2) - o)), 0) << t;
  }
  EXPECT_EQ(mapper.stateAt({2.05, 0.01, 1.51}), 1);
  EXPECT_EQ(mapper.stateAt({2.25, 0.01, 1.51}), -1);
  std::vector<float> esdf(mapper.numVoxels());
  ASSERT_TRUE(mapper.computeEsdf(esdf.data(), esdf.size()));
  EsdfView view(esdf.data(), mapper.size(), mapper.origin(), mapper.resolution());
  double d = 0.0;
  ASSERT_TRUE(view.distance({0.55, 0.05, 1.55}, &d));
  EXPECT_NEAR(d, 1.45, 0.1);

  // WHEN an obstacle appears at x = 1 in the next cloud
  const auto near = wall(1.0);
  ASSERT_TRUE(mapper.integrate(cloudOf(near, o, 1.05), &err)) << err;
  ASSERT_TRUE(mapper.computeEsdf(esdf.data(), esdf.size()));
  // THEN it is occupied and the ESDF sees it immediately
  EXPECT_EQ(mapper.stateAt({1.05, 0.01, 1.51}), 1);
  ASSERT_TRUE(view.distance({0.55, 0.05, 1.55}, &d));
  EXPECT_NEAR(d, 0.45, 0.1);

  // WHEN it vanishes again THEN a few clouds clear it (bounded by the log-odds clamp)
  int clouds = 0;
  while (mapper.stateAt({1.05, 0.01, 1.51}) == 1 && clouds < 20) {
    ASSERT_TRUE(mapper.integrate(cloudOf(far, o, 1.1 + 0.05 * clouds++), &err));
  }
  EXPECT_EQ(mapper.stateAt({1.05, 0.01, 1.51}), 0);
  EXPECT_LE(clouds, 6);
}

TEST(LocalMapper, GivenEarlyStopWhenRaysConvergeThenRayVoxelsAreFreeOrUnknownNeverOccupied) {
  // GIVEN the approximate ray casting (a ray stops after 4 voxels shared with others)
  LocalMapper::Config cfg = smallConfig();
  cfg.ray_early_stop_voxels = 4;
  LocalMapper mapper(cfg);
  const Eigen::Vector3d o(0.0, 0.0, 1.5);
  const auto pts = wall(2.0);
  std::string err;
  ASSERT_TRUE(mapper.integrate(cloudOf(pts, o, 1.0), &err)) << err;
  // THEN most voxels along the rays are free, none is occupied, the rest are unknown
  int free = 0, total = 0;
  for (size_t k = 0; k < pts.size(); k += 3) {
    const Eigen::Vector3d end(pts[k], pts[k + 1], pts[k + 2]);
    for (double t = 0.02; t < 0.95; t += 0.02) {
      const int state = mapper.stateAt(o + t * (end - o));
      ASSERT_NE(state, 1);
      free += state == 0;
      ++total;
    }
  }
  EXPECT_GE(free, 0.9 * total);
}

TEST(LocalMapper, GivenBundledRaysWhenComparedWithFullCastingThenStatesAgreeOrStayUnknown) {
  // GIVEN one full-sphere scan of trees and a box, integrated once with every ray cast in full
  // (dedupe_rays false) and once deduplicated and bundled near the sensor (the default)
  World world;
  world.cylinders = {{{1.6, 1.5}, 0.25, -1.0, 3.5}, {{-2.0, 0.7}, 0.2, -1.0, 3.5}};
  world.boxes = {{{2.5, -1.5, 1.2}, {0.4, 0.3, 0.5}, 0.4}};
  const Eigen::Vector3d o(0.1, -0.2, 1.4);
  const auto pts = scan(world, o, 360, 160, 10.0);  // < max_points
  LocalMapper::Config bundled_cfg = smallConfig(128, 128);
  bundled_cfg.unknown_near_obstacle_m = 0.0;  // for the ESDF comparison at the end
  LocalMapper::Config full_cfg = bundled_cfg;
  full_cfg.dedupe_rays = false;
  LocalMapper full(full_cfg), bundled(bundled_cfg);
  std::string err;
  ASSERT_TRUE(full.integrate(cloudOf(pts, o, 1.0), &err)) << err;
  ASSERT_TRUE(bundled.integrate(cloudOf(pts, o, 1.0), &err)) << err;
  ASSERT_GT(bundled.stats().rays_bundled, 0u);
  ASSERT_LT(bundled.stats().voxel_visits, full.stats().voxel_visits);
  // THEN every voxel has the full-casting state or is unknown where full casting saw it free
  // (bundling only drops repeated traversals), and only a small fraction is left unknown
  int full_free = 0, lost = 0;
  for (int z = 0; z < 32; ++z)
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 128; ++x) {
        const int a = full.voxelState(x, y, z), b = bundled.voxelState(x, y, z);
        full_free += a == 0;
        if (a != b) {
          ASSERT_EQ(a, 0) << x << "," << y << "," << z;
          ASSERT_EQ(b, -1) << x << "," << y << "," << z;
          ++lost;
        }
      }
  EXPECT_LT(lost, 0.03 * full_free) << lost << " of " << full_free;
  // ...so with unknown_as free (and no unknown taken as occupied) the ESDFs are identical
  std::vector<float> ea(full.numVoxels()), eb(bundled.numVoxels());
  ASSERT_TRUE(full.computeEsdf(ea.data(), ea.size()));
  ASSERT_TRUE(bundled.computeEsdf(eb.data(), eb.size()));
  EXPECT_EQ(ea, eb);
}

TEST(LocalMapper, GivenScrollsAndCloudsWhenEsdfComputedThenItIsTheEdtOfTheVoxelStates) {
  // GIVEN clouds integrated between window moves, under both unknown policies (the ESDF's
  // occupancy bytes are kept up to date incrementally, not rebuilt from the log-odds)
  World world;
  world.cylinders = {{{1.6, 1.5}, 0.25, -1.0, 3.5}, {{3.0, -0.8}, 0.3, -1.0, 3.5}};
  for (const char* policy : {"free", "occupied"}) {
    LocalMapper::Config cfg = smallConfig();
    cfg.ground_as_obstacle = true;  // the field with the analytic ground plane
    cfg.unknown_as = policy;
    cfg.unknown_near_obstacle_m = 0.0;  // the plain policy (the next test covers the shadow)
    LocalMapper mapper(cfg);
    ASSERT_NO_FATAL_FAILURE(scanWhileScrolling(world, 6, &mapper));
    // WHEN the ESDF is computed
    std::vector<float> esdf(mapper.numVoxels());
    ASSERT_TRUE(mapper.computeEsdf(esdf.data(), esdf.size()));
    // THEN it equals a fresh SignedEdt of the voxel states (unknown per policy) with the ground
    const Eigen::Vector3i size = mapper.size();
    std::vector<std::uint8_t> occ(mapper.numVoxels());
    std::vector<float> bound(size.z());
    const bool unknown_occupied = std::string(policy) == "occupied";
    for (int z = 0; z < size.z(); ++z) {
      bound[z] = float((mapper.windowOffset().z() + z + 0.5) * cfg.resolution_m - cfg.ground_z_m);
      for (int y = 0; y < size.y(); ++y)
        for (int x = 0; x < size.x(); ++x) {
          const int s = mapper.voxelState(x, y, z);
          occ[x + size.x() * (y + size.y() * z)] = s == 1 || (s == -1 && unknown_occupied);
        }
    }
    SignedEdt edt(size);
    std::vector<float> expected(mapper.numVoxels());
    edt.compute(occ.data(), cfg.resolution_m, float(cfg.max_distance_m), bound.data(),
                expected.data());
    EXPECT_EQ(esdf, expected) << policy;
    EXPECT_GT(mapper.stats().window_shifts, 3u);
  }
}

TEST(LocalMapper, GivenUnknownNearObstaclesWhenEsdfComputedThenItIsTheEdtOfTheShadowedStates) {
  // GIVEN trunks scanned from one side only while the window scrolls, with unknown voxels within
  // 0.3 m of an occupied one taken as occupied
  World world;
  world.cylinders = {{{1.6, 1.5}, 0.25, -1.0, 3.5}, {{3.0, -0.8}, 0.3, -1.0, 3.5}};
  LocalMapper::Config cfg = smallConfig();
  cfg.ground_as_obstacle = true;  // the field with the analytic ground plane
  cfg.unknown_near_obstacle_m = 0.3;
  LocalMapper mapper(cfg);
  ASSERT_NO_FATAL_FAILURE(scanWhileScrolling(world, 4, &mapper));
  // WHEN the ESDF is computed
  std::vector<float> esdf(mapper.numVoxels());
  ASSERT_TRUE(mapper.computeEsdf(esdf.data(), esdf.size()));
  // THEN it equals a fresh SignedEdt of the states with, by brute force, every unknown voxel whose
  // centre lies within 0.3 m of an occupied voxel's centre set occupied
  const Eigen::Vector3i size = mapper.size();
  auto at = [&](int x, int y, int z) { return x + size.x() * (y + size.y() * z); };
  std::vector<std::uint8_t> occ(mapper.numVoxels());
  std::vector<float> bound(size.z());
  std::uint64_t shadowed = 0;
  for (int z = 0; z < size.z(); ++z) {
    bound[z] = float((mapper.windowOffset().z() + z + 0.5) * cfg.resolution_m - cfg.ground_z_m);
    for (int y = 0; y < size.y(); ++y)
      for (int x = 0; x < size.x(); ++x) {
        const int s = mapper.voxelState(x, y, z);
        bool o = s == 1;
        for (int dz = -3; s == -1 && !o && dz <= 3; ++dz)
          for (int dy = -3; !o && dy <= 3; ++dy)
            for (int dx = -3; !o && dx <= 3; ++dx)
              o = dx * dx + dy * dy + dz * dz <= 9 &&
                  mapper.voxelState(x + dx, y + dy, z + dz) == 1;
        shadowed += s == -1 && o;
        occ[at(x, y, z)] = o;
      }
  }
  // (unsigned inside: obstacle voxels read 0; the outside is the signed transform's, bit for bit)
  SignedEdt edt(size);
  std::vector<float> expected(mapper.numVoxels()), signed_esdf(mapper.numVoxels());
  edt.compute(occ.data(), cfg.resolution_m, float(cfg.max_distance_m), bound.data(),
              expected.data(), false);
  EXPECT_EQ(esdf, expected);
  edt.compute(occ.data(), cfg.resolution_m, float(cfg.max_distance_m), bound.data(),
              signed_esdf.data(), true);
  int inside = 0;
  for (std::size_t i = 0; i < esdf.size(); ++i) {
    if (occ[i]) {
      EXPECT_EQ(esdf[i], std::min(0.0f, bound[i / (size.x() * size.y())]));
      inside += signed_esdf[i] < 0.0f;
    } else {
      EXPECT_EQ(esdf[i], signed_esdf[i]);
    }
  }
  EXPECT_GT(inside, 100);  // the shadowed trunks are thick: the signed transform goes negative
  EXPECT_GT(shadowed, 500u);  // the trunks' unseen halves and more
  EXPECT_EQ(mapper.stats().shadow_voxels_last, shadowed);
}

TEST(LocalMapper, GivenTrunkSeenFromOneSideWhenPassingItsFarSideThenEsdfDoesNotOverestimate) {
  // GIVEN a trunk (radius 0.3 m) seen only from the west through a 90 degree forward camera
  World world;
  world.cylinders = {{{2.0, 0.0}, 0.3, -1.0, 3.5}};
  const Eigen::Vector3d o(0.0, 0.0, 1.0);
  std::vector<float> pts;
  for (double el = -0.5; el <= 0.5; el += 0.01)
    for (double az = -M_PI / 4; az <= M_PI / 4; az += 0.005) {
      const Eigen::Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                std::sin(el));
      double t = 11.0;
      if (const auto hit = world.raycast(o, dir, 10.0)) t = *hit;
      if (dir.z() < 0.0) t = std::min(t, -o.z() / dir.z());
      const Eigen::Vector3d p = o + t * dir;
      pts.insert(pts.end(), {float(p.x()), float(p.y()), float(p.z())});
    }
  // Points beside the trunk's unseen southern flank (the visible arc ends at -98.6 degrees),
  // 0.15 .. 0.3 m from its surface: where a vehicle turning round the trunk flies, blind.
  std::vector<Eigen::Vector3d> probes;
  for (double a = -1.6; a <= -0.95; a += 0.05)
    for (double gap : {0.15, 0.2, 0.3})
      probes.emplace_back(2.0 + (0.3 + gap) * std::cos(a), (0.3 + gap) * std::sin(a), 1.0);
  double worst_over[2] = {-1e9, -1e9};
  for (int shadow = 0; shadow < 2; ++shadow) {
    LocalMapper::Config cfg = smallConfig();
    cfg.unknown_near_obstacle_m = shadow ? 0.3 : 0.0;
    LocalMapper mapper(cfg);
    std::string err;
    ASSERT_TRUE(mapper.integrate(cloudOf(pts, o, 1.0), &err)) << err;
    std::vector<float> esdf(mapper.numVoxels());
    ASSERT_TRUE(mapper.computeEsdf(esdf.data(), esdf.size()));
    EsdfView view(esdf.data(), mapper.size(), mapper.origin(), mapper.resolution());
    // WHEN the ESDF is read there
    for (const Eigen::Vector3d& p : probes) {
      double d = 0.0;
      ASSERT_TRUE(view.distance(p, &d));
      worst_over[shadow] = std::max(worst_over[shadow], d - world.sd(p));
    }
  }
  // THEN taking the unknown space as free overestimates the clearance there by well over the
  // 0.1 m safety margin, and with the shadow by less than a quarter voxel (interpolation)
  std::printf("far side: worst overestimate %.3f m (unknown free) vs %.3f m (shadow 0.3 m)\n",
              worst_over[0], worst_over[1]);
  EXPECT_GT(worst_over[0], 0.15);
  EXPECT_LT(worst_over[1], 0.025);
}

TEST(LocalMapper, GivenManyCloudsWhenStampsWrapThenEveryCloudStillUpdatesTheMap) {
  // GIVEN more clouds than the per-voxel stamp byte can count (it wraps every 127 clouds)
  LocalMapper mapper(smallConfig());
  const Eigen::Vector3d o(0.0, 0.0, 1.5);
  const auto near = wall(1.0), far = wall(2.0);
  std::string err;
  int k = 0;
  for (; k < 300; ++k) {
    ASSERT_TRUE(mapper.integrate(cloudOf(far, o, 0.05 * k), &err));
  }
  // WHEN an obstacle appears right after a wrap THEN the very next cloud still shows it
  ASSERT_TRUE(mapper.integrate(cloudOf(near, o, 0.05 * k++), &err));
  EXPECT_EQ(mapper.stateAt({1.05, 0.01, 1.51}), 1);
  EXPECT_EQ(mapper.stateAt({2.05, 0.01, 1.51}), 1);
  EXPECT_EQ(mapper.stateAt({0.55, 0.01, 1.51}), 0);
  EXPECT_EQ(mapper.stats().clouds_integrated, 301u);
}

void expectScrolledEqualsFromScratch(LocalMapper::Config cfg, const Eigen::Vector3d& a,
                                     const Eigen::Vector3d& b) {
  // GIVEN clouds whose rays (at most 1.2 m long) stay inside both windows
  cfg.max_range_m = 1.2;
  World world;
  world.cylinders = {{{0.5, 0.4}, 0.2, -1.0, 3.5}, {{-0.6, 0.2}, 0.3, -1.0, 3.5}};
  world.boxes = {{Eigen::Vector3d(0.1, -0.7, 1.0), Eigen::Vector3d(0.2, 0.15, 0.3), 0.3}};
  std::vector<std::vector<float>> clouds;
  std::vector<Eigen::Vector3d> origins;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d o(0.1 * k, -0.1, 1.2 + 0.2 * k);
    origins.push_back(o);
    clouds.push_back(scan(world, o, 180, 60, 1.2));
  }
  LocalMapper scrolled(cfg);
  LocalMapper fresh(cfg);
  scrolled.recenter(a);
  fresh.recenter(b);
  std::string err;
  for (size_t k = 0; k < clouds.size(); ++k) {
    ASSERT_TRUE(scrolled.integrate(cloudOf(clouds[k], origins[k], 0.1 * k), &err)) << err;
    ASSERT_TRUE(fresh.integrate(cloudOf(clouds[k], origins[k], 0.1 * k), &err)) << err;
  }
  std::vector<int> before;
  for (double x = -0.85; x <= 0.9; x += 0.1) before.push_back(scrolled.stateAt({x, 0.03, 1.23}));
  // WHEN the first window moves to the second one's place
  ASSERT_TRUE(scrolled.recenter(b));
  ASSERT_EQ(scrolled.windowOffset(), fresh.windowOffset());
  std::vector<float> e1(scrolled.numVoxels()), e2(fresh.numVoxels());
  ASSERT_TRUE(scrolled.computeEsdf(e1.data(), e1.size()));
  ASSERT_TRUE(fresh.computeEsdf(e2.data(), e2.size()));
  // THEN the overlap kept its state and the ESDF equals the from-scratch one voxel for voxel
  std::vector<int> after;
  for (double x = -0.85; x <= 0.9; x += 0.1) after.push_back(scrolled.stateAt({x, 0.03, 1.23}));
  EXPECT_EQ(before, after);
  EXPECT_NE(std::count(before.begin(), before.end(), 1), 0);
  EXPECT_EQ(scrolled.origin(), fresh.origin());
  int differing = 0;
  for (size_t i = 0; i < e1.size(); ++i) differing += e1[i] != e2[i];
  EXPECT_EQ(differing, 0);
}

TEST(LocalMapper, GivenWindowMovesInXYWhenEsdfComputedThenOverlapEqualsFromScratch) {
  expectScrolledEqualsFromScratch(smallConfig(48, 40), {0.0, 0.0, 1.0}, {0.73, -0.51, 1.0});
  expectScrolledEqualsFromScratch(smallConfig(48, 40), {0.0, 0.0, 1.0}, {-0.82, 0.66, 1.0});
}

TEST(LocalMapper, GivenFollowZWhenWindowMovesIn3dThenOverlapEqualsFromScratch) {
  LocalMapper::Config cfg = smallConfig(48, 40);
  cfg.follow_z = true;
  cfg.size_z_voxels = 40;
  expectScrolledEqualsFromScratch(cfg, {0.0, 0.0, 1.4}, {0.33, 0.41, 1.75});
}

TEST(LocalMapper, GivenMalformedCloudsWhenIntegratedThenRejectedAndCountedAndMapUntouched) {
  LocalMapper::Config cfg = smallConfig();
  cfg.max_points = 1000;
  LocalMapper mapper(cfg);
  const Eigen::Vector3d o(0.0, 0.0, 1.5);
  std::string err;
  auto pts = wall(2.0);
  ASSERT_TRUE(mapper.integrate(cloudOf(pts, o, 1.0), &err));
  std::vector<float> before(mapper.numVoxels()), after(mapper.numVoxels());
  ASSERT_TRUE(mapper.computeEsdf(before.data(), before.size()));

  // Non-finite point (rejected whole by default)
  auto bad = wall(1.0);
  bad[4] = std::nanf("");
  EXPECT_FALSE(mapper.integrate(cloudOf(bad, o, 2.0), &err));
  EXPECT_NE(err.find("non-finite"), std::string::npos);
  bad[4] = 0.5f;
  bad[7] = INFINITY;
  EXPECT_FALSE(mapper.integrate(cloudOf(bad, o, 2.0), &err));
  EXPECT_EQ(mapper.stats().clouds_rejected_malformed, 2u);
  // More points than the capacity
  std::vector<float> big(3 * 1001, 1.0f);
  EXPECT_FALSE(mapper.integrate(cloudOf(big, o, 2.0), &err));
  EXPECT_EQ(mapper.stats().clouds_rejected_oversize, 1u);
  // Null data, bad stride, non-finite origin and stamp
  PointCloudInput null_cloud = cloudOf(pts, o, 2.0);
  null_cloud.points_xyz = nullptr;
  EXPECT_FALSE(mapper.integrate(null_cloud, &err));
  PointCloudInput stride = cloudOf(pts, o, 2.0);
  stride.point_stride_floats = 2;
  EXPECT_FALSE(mapper.integrate(stride, &err));
  EXPECT_FALSE(mapper.integrate(cloudOf(pts, Eigen::Vector3d(NAN, 0, 1), 2.0), &err));
  EXPECT_FALSE(mapper.integrate(cloudOf(pts, o, NAN), &err));
  EXPECT_EQ(mapper.stats().clouds_rejected_malformed, 6u);
  // Late cloud (older than the last integrated one)
  EXPECT_FALSE(mapper.integrate(cloudOf(wall(1.0), o, 0.5), &err));
  EXPECT_EQ(mapper.stats().clouds_dropped_out_of_order, 1u);
  // THEN nothing reached the map
  ASSERT_TRUE(mapper.computeEsdf(after.data(), after.size()));
  EXPECT_EQ(before, after);
  EXPECT_EQ(mapper.stats().clouds_integrated, 1u);
  // A cloud with the same stamp is not late
  EXPECT_TRUE(mapper.integrate(cloudOf(pts, o, 1.0), &err));
  // Too small an output buffer is refused
  EXPECT_FALSE(mapper.computeEsdf(after.data(), after.size() - 1));
}

TEST(LocalMapper, GivenSkipPolicyWhenCloudHasNonFinitePointsThenTheyAreSkippedAndCounted) {
  LocalMapper::Config cfg = smallConfig();
  cfg.non_finite_points = "skip";
  LocalMapper mapper(cfg);
  auto pts = wall(1.0);
  pts[0] = NAN;
  pts[5] = -INFINITY;
  std::string err;
  EXPECT_TRUE(mapper.integrate(cloudOf(pts, {0.0, 0.0, 1.5}, 1.0), &err));
  EXPECT_EQ(mapper.stats().points_non_finite_skipped, 2u);
  EXPECT_EQ(mapper.stateAt({1.05, 0.01, 1.51}), 1);
}

TEST(LocalMapper, GivenPaddedPointLayoutWhenIntegratedThenResultEqualsPackedLayout) {
  // GIVEN the same points packed (x y z) and padded (x y z pad, as in PointCloud2 xyz+intensity)
  const auto packed = wall(1.3);
  std::vector<float> padded;
  for (size_t k = 0; k < packed.size(); k += 3) {
    padded.insert(padded.end(), {packed[k], packed[k + 1], packed[k + 2], 1e30f});
  }
  LocalMapper a(smallConfig()), b(smallConfig());
  const Eigen::Vector3d o(0.0, 0.1, 1.4);
  std::string err;
  ASSERT_TRUE(a.integrate(cloudOf(packed, o, 1.0), &err));
  PointCloudInput in = cloudOf(padded, o, 1.0);
  in.num_points = padded.size() / 4;
  in.point_stride_floats = 4;
  ASSERT_TRUE(b.integrate(in, &err)) << err;
  // THEN both maps and ESDFs are identical (the pad value is never read)
  std::vector<float> ea(a.numVoxels()), eb(b.numVoxels());
  ASSERT_TRUE(a.computeEsdf(ea.data(), ea.size()));
  ASSERT_TRUE(b.computeEsdf(eb.data(), eb.size()));
  EXPECT_EQ(ea, eb);
  EXPECT_EQ(a.stats().voxel_visits, b.stats().voxel_visits);
}

TEST(LocalMapper, GivenGroundReturnsWhenGroundIsNotAnObstacleThenTheEsdfHoldsNoGround) {
  // GIVEN the default config (the ESDF holds obstacles only) and a cloud of ground returns
  LocalMapper::Config cfg = smallConfig();
  ASSERT_FALSE(cfg.ground_as_obstacle);
  LocalMapper mapper(cfg);
  std::vector<float> points;
  for (double x = 0.5; x < 2.5; x += 0.05) {
    for (double y = -1.0; y < 1.0; y += 0.05) {
      points.insert(points.end(), {float(x), float(y), 0.01f});
    }
  }
  PointCloudInput cloud;
  cloud.sensor_origin_W = Eigen::Vector3d(0.0, 0.0, 1.0);
  cloud.points_xyz = points.data();
  cloud.num_points = points.size() / 3;
  std::string error;
  ASSERT_TRUE(mapper.integrate(cloud, &error)) << error;
  std::vector<float> esdf(mapper.numVoxels());
  ASSERT_TRUE(mapper.computeEsdf(esdf.data(), esdf.size()));
  EsdfView view(esdf.data(), mapper.size(), mapper.origin(), mapper.resolution());
  // THEN no voxel is occupied and the distance just above the ground is the clamp
  for (const float v : esdf) {
    ASSERT_EQ(v, static_cast<float>(cfg.max_distance_m));
  }
  double d = 0.0;
  ASSERT_TRUE(view.distance({1.0, 0.0, 0.2}, &d));
  EXPECT_EQ(d, cfg.max_distance_m);
}

TEST(LocalMapper, GivenEmptyMapWhenEsdfComputedThenGroundIsAnalyticAndUnknownPolicyApplies) {
  for (const char* policy : {"free", "occupied"}) {
    LocalMapper::Config cfg = smallConfig();
    cfg.ground_as_obstacle = true;  // the field with the analytic ground plane
    cfg.unknown_as = policy;
    LocalMapper mapper(cfg);
    std::vector<float> esdf(mapper.numVoxels());
    ASSERT_TRUE(mapper.computeEsdf(esdf.data(), esdf.size()));
    EsdfView view(esdf.data(), mapper.size(), mapper.origin(), mapper.resolution());
    EXPECT_NEAR(view.origin().z(), -0.05, 1e-12);  // window z = [-0.1, 3.1]
    double d = 0.0;
    Eigen::Vector3d grad;
    ASSERT_TRUE(view.distanceAndGradient({0.3, -0.2, 1.23}, &d, &grad));
    if (std::string(policy) == "free") {
      // Only the ground: exact distance z and gradient +z.
      EXPECT_NEAR(d, 1.23, 1e-6);
      EXPECT_NEAR(grad.z(), 1.0, 1e-5);
      EXPECT_NEAR(grad.head<2>().norm(), 0.0, 1e-5);
      ASSERT_TRUE(view.distance({0.3, -0.2, -0.02}, &d));
      EXPECT_NEAR(d, -0.02, 1e-6);
    } else {
      EXPECT_LT(d, 0.0);  // unknown space is an obstacle
    }
  }
  // Observed free space stays free under the occupied policy.
  LocalMapper::Config cfg = smallConfig();
  cfg.unknown_as = "occupied";
  LocalMapper mapper(cfg);
  std::string err;
  ASSERT_TRUE(mapper.integrate(cloudOf(wall(2.0), {0.0, 0.0, 1.5}, 1.0), &err));
  std::vector<float> esdf(mapper.numVoxels());
  ASSERT_TRUE(mapper.computeEsdf(esdf.data(), esdf.size()));
  EsdfView view(esdf.data(), mapper.size(), mapper.origin(), mapper.resolution());
  double d = 0.0;
  ASSERT_TRUE(view.distance({1.05, 0.05, 1.55}, &d));
  EXPECT_GT(d, 0.0);
  ASSERT_TRUE(view.distance({-1.05, 0.05, 1.55}, &d));  // behind the sensor: never observed
  EXPECT_LT(d, 0.0);
}

TEST(LocalMapper, GivenOccupiedVoxelsWhenListedThenEveryCentreIsAnOccupiedVoxel) {
  LocalMapper mapper(smallConfig());
  std::string err;
  ASSERT_TRUE(mapper.integrate(cloudOf(wall(1.5), {0.0, 0.0, 1.5}, 1.0), &err));
  std::vector<Eigen::Vector3f> voxels;
  mapper.occupiedVoxels(&voxels);
  // The wall covers 1.2 m x 1.2 m at one voxel thickness: 12-13 voxels per side.
  EXPECT_GE(voxels.size(), 144u);
  EXPECT_LE(voxels.size(), 169u);
  for (const auto& v : voxels) {
    EXPECT_EQ(mapper.stateAt(v.cast<double>()), 1);
    EXPECT_NEAR(v.x(), 1.55f, 1e-5f);
  }
}

TEST(LocalMapper, GivenCloudsWhenSyncedThenGlobalOctomapHoldsObstaclesAndIsSavable) {
  LocalMapper::Config cfg = smallConfig();
  cfg.global_map.max_writes_per_cloud = 10;
  cfg.global_map.sweep_voxels_per_cloud = 1 << 20;
  LocalMapper mapper(cfg);
  const Eigen::Vector3d o(0.0, 0.0, 1.5);
  std::string err;
  // WHEN integrating: the OctoMap work per cloud is bounded
  ASSERT_TRUE(mapper.integrate(cloudOf(wall(1.5), o, 1.0), &err));
  EXPECT_LE(mapper.stats().octomap_writes, 10u);
  // WHEN saving: every pending change is committed, the file is written
  const std::string path = ::testing::TempDir() + "/perception_test_map.bt";
  ASSERT_TRUE(mapper.saveOctomap(path, &err)) << err;
  std::ifstream file(path, std::ios::binary | std::ios::ate);
  ASSERT_TRUE(file.good());
  EXPECT_GT(file.tellg(), 100);
  std::remove(path.c_str());
  EXPECT_EQ(mapper.globalMap().query({1.55, 0.05, 1.55}), 1);
  EXPECT_NE(mapper.globalMap().query({0.75, 0.05, 1.55}), 1);
  EXPECT_GE(mapper.globalMap().numOccupiedLeaves(), 144u);
  // WHEN the wall is observed gone and the window later moves away THEN the global map is cleared
  for (int k = 0; k < 8; ++k) {
    ASSERT_TRUE(mapper.integrate(cloudOf(wall(3.0), o, 2.0 + k), &err));
  }
  EXPECT_EQ(mapper.stateAt({1.55, 0.05, 1.55}), 0);
  mapper.recenter({30.0, 0.0, 1.5});  // every voxel leaves: all changes are committed
  mapper.globalMap().finalize();
  EXPECT_EQ(mapper.globalMap().query({1.55, 0.05, 1.55}), 0);
  EXPECT_EQ(mapper.globalMap().query({3.05, 0.05, 1.55}), 1);
  EXPECT_EQ(mapper.stateAt({30.05, 0.05, 1.55}), -1);
  EXPECT_FALSE(mapper.saveOctomap("/nonexistent-dir/x.bt", &err));
}

}  // namespace
}  // namespace trustfly::perception
