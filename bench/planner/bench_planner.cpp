// Planner cycle benchmark (SPEC section 7): per-stage p50/p99 (tree, selection,
// optimisation, total) of planning cycles in sparse / medium / dense forests (50 / 100 / 200
// trees), single thread. Closed loop: the vehicle follows each published trajectory for one
// 50 ms cycle; the operator holds 2 m/s forward and corrects the yaw rate now and then.
// Headline: dense_total_ms_p50 (goal <= 5 ms), dense_total_ms_p99 (goal <= 20 ms).
// Stage figures are CPU time of the planning thread ("on one core"): the machine this runs on is
// shared, and wall time there measures the neighbours. Wall-time totals are reported beside them
// (*_total_wall_ms_*).
#include <trustfly/bench/report.hpp>
#include <trustfly/planner/planner.hpp>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "analytic_forest.hpp"

using namespace trustfly;
using namespace trustfly::planner;

namespace {

// Cheap stand-in for the trust library (its own cost is benchmarked by `bench trust`): trust
// rises with the mean speed along the candidate.
class SpeedTrust : public TrustPredictor {
 public:
  double predictAverageTrust(const CandidateSamples& s) const override {
    double sum = 0.0;
    for (const Eigen::Vector3d& v : s.velocity_W) sum += v.norm();
    return s.size() > 0 ? std::min(1.0, sum / s.size() / 2.0) : 0.0;
  }
};

struct Samples {
  std::vector<double> tree, selection, optimization, total, nodes;  // CPU time [ms]
  std::vector<double> wall_total;                                   // wall time [ms]
  int cycles{0};
  int published{0};
  int fallbacks{0};
};

}  // namespace

int main(int argc, char** argv) {
  bench::Report report("planner");
  const int forests = 2;
  const int starts_per_forest = 8;
  const int cycles_per_start = 40;
  const PlannerConfig config;
  Planner planner(config);
  SpeedTrust trust;
  const std::pair<const char*, int> densities[] = {{"sparse", 50}, {"medium", 100}, {"dense", 200}};
  for (const auto& [name, trees] : densities) {
    Samples s;
    for (int forest = 0; forest < forests; ++forest) {
      const planner::testing::AnalyticForestField exact(
          planner::testing::randomForest(trees, 1000u + static_cast<unsigned>(forest)));
      planner::testing::WindowedField window(exact);
      std::mt19937_64 rng(7u + static_cast<unsigned>(forest));
      std::uniform_real_distribution<double> ux(3.0, 50.0), uy(-7.0, 7.0), uw(-0.5, 0.5);
      int started = 0;
      while (started < starts_per_forest) {
        FlatOutput measured;
        measured.position_W = {ux(rng), uy(rng), 1.5};
        double d = 0.0;
        if (!exact.distance(measured.position_W, &d) || d < 0.6) continue;
        ++started;
        measured.velocity_W = {1.0, 0.0, 0.0};
        double yaw = 0.0, now = 0.0;
        Trajectory current;
        UnicycleCommand command{2.0, 0.0, 0.0};
        for (int cycle = 0; cycle < cycles_per_start; ++cycle) {
          if (cycle % 10 == 9) command.yaw_rate_radps = uw(rng);
          const StartState start = replanStartState(current, now, 0.02, measured, yaw);
          window.setCenter(start.state.position_W);
          PlannerInput in;
          in.start = start;
          in.command = command;
          in.current = &current;
          in.trust = 0.4 + 0.5 * std::sin(0.1 * cycle) * std::sin(0.1 * cycle);
          in.field = &window;
          in.trust_predictor = &trust;
          const PlanResult r = planner.plan(in);
          ++s.cycles;
          s.tree.push_back(r.status.tree_cpu_ms);
          s.selection.push_back(r.status.selection_cpu_ms);
          s.optimization.push_back(r.status.optimization_cpu_ms);
          s.total.push_back(r.status.total_cpu_ms);
          s.wall_total.push_back(r.status.total_ms);
          s.nodes.push_back(r.status.tree_nodes);
          if (r.has_trajectory) {
            ++s.published;
            s.fallbacks += r.status.fallback != Fallback::kNone ? 1 : 0;
            current = r.trajectory;
          }
          now += 0.05;
          if (const auto f = current.empty() ? std::nullopt : current.flatOutputClamped(now)) {
            measured = *f;
            if (f->velocity_W.head<2>().norm() > 0.1) {
              yaw = std::atan2(f->velocity_W.y(), f->velocity_W.x());
            }
          }
        }
      }
    }
    const std::string n = name;
    const std::pair<const char*, const std::vector<double>*> stages[] = {
        {"tree", &s.tree},
        {"selection", &s.selection},
        {"optimization", &s.optimization},
        {"total", &s.total}};
    for (const auto& [stage, values] : stages) {
      report.metric(n + "_" + stage + "_ms_p50", bench::percentile(*values, 50));
      report.metric(n + "_" + stage + "_ms_p99", bench::percentile(*values, 99));
    }
    report.metric(n + "_total_wall_ms_p50", bench::percentile(s.wall_total, 50));
    report.metric(n + "_total_wall_ms_p99", bench::percentile(s.wall_total, 99));
    report.metric(n + "_tree_nodes_p50", bench::percentile(s.nodes, 50));
    report.metric(n + "_fallback_fraction",
                  s.published > 0 ? double(s.fallbacks) / s.published : 1.0);
    report.row(
        {{"forest", n + " (" + std::to_string(trees) + " trees)"},
         {"cycles", std::to_string(s.cycles)},
         {"tree p50/p99 ms (cpu)", bench::Report::fmt(bench::percentile(s.tree, 50)) + " / " +
                                       bench::Report::fmt(bench::percentile(s.tree, 99))},
         {"selection p50/p99 ms", bench::Report::fmt(bench::percentile(s.selection, 50)) + " / " +
                                      bench::Report::fmt(bench::percentile(s.selection, 99))},
         {"optimisation p50/p99 ms", bench::Report::fmt(bench::percentile(s.optimization, 50)) +
                                         " / " +
                                         bench::Report::fmt(bench::percentile(s.optimization, 99))},
         {"total p50/p99 ms", bench::Report::fmt(bench::percentile(s.total, 50)) + " / " +
                                  bench::Report::fmt(bench::percentile(s.total, 99))},
         {"total wall p50/p99 ms", bench::Report::fmt(bench::percentile(s.wall_total, 50)) + " / " +
                                       bench::Report::fmt(bench::percentile(s.wall_total, 99))},
         {"nodes p50", bench::Report::fmt(bench::percentile(s.nodes, 50), 0)},
         {"published", std::to_string(s.published)},
         {"fallbacks", std::to_string(s.fallbacks)}});
  }
  return report.finish(argc, argv);
}
