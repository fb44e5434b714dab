#include "trustfly/simulator/collision_checker.hpp"
#include "trustfly/simulator/depth_sensor.hpp"
#include "trustfly/simulator/forest_generator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace trustfly::simulator {
namespace {

DepthSensorConfig noiseless() {
  DepthSensorConfig c;
  c.noise_stddev_m = 0.0;
  return c;
}

// Independent reference: sphere tracing on the exact signed distance of the scene (union of
// finite cylinders and the ground half-space). Returns 1 hit, 0 no hit, -1 undecided (grazing).
int sphereTrace(const ForestWorld& w, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                double max_range, double* range) {
  // Trees farther than the range cannot be hit within it; leaving them out keeps the SDF a
  // valid lower bound along the part of the ray that matters.
  std::vector<Tree> near;
  for (const Tree& tree : w.trees) {
    if (std::hypot(tree.x_m - o.x(), tree.y_m - o.y()) <= max_range + tree.radius_m + 1e-9) {
      near.push_back(tree);
    }
  }
  double t = 0.0;
  for (int k = 0; k < 4000; ++k) {
    const Eigen::Vector3d p = o + t * d;
    double sdf = p.z();
    for (const Tree& tree : near) sdf = std::min(sdf, pointCylinderDistance(p, tree));
    if (sdf < 1e-9) {
      *range = t;
      return t <= max_range ? 1 : 0;
    }
    t += sdf;
    if (t > max_range + 1e-6) return 0;
  }
  return -1;
}

TEST(SimDepthSensor, SingleTreeOnAxisGivesDistanceMinusRadius) {
  // GIVEN one trunk 5 m ahead of a level camera at 1 m altitude
  ForestWorld w;
  w.trees.push_back(Tree{6.6, 0.0, 0.3, 4.0});
  DepthSensorConfig c = noiseless();
  c.width_px = 161;  // odd: a centre column looks exactly along +x
  c.height_px = 97;
  DepthSensor sensor(c);
  DepthFrame frame;
  // WHEN capturing from (1.5, 0, 1) with yaw 0 (camera at x = 1.6)
  sensor.capture(w, {1.5, 0.0, 1.0}, Eigen::Quaterniond::Identity(), 2.0, &frame);
  // THEN the centre ray hits the trunk at x = 6.6 - 0.3 and the frame carries the pose
  EXPECT_DOUBLE_EQ(frame.time_s, 2.0);
  EXPECT_NEAR((frame.position_W - Eigen::Vector3d(1.6, 0.0, 1.0)).norm(), 0.0, 1e-12);
  bool found = false;
  for (const auto& p : frame.points_W) {
    if (std::abs(p.y()) < 1e-6f && std::abs(p.z() - 1.0f) < 1e-6f) {
      EXPECT_NEAR(p.x(), 6.3, 1e-5);
      found = true;
    }
  }
  EXPECT_TRUE(found);
  // AND every point lies on the trunk surface or on the ground
  for (const auto& p : frame.points_W) {
    const double on_trunk = std::abs(std::hypot(p.x() - 6.6, p.y()) - 0.3);
    EXPECT_TRUE(on_trunk < 1e-5 || std::abs(p.z()) < 1e-5) << p.transpose();
  }
}

TEST(SimDepthSensor, EveryRayMatchesBruteForceAndSphereTracingInTheDenseForest) {
  // GIVEN the dense forest and a few vehicle poses (level and tilted body, both camera modes)
  const ForestWorld w = generateForest(ForestDensity::kDense, 3);
  for (const bool tilt : {false, true}) {
    DepthSensorConfig c = noiseless();
    c.follow_body_tilt = tilt;
    c.width_px = 80;  // fewer rays keep the sphere-tracing reference fast
    c.height_px = 48;
    DepthSensor sensor(c);
    const Eigen::Quaterniond attitudes[] = {
        Eigen::Quaterniond::Identity(),
        Eigen::Quaterniond(Eigen::AngleAxisd(2.5, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()) *
                           Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitX()))};
    const Eigen::Vector3d positions[] = {{20.0, 0.5, 1.2}, {45.0, -6.0, 2.5}};
    for (int k = 0; k < 2; ++k) {
      DepthFrame frame;
      sensor.capture(w, positions[k], attitudes[k], 0.0, &frame);
      Eigen::Vector3d origin;
      Eigen::Quaterniond q_WC;
      sensor.cameraPose(positions[k], attitudes[k], &origin, &q_WC);
      size_t next = 0;
      int hits = 0, undecided = 0;
      for (int v = 0; v < c.height_px; ++v) {
        for (int u = 0; u < c.width_px; ++u) {
          const Eigen::Vector3d d = q_WC * sensor.rayDirection_C(u, v);
          RayHit hit;
          const bool brute = DepthSensor::castBruteForce(w, origin, d, c.max_range_m, &hit);
          double traced = 0.0;
          const int trace = sphereTrace(w, origin, d, c.max_range_m, &traced);
          if (trace < 0) {
            ++undecided;
          } else {
            // THEN the analytic intersection agrees with the independent sphere tracer
            EXPECT_EQ(brute, trace == 1) << u << "," << v;
            if (brute && trace == 1) {
              EXPECT_NEAR(hit.range_m, traced, 1e-5);
            }
          }
          if (!brute) continue;
          ++hits;
          // AND the sensor returned exactly this point, in pixel order
          ASSERT_LT(next, frame.points_W.size());
          const Eigen::Vector3d expected = origin + hit.range_m * d;
          EXPECT_LT((frame.points_W[next].cast<double>() - expected).norm(), 1e-4);
          ++next;
        }
      }
      EXPECT_EQ(next, frame.points_W.size()) << "no extra points";
      EXPECT_GT(hits, c.width_px * c.height_px / 4) << "the scene is mostly hit";
      EXPECT_LT(undecided, c.width_px * c.height_px / 100);
    }
  }
}

TEST(SimDepthSensor, NoPointBeyondRangeEvenWithNoise) {
  // GIVEN a noisy sensor with a short range over the dense forest
  const ForestWorld w = generateForest(ForestDensity::kDense, 5);
  DepthSensorConfig c;
  c.noise_stddev_m = 0.05;
  c.max_range_m = 4.0;
  DepthSensor sensor(c);
  DepthFrame frame;
  for (double x = 5.0; x < 65.0; x += 7.5) {
    sensor.capture(w, {x, 0.0, 1.5}, Eigen::Quaterniond::Identity(), 0.0, &frame);
    // THEN every point is within range of the camera, and the clouds are not empty
    EXPECT_FALSE(frame.points_W.empty());
    for (const auto& p : frame.points_W) {
      EXPECT_LE((p.cast<double>() - frame.position_W).norm(), 4.0 + 1e-5);
    }
  }
  // AND the default resolution casts 15360 rays
  EXPECT_EQ(sensor.rayCount(), 15360);
  EXPECT_EQ(frame.rays_cast, 15360);
}

TEST(SimDepthSensor, LevelCameraTakesOnlyTheYawAndTiltCameraTheFullAttitude) {
  // GIVEN a pitched and rolled body with yaw 0.7 rad
  const Eigen::Quaterniond q_WB(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()));
  const Eigen::Vector3d p(5.0, 1.0, 1.0);
  DepthSensorConfig c = noiseless();
  Eigen::Vector3d origin;
  Eigen::Quaterniond q_WC;
  // WHEN the camera is level THEN its pose is the yaw rotation and the offset turns with it
  DepthSensor(c).cameraPose(p, q_WB, &origin, &q_WC);
  EXPECT_LT(
      q_WC.angularDistance(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()))),
      1e-12);
  EXPECT_LT((origin - (p + 0.1 * Eigen::Vector3d(std::cos(0.7), std::sin(0.7), 0.0))).norm(),
            1e-12);
  // WHEN it follows the body THEN it is the body attitude
  c.follow_body_tilt = true;
  DepthSensor(c).cameraPose(p, q_WB, &origin, &q_WC);
  EXPECT_LT(q_WC.angularDistance(q_WB), 1e-12);
}

TEST(SimDepthSensor, NoiseIsSeededAndReproducible) {
  const ForestWorld w = generateForest(ForestDensity::kMedium, 2);
  DepthSensorConfig c;
  c.noise_stddev_m = 0.02;
  DepthSensor a(c), b(c);
  DepthFrame fa, fb;
  a.capture(w, {10.0, 0.0, 1.0}, Eigen::Quaterniond::Identity(), 0.0, &fa);
  b.capture(w, {10.0, 0.0, 1.0}, Eigen::Quaterniond::Identity(), 0.0, &fb);
  ASSERT_EQ(fa.points_W.size(), fb.points_W.size());
  for (size_t i = 0; i < fa.points_W.size(); ++i) EXPECT_EQ(fa.points_W[i], fb.points_W[i]);
}

TEST(SimDepthSensor, RayCylinderEdgeCases) {
  const Tree tree{0.0, 0.0, 0.5, 3.0};
  double t = 0.0;
  // A ray over the top misses; a ray from above hits the cap; a ray from inside does not hit.
  EXPECT_FALSE(intersectTree({-5.0, 0.0, 3.5}, {1.0, 0.0, 0.0}, tree, 100.0, &t));
  ASSERT_TRUE(intersectTree({0.0, 0.0, 5.0}, {0.0, 0.0, -1.0}, tree, 100.0, &t));
  EXPECT_NEAR(t, 2.0, 1e-12);
  EXPECT_FALSE(intersectTree({0.1, 0.0, 1.0}, {1.0, 0.0, 0.0}, tree, 100.0, &t));
  // A ray pointing away misses; a tangent ray at exactly the radius touches at the tangent point.
  EXPECT_FALSE(intersectTree({-5.0, 0.0, 1.0}, {-1.0, 0.0, 0.0}, tree, 100.0, &t));
  ASSERT_TRUE(intersectTree({-5.0, 0.5, 1.0}, {1.0, 0.0, 0.0}, tree, 100.0, &t));
  EXPECT_NEAR(t, 5.0, 1e-9);
  // A hit beyond max_t is not reported.
  EXPECT_FALSE(intersectTree({-5.0, 0.0, 1.0}, {1.0, 0.0, 0.0}, tree, 4.0, &t));
}

}  // namespace
}  // namespace trustfly::simulator
