// The trust model's safety and visibility (eqs. 10-15) on the field the services give it: the
// simulator's depth frames integrated by perception into the local ESDF. They measure the trees
// as perceived, not the ground: compared with the paper's formulas on exact trunk geometry, and
// with the synthetic pilot's own field (the same geometric definition). And the selection of
// eq. (25) with the real trust predictor on such fields.
#include "trustfly/common/esdf_view.hpp"
#include "trustfly/mission/mission.hpp"
#include "trustfly/simulator/forest_generator.hpp"
#include "trustfly/simulator/simulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace trustfly::mission {
namespace {

const MissionConfigs& configs() {
  static const MissionConfigs c = loadMissionConfigs(TRUSTFLY_SOURCE_ROOT);
  return c;
}

ForestWorld worldWith(const std::vector<Tree>& trees) {
  ForestWorld world;
  world.trees = trees;
  return world;
}

// The ESDF perception publishes after looking from `position` along yaw 0, in the world `world`
// (a few frames, as the 20 Hz loop integrates them while hovering). `shadow_m` < 0 keeps the
// shipped unknown_near_obstacle_m (unknown space next to a seen obstacle counts as occupied:
// a trunk's unseen flank); 0 compares the field with exact geometry.
class PerceivedEsdf {
 public:
  PerceivedEsdf(const ForestWorld& world, const Eigen::Vector3d& position, bool ground_in_esdf,
                double shadow_m = 0.0)
      : esdf_(perception::kLocalEsdfCapacityFloats) {
    perception::LocalMapper::Config map = configs().perception.local_map;
    map.global_map.enabled = false;
    map.ground_as_obstacle = ground_in_esdf;
    if (shadow_m >= 0.0) map.unknown_near_obstacle_m = shadow_m;
    PerceptionStage perception(map);
    simulator::Simulator sim(configs().simulator, world);
    sim.resetHover(position, 0.0);
    simulator::DepthFrame frame;
    std::string error;
    for (int i = 0; i < 3; ++i) {
      sim.captureDepth(&frame);
      EXPECT_TRUE(perception.integrate(0.05 * i, frame.position_W, frame.points_W.front().data(),
                                       frame.points_W.size(), frame.position_W, &error))
          << error;
    }
    EXPECT_TRUE(perception.computeEsdf(0.1, 1, esdf_.data(), esdf_.size(), &meta_));
    EXPECT_TRUE(view_.reset(esdf_.data(), meta_.size, meta_.origin_W, meta_.resolution_m));
  }
  const EsdfView& field() const { return view_; }

 private:
  std::vector<float> esdf_;
  EsdfMeta meta_;
  EsdfView view_;
};

const trust::TrustConfig& trustConfig() { return configs().trust; }

// Eqs. (13)-(15) written out for a vehicle at p looking along yaw 0 (target c = p + L x), with
// Xi(c_i) the exact distance to the trunks (infinite vertical cylinders) and, optionally, to the
// ground plane z = 0.
double analyticVisibility(const Eigen::Vector3d& p, const std::vector<Tree>& trees, bool ground) {
  const trust::TrustConfig& c = trustConfig();
  double occluded = 0.0, total = 0.0;
  for (int i = 1; i <= c.visibility_spheres; ++i) {
    const double psi = static_cast<double>(i) / c.visibility_spheres;
    const Eigen::Vector3d centre = p + psi * c.visibility_range_m * Eigen::Vector3d::UnitX();
    const double r = c.visibility_rho * psi * c.visibility_range_m;
    double xi = ground ? centre.z() : 1e9;
    for (const Tree& t : trees) {
      xi = std::min(xi, std::hypot(centre.x() - t.x_m, centre.y() - t.y_m) - t.radius_m);
    }
    xi = std::max(xi, 0.0);
    occluded += std::max(0.0, r * r - xi * xi);
    total += r * r;
  }
  return 1.0 - occluded / total;
}

TEST(TrustMetrics, HoveringInOpenSpaceGivesFullSafetyAndVisibility) {
  // GIVEN a vehicle hovering at 1 m with no tree in range; its camera sees the ground
  const Eigen::Vector3d p(5.0, 0.0, 1.0);
  const PerceivedEsdf esdf(worldWith({}), p, false, -1.0);
  // WHEN the trust model samples it
  const auto f = trust::sampleFactors(trustConfig(), p, Eigen::Vector3d::Zero(), 0.0, esdf.field());
  // THEN S = 1 and F = 1 exactly: the ground is not an obstacle for trust
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->safety, 1.0);
  EXPECT_EQ(f->visibility, 1.0);
}

TEST(TrustMetrics, WithTheGroundInTheFieldVisibilityWouldMeasureAltitude) {
  // The field that includes the ground plane caps F at 1 m altitude at the analytic value of the
  // ground alone (~0.36 with the paper's N = 20, rho = 0.8, L = 3 m): why the trust model reads
  // the obstacle-only field.
  const Eigen::Vector3d p(5.0, 0.0, 1.0);
  const PerceivedEsdf esdf(worldWith({}), p, true, -1.0);
  const auto f = trust::sampleFactors(trustConfig(), p, Eigen::Vector3d::Zero(), 0.0, esdf.field());
  ASSERT_TRUE(f.has_value());
  const double ground_only = analyticVisibility(p, {}, true);
  EXPECT_NEAR(ground_only, 0.36, 0.02);
  EXPECT_NEAR(f->visibility, ground_only, 0.02);
}

TEST(TrustMetrics, ATrunkAheadLowersVisibilityByTheAnalyticAmount) {
  // GIVEN a trunk 2 m ahead, 0.8 m to the left of the view axis, seen by the camera
  const Eigen::Vector3d p(5.0, 0.0, 1.2);
  const std::vector<Tree> trees = {{7.0, 0.8, 0.3, 4.0}};
  const PerceivedEsdf esdf(worldWith(trees), p, false);
  // WHEN F is sampled on the perceived ESDF
  const auto f = trust::sampleFactors(trustConfig(), p, Eigen::Vector3d::Zero(), 0.0, esdf.field());
  ASSERT_TRUE(f.has_value());
  // THEN it is the value of eqs. (13)-(15) on the exact trunk, within the voxel discretisation
  const double expected = analyticVisibility(p, trees, false);
  ASSERT_LT(expected, 0.95) << "the scene must occlude part of the view";
  EXPECT_NEAR(f->visibility, expected, 0.04);
  EXPECT_NEAR(1.0 - f->visibility, 1.0 - expected, 0.2 * (1.0 - expected));
  // AND the pilot's own field (its perceived trunks, exact) gives the same F
  std::vector<op::PerceivedTree> seen(1);
  seen[0].x_m = trees[0].x_m;
  seen[0].y_m = trees[0].y_m;
  seen[0].radius_m = trees[0].radius_m;
  const op::PerceivedForestField pilot_field(&seen);
  EXPECT_NEAR(trust::visibilityFactor(trustConfig(), p, 0.0, pilot_field), expected, 1e-9);
}

TEST(TrustMetrics, FlyingAtATrunkLowersSafetyAsEquation12Says) {
  // GIVEN a trunk straight ahead whose surface is 1.5 m from the vehicle
  const Eigen::Vector3d p(5.0, 0.0, 1.2);
  const double radius = 0.25, gap = 1.5;
  const std::vector<Tree> trees = {{p.x() + gap + radius, 0.0, radius, 4.0}};
  const PerceivedEsdf esdf(worldWith(trees), p, false);
  const double gamma = trustConfig().safety_gamma_s2pm;
  for (const double speed : {0.5, 1.0, 1.5}) {
    // WHEN the vehicle flies at it at `speed`
    const auto f = trust::sampleFactors(trustConfig(), p, Eigen::Vector3d(speed, 0.0, 0.0), 0.0,
                                        esdf.field());
    ASSERT_TRUE(f.has_value());
    // THEN S = exp(-gamma v_d^2 / (2 dd)) with v_d = speed and dd = the clearance (eq. 12)
    EXPECT_NEAR(f->clearance_m, gap, 0.06) << speed;
    EXPECT_NEAR(f->safety, std::exp(-gamma * speed * speed / (2.0 * gap)), 0.03) << speed;
    // AND receding from it does not lower S (approach only)
    const auto away = trust::sampleFactors(trustConfig(), p, Eigen::Vector3d(-speed, 0.0, 0.0),
                                           0.0, esdf.field());
    ASSERT_TRUE(away.has_value());
    EXPECT_EQ(away->safety, 1.0) << speed;
  }
  // With the shipped perception the unseen flank of the trunk counts as occupied up to
  // unknown_near_obstacle_m: the clearance the trust model reads is smaller by at most that.
  const PerceivedEsdf shipped(worldWith(trees), p, false, -1.0);
  const auto f = trust::sampleFactors(trustConfig(), p, Eigen::Vector3d::Zero(), 0.0,
                                      shipped.field());
  ASSERT_TRUE(f.has_value());
  const double shadow = configs().perception.local_map.unknown_near_obstacle_m;
  EXPECT_LE(f->clearance_m, gap + 0.06);
  EXPECT_GE(f->clearance_m, gap - shadow - 0.06);
}

// Eq. (25) with the real predictor (the trust model run along each candidate from the current
// trust state, on the perceived ESDF): over scenes in a dense forest, the trust term changes the
// choice in some scenes, and wherever it does, the candidate chosen instead has a larger
// predicted trust and a larger distance cost (argmin of D - w_T T against argmin of D), and the
// planner reports it (trust_decided, trust_spread).
TEST(TrustSelection, TheTrustTermPicksHigherPredictedTrustWhereItChangesTheChoice) {
  const planner::PlannerConfig& shipped = configs().planner;
  ASSERT_GT(shipped.selection.trust_weight, 0.0);
  planner::PlannerConfig without = shipped;
  without.selection.trust_weight = 0.0;
  const double w_t = shipped.selection.trust_weight;
  const ForestWorld world = simulator::generateForest(simulator::ForestDensity::kDense, 3);
  // A trust state as in flight: five updates done, three quarters of the next window filled.
  TrustSnapshot trust;
  trust.k = 5;
  trust.trust = 0.62;
  trust.capability = 0.8;
  trust.performance = 0.7;
  trust.performance_safety = 0.9;
  trust.performance_visibility = 0.5;
  trust.since_update_count = 15;
  for (int i = 0; i < trust.since_update_count; ++i) {
    trust.safety_since_update[static_cast<size_t>(i)] = 0.9;
    trust.visibility_since_update[static_cast<size_t>(i)] = 0.5;
  }
  int scenes = 0, decided = 0;
  for (double x = 6.0; x <= 40.0; x += 2.0) {
    for (const double y : {-6.0, -4.0, -2.0, 0.0, 2.0, 4.0, 6.0}) {
      const Eigen::Vector3d p(x, y, 1.2);
      bool inside = false;
      for (const Tree& t : world.trees) {
        inside = inside || std::hypot(t.x_m - p.x(), t.y_m - p.y()) < t.radius_m + 0.8;
      }
      if (inside) continue;  // start states clear of trunks
      const PerceivedEsdf esdf(world, p, false, -1.0);
      planner::PlannerInput input;
      input.start.state.position_W = p;
      input.start.state.velocity_W = Eigen::Vector3d(1.2, 0.0, 0.0);
      input.command = {1.5, 0.0, 0.0};
      input.trust = trust.trust;
      input.field = &esdf.field();
      TrustModelPredictor predictor(configs().trust);
      predictor.reset(trustStateFrom(configs().trust, trust), &esdf.field());
      input.trust_predictor = &predictor;
      planner::Planner with_trust(shipped), by_distance(without);
      const planner::PlanResult a = with_trust.plan(input);
      const planner::PlanResult b = by_distance.plan(input);
      if (a.status.selected_node <= 0 || b.status.selected_node <= 0) continue;
      ++scenes;
      ASSERT_EQ(a.status.tree_nodes, b.status.tree_nodes) << "same tree for the same inputs";
      EXPECT_TRUE(std::isfinite(a.status.trust_spread));
      EXPECT_GE(a.status.trust_spread, 0.0);
      const int chosen = a.status.selected_node, nearest = b.status.selected_node;
      const auto& d = by_distance.lastSelectionCosts();    // D(n) = w_L dL + w_U dU
      const auto& cost = with_trust.lastSelectionCosts();  // D(n) - w_T T(n)
      // A tie in D between different nodes is no change of choice.
      const bool changed = d[chosen] > d[nearest];
      EXPECT_EQ(a.status.trust_decided, changed) << "scene " << x << ", " << y;
      EXPECT_GE(d[chosen], d[nearest]);
      if (!changed) continue;
      ++decided;
      const double trust_chosen = (d[chosen] - cost[chosen]) / w_t;
      const double trust_nearest = (d[nearest] - cost[nearest]) / w_t;
      EXPECT_NEAR(trust_chosen, a.status.predicted_trust, 1e-9);
      EXPECT_GT(trust_chosen, trust_nearest) << "scene " << x << ", " << y;
      EXPECT_GE(d[chosen], d[nearest]) << "scene " << x << ", " << y;
    }
  }
  std::printf("scenes %d, trust term changed the choice in %d\n", scenes, decided);
  EXPECT_GE(scenes, 20);
  EXPECT_GE(decided, 1) << "the trust term never changed the choice: it is inert";
}

}  // namespace
}  // namespace trustfly::mission
