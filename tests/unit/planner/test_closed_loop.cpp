// Planner closed loop on a fixed dense forest (200 trees in 70 x 20 m) seen through the local
// ESDF window: from 30 random starts, plan at 20 Hz while advancing along the published
// trajectory. Every published trajectory must keep clearance >= the vehicle radius (checked
// densely against the exact field), stay in the altitude band, respect the dynamic limits and be
// finite. Also: w_T > 0 moves the selection toward higher predicted trust.
#include <trustfly/planner/planner.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analytic_forest.hpp"

namespace trustfly::planner {
namespace {

using testing::AnalyticForestField;
using testing::WindowedField;

// Fake trust: the mean of clamp(clearance / 1 m, 0, 1) along the candidate (trust rises with
// clearance), evaluated on the exact field.
class ClearanceTrust : public TrustPredictor {
 public:
  explicit ClearanceTrust(const DistanceField& field) : field_(field) {}
  double predictAverageTrust(const CandidateSamples& s) const override {
    double sum = 0.0;
    for (const Eigen::Vector3d& p : s.position_W) {
      double d = 0.0;
      if (!field_.distance(p, &d)) d = 0.0;
      sum += std::clamp(d / 1.0, 0.0, 1.0);
    }
    return s.size() > 0 ? sum / s.size() : 0.0;
  }

 private:
  const DistanceField& field_;
};

struct Extremes {
  double min_clearance_m{1e9};
  double min_z_m{1e9};
  double max_z_m{-1e9};
  double max_v{0.0};
  double max_a{0.0};
  double max_j{0.0};
  bool finite{true};
};

void scan(const Trajectory& traj, const DistanceField& exact, Extremes* e) {
  for (double t = traj.startTime(); t <= traj.endTime(); t += 0.005) {
    const auto f = traj.flatOutput(t);
    if (!f || !f->position_W.allFinite() || !f->velocity_W.allFinite()) {
      e->finite = false;
      continue;
    }
    double d = 0.0;
    if (exact.distance(f->position_W, &d)) e->min_clearance_m = std::min(e->min_clearance_m, d);
    e->min_z_m = std::min(e->min_z_m, f->position_W.z());
    e->max_z_m = std::max(e->max_z_m, f->position_W.z());
    e->max_v = std::max(e->max_v, f->velocity_W.norm());
    e->max_a = std::max(e->max_a, f->acceleration_W.norm());
    e->max_j = std::max(e->max_j, f->jerk_W.norm());
  }
}

TEST(PlannerClosedLoop, PublishedTrajectoriesKeepClearanceAndLimitsInADenseForest) {
  // GIVEN a dense forest, the windowed ESDF view and the default planner
  const AnalyticForestField exact(testing::randomForest(200, 2025));
  WindowedField window(exact);
  PlannerConfig config;
  Planner planner(config);
  ClearanceTrust trust(exact);
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> ux(5.0, 55.0), uy(-7.0, 7.0), uz(0.8, 2.2),
      uyaw(-0.6, 0.6), uw(-0.4, 0.4), uv(1.0, 2.0);
  Extremes e;
  int plans = 0, published = 0, fallbacks = 0, optimised = 0;
  double progress_m = 0.0;
  int starts = 0;
  while (starts < 30) {
    FlatOutput s;
    s.position_W = {ux(rng), uy(rng), uz(rng)};
    double d0 = 0.0;
    if (!exact.distance(s.position_W, &d0) || d0 < 1.5) continue;  // start in free space
    ++starts;
    const double yaw0 = uyaw(rng);
    UnicycleCommand command{uv(rng), uw(rng), 0.0};
    if (starts % 2 == 0) {  // half the starts already fly at the commanded speed
      s.velocity_W =
          command.forward_velocity_mps * Eigen::Vector3d(std::cos(yaw0), std::sin(yaw0), 0.0);
    }
    Trajectory current;
    double now = 0.0;
    FlatOutput measured = s;
    double yaw = yaw0;
    const Eigen::Vector3d origin = s.position_W;
    // WHEN planning 30 cycles at 20 Hz while the vehicle follows the published trajectory
    for (int cycle = 0; cycle < 30; ++cycle) {
      if (cycle % 8 == 7) command.yaw_rate_radps = uw(rng);  // the operator corrects now and then
      const StartState start = replanStartState(current, now, 0.02, measured, yaw);
      window.setCenter(start.state.position_W);
      PlannerInput in;
      in.start = start;
      in.command = command;
      in.current = &current;
      in.trust = 0.3 + 0.05 * cycle;
      in.field = &window;
      in.trust_predictor = &trust;
      const PlanResult r = planner.plan(in);
      ++plans;
      if (r.has_trajectory) {
        ++published;
        fallbacks += r.status.fallback != Fallback::kNone ? 1 : 0;
        optimised += r.status.fallback == Fallback::kNone ? 1 : 0;
        ASSERT_TRUE(r.trajectory.isValid());
        ASSERT_LE(r.trajectory.pieces().size(), static_cast<size_t>(kMaxTrajectoryPieces));
        // The new trajectory joins the state it was planned from.
        EXPECT_LT((*r.trajectory.evaluate(start.time_s, 0) - start.state.position_W).norm(), 1e-6);
        EXPECT_LT((*r.trajectory.evaluate(start.time_s, 1) - start.state.velocity_W).norm(), 1e-6);
        scan(r.trajectory, exact, &e);
        current = r.trajectory;
      }
      // The vehicle tracks the current trajectory perfectly for one cycle.
      now += 0.05;
      const auto f = current.empty() ? std::nullopt : current.flatOutputClamped(now);
      if (f) {
        measured = *f;
        if (f->velocity_W.head<2>().norm() > 0.1)
          yaw = std::atan2(f->velocity_W.y(), f->velocity_W.x());
      }
    }
    progress_m += (measured.position_W - origin).norm();
  }
  // THEN every published trajectory is finite, keeps clearance >= 0.2 m and respects the
  // altitude band and the dynamic limits
  EXPECT_TRUE(e.finite);
  EXPECT_GE(e.min_clearance_m, config.safety.vehicle_radius_m);
  EXPECT_GE(e.min_z_m, config.safety.min_altitude_m - 1e-9);
  EXPECT_LE(e.max_z_m, config.safety.max_altitude_m + 1e-9);
  EXPECT_LE(e.max_v, config.safety.max_velocity_mps * 1.001);
  EXPECT_LE(e.max_a, config.safety.max_acceleration_mps2 * 1.001);
  EXPECT_LE(e.max_j, config.safety.max_jerk_mps3 * 1.001);
  // AND the planner almost always publishes, mostly the optimised spline, and the vehicle moves
  EXPECT_GE(published, plans * 9 / 10) << published << "/" << plans;
  EXPECT_GE(optimised, published / 2)
      << optimised << "/" << published << " fallbacks " << fallbacks;
  EXPECT_GT(progress_m / starts, 1.0);  // 1.5 s, half of it from hover
  std::printf(
      "plans %d published %d optimised %d fallbacks %d min clearance %.3f m "
      "max v %.2f a %.2f j %.2f mean progress %.2f m\n",
      plans, published, optimised, fallbacks, e.min_clearance_m, e.max_v, e.max_a, e.max_j,
      progress_m / starts);
}

TEST(PlannerSelection, TrustWeightMovesSelectionTowardHigherPredictedTrust) {
  // GIVEN a tree right on the operator's line, 2.5 m ahead, and a clearance-based trust
  std::vector<Tree> trees = {{12.5, 0.0, 0.3, 4.0}, {14.0, 1.6, 0.3, 4.0}, {14.0, -1.6, 0.3, 4.0}};
  const AnalyticForestField field(trees);
  ClearanceTrust trust(field);
  FlatOutput s;
  s.position_W = {10.0, 0.0, 1.5};
  s.velocity_W = {1.5, 0.0, 0.0};
  PlannerInput in;
  in.start.state = s;
  in.command = {2.0, 0.0, 0.0};
  in.field = &field;
  in.trust_predictor = &trust;
  in.trust = 0.7;
  auto chosenTrust = [&](const PlannerConfig& config, int* node) {
    Planner planner(config);
    const PlanResult r = planner.plan(in);
    EXPECT_GT(r.status.candidates, 0);
    *node = r.status.selected_node;
    // Re-evaluate the fake trust on the chosen candidate path, sampled as the planner does.
    CandidateSamples samples;
    const auto& nodes = planner.tree().nodes();
    std::vector<int> chain;
    planner.tree().chainTo(*node, &chain);
    for (int n : chain) {
      const TreeNode& tn = nodes[static_cast<size_t>(n)];
      for (double t = 0.0; t <= tn.duration_s + 1e-9; t += 0.05) {
        samples.position_W.push_back(evaluatePiece(tn.coeffs_W, t, 0));
      }
    }
    return trust.predictAverageTrust(samples);
  };
  PlannerConfig without;
  without.selection.trust_weight = 0.0;
  PlannerConfig with = without;
  with.selection.trust_weight = 20.0;
  PlannerConfig unaware = with;
  unaware.mode = PlannerMode::kTrustUnaware;
  int node_without = -1, node_with = -1, node_unaware = -1;
  // WHEN selecting with w_T = 0, with w_T > 0, and in trust_unaware mode with w_T > 0
  const double t_without = chosenTrust(without, &node_without);
  const double t_with = chosenTrust(with, &node_with);
  chosenTrust(unaware, &node_unaware);
  // THEN w_T > 0 picks a different candidate with strictly higher predicted trust
  EXPECT_NE(node_with, node_without);
  EXPECT_GT(t_with, t_without + 0.01) << t_with << " vs " << t_without;
  // AND the baseline ignores w_T (same selection as w_T = 0)
  EXPECT_EQ(node_unaware, node_without);
}

TEST(PlannerSafety, NoFieldOrNonFiniteInputIsRejectedWithoutTrajectory) {
  Planner planner{PlannerConfig{}};
  const AnalyticForestField field({});
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.5};
  in.command = {1.0, 0.0, 0.0};
  PlanResult r = planner.plan(in);
  EXPECT_FALSE(r.has_trajectory);
  EXPECT_EQ(r.status.error, PlanError::kNoField);
  in.field = &field;
  in.command.yaw_rate_radps = std::nan("");
  r = planner.plan(in);
  EXPECT_FALSE(r.has_trajectory);
  EXPECT_EQ(r.status.error, PlanError::kInvalidInput);
}

TEST(PlannerSafety, WallAheadBrakesOrTurnsButNeverCollides) {
  // GIVEN a dense wall 1.2 m ahead at 2 m/s
  std::vector<Tree> wall;
  for (double y = -12.0; y <= 12.0; y += 0.45) wall.push_back(Tree{11.5, y, 0.25, 4.0});
  const AnalyticForestField field(wall);
  Planner planner{PlannerConfig{}};
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.5};
  in.start.state.velocity_W = {2.0, 0.0, 0.0};
  in.command = {2.0, 0.0, 0.0};
  in.field = &field;
  const PlanResult r = planner.plan(in);
  // THEN whatever is published keeps the clearance
  if (r.has_trajectory) {
    Extremes e;
    scan(r.trajectory, field, &e);
    EXPECT_GE(e.min_clearance_m, 0.2);
    EXPECT_LT(r.trajectory.evaluate(r.trajectory.endTime(), 0)->x(), 11.5);
  } else {
    EXPECT_EQ(r.status.error, PlanError::kNoSafeTrajectory);
  }
}

TEST(PlannerSafety, RejectedOptimisationFallsBackToTheSelectedPrimitivePath) {
  // GIVEN an optimiser pushed to violate the limits: a huge time weight, no feasibility penalty
  PlannerConfig config;
  config.trust_weights.time_weight_base = 1e6;
  config.optimizer.feasibility_weight = 0.0;
  Planner planner(config);
  const AnalyticForestField field(testing::randomForest(100, 5));
  PlannerInput in;
  in.start.state.position_W = {2.0, 0.0, 1.5};
  in.start.state.velocity_W = {1.0, 0.0, 0.0};
  in.command = {2.0, 0.0, 0.0};
  in.field = &field;
  // WHEN planning
  const PlanResult r = planner.plan(in);
  // THEN the optimised spline is rejected and the selected primitive path is published: its
  // pieces are exactly the tree's primitives, and it passes the hard check
  ASSERT_TRUE(r.has_trajectory);
  EXPECT_EQ(r.status.fallback, Fallback::kPrimitivePath);
  EXPECT_EQ(r.status.rejected_because, SafetyViolation::kDynamics);
  std::vector<int> chain;
  planner.tree().chainTo(r.status.selected_node, &chain);
  ASSERT_EQ(r.trajectory.pieces().size(), chain.size());
  for (size_t i = 0; i < chain.size(); ++i) {
    EXPECT_EQ(r.trajectory.pieces()[i].coeffs_W,
              planner.tree().nodes()[static_cast<size_t>(chain[i])].coeffs_W);
  }
  SafetyChecker checker(config.safety);
  checker.setLocalMapCenter(in.start.state.position_W);
  EXPECT_EQ(checker.checkTrajectory(field, r.trajectory), SafetyViolation::kNone);
}

TEST(PlannerStartState, PredictsOnTheCurrentTrajectoryOrExtrapolatesTheMeasurement) {
  // GIVEN a current trajectory (one primitive) and a measured state
  FlatOutput s0;
  s0.position_W = {1.0, 2.0, 1.0};
  s0.velocity_W = {1.0, 0.5, 0.0};
  const PieceCoeffs c = makePrimitive(s0, 0.0, UnicycleCommand{2.0, 0.3, 0.1}, 1.5);
  const Trajectory current(10.0, {PolynomialPiece{1.5, c}});
  FlatOutput measured;
  measured.position_W = {5.0, 5.0, 1.0};
  measured.velocity_W = {0.0, 0.0, 0.0};
  // WHEN now + latency lies on the trajectory THEN the start is the predicted state there
  const StartState on = replanStartState(current, 10.5, 0.1, measured, 0.7);
  EXPECT_DOUBLE_EQ(on.time_s, 10.6);
  EXPECT_LT((on.state.position_W - evaluatePiece(c, 0.6, 0)).norm(), 1e-12);
  EXPECT_LT((on.state.snap_W - evaluatePiece(c, 0.6, 4)).norm(), 1e-12);
  const Eigen::Vector3d v = evaluatePiece(c, 0.6, 1);
  EXPECT_NEAR(on.yaw_rad, std::atan2(v.y(), v.x()), 1e-12);
  // AND after its end THEN the measurement is used, with the measured yaw when hovering
  const StartState off = replanStartState(current, 20.0, 0.1, measured, 0.7);
  EXPECT_LT((off.state.position_W - measured.position_W).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(off.yaw_rad, 0.7);
}

TEST(PlannerModes, TrustUnawareKeepsBaseWeightsWhateverTheTrust) {
  PlannerConfig config;
  config.mode = PlannerMode::kTrustUnaware;
  Planner planner(config);
  const AnalyticForestField field({});
  PlannerInput in;
  in.start.state.position_W = {10.0, 0.0, 1.5};
  in.command = {1.0, 0.0, 0.0};
  in.field = &field;
  for (double trust : {0.1, 0.6, 0.9, 1.2}) {
    in.trust = trust;
    const PlanResult r = planner.plan(in);
    EXPECT_DOUBLE_EQ(r.status.lambda_time, config.trust_weights.time_weight_base);
    EXPECT_DOUBLE_EQ(r.status.lambda_obstacle, config.trust_weights.obstacle_weight_base);
    EXPECT_TRUE(r.has_trajectory);
  }
}

}  // namespace
}  // namespace trustfly::planner
