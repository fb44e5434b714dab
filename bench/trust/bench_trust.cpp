// Forward trust prediction, as the planner runs it every cycle: 200 candidate paths of 40
// samples (2 s at Δt = 0.05 s) through a dense forest window, each costing 40 x (1 + N = 21)
// distance-field queries. The field is a local ESDF grid (12.8 x 12.8 x 3.2 m at 0.1 m,
// trilinear interpolation) filled with exact distances to 30 random trees, read through an
// EsdfView exactly as the planner's TrustModelPredictor reads the published ESDF.
//
// Variants, all in one run (the machine is shared: ratios are side by side):
//   headline   trust::predictAverageTrust(..., const DistanceField&) on the EsdfView with the
//              default TrustConfig (= services/trust/config/trust.yaml: prediction.mode fast,
//              what the planner runs): the fast kernel where the CPU has AVX-512F, else exact.
//   exact      the same with prediction.mode exact (dense-grid sphere kernel at the best SIMD
//              level the CPU has: AVX-512, AVX2 or scalar; grid_kernel_level says which); the
//              oracle: max_abs_trust_error = max |fast - exact| over the 200 candidates and the
//              200 tree leaves.
//   avx2, scalar  exact, with the kernel capped at that level (bit-identical results).
//   generic    the same model and paths through a per-query field class (inlined, `final`): the
//              per-sphere code path every non-grid field takes (the pre-kernel algorithm).
//   virtual    the per-query path through the DistanceField interface (virtual call per query).
//   nearest    per-query, nearest-voxel reads (an approximation, for reference only).
//   tree       shared prefixes: a tree whose 200 root-to-leaf paths have 40 samples each (4 edges
//              of 10, branching 5 x 5 x 4 x 2 = 330 edges), every edge predicted once from its
//              parent (predictTrustSegment); compared with the same 200 leaf paths predicted whole
//              (fast, as the planner; tree_exact: the same tree in exact mode).
// Flags: --json PATH, --repeats N (default 300), --only NAME (run one variant: for callgrind).
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "trustfly/bench/report.hpp"
#include "trustfly/common/esdf_view.hpp"
#include "trustfly/trust/trust_model.hpp"

namespace {

using trustfly::DistanceField;
using trustfly::EsdfView;
using trustfly::trust::TrustConfig;
using trustfly::trust::TrustPrediction;
using trustfly::trust::TrustState;

// CPU time of this thread [s]: the machine is shared, so wall time would count the time other
// processes hold our core; the goal is about the work done on one core.
double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// A per-query field over the same grid (not an EsdfView, so the trust model queries it once per
// sphere). distance(): EsdfView's trilinear interpolant, or the nearest voxel when `nearest`.
class QueryField final : public DistanceField {
 public:
  explicit QueryField(const EsdfView& grid) : grid_(grid) {}
  void setNearest(bool nearest) { nearest_ = nearest; }
  bool distance(const Eigen::Vector3d& p_W, double* d) const override {
    if (!nearest_) {
      return grid_.distance(p_W, d);
    }
    Eigen::Vector3i index;
    float value = 0.0f;
    if (!grid_.contains(p_W) || !grid_.voxelIndex(p_W, &index) || !grid_.voxelValue(index, &value)) {
      return false;
    }
    *d = value;
    return true;
  }
  bool distanceAndGradient(const Eigen::Vector3d& p_W, double* d,
                           Eigen::Vector3d* g) const override {
    return grid_.distanceAndGradient(p_W, d, g);
  }

 private:
  const EsdfView& grid_;
  bool nearest_ = false;
};

// Samples of an arc at 2 m/s from (p0, yaw0) with yaw rate w and climb vz, j = 0..n-1 at Δt.
void arc(const Eigen::Vector3d& p0, double yaw0, double w, double vz, int n,
         Eigen::Vector3d* positions, Eigen::Vector3d* velocities, double* yaws) {
  for (int j = 0; j < n; ++j) {
    const double t = 0.05 * j, yaw = yaw0 + w * t;
    velocities[j] = Eigen::Vector3d(2.0 * std::cos(yaw), 2.0 * std::sin(yaw), vz);
    positions[j] = p0 + (w != 0.0 ? Eigen::Vector3d((std::sin(yaw) - std::sin(yaw0)) * 2.0 / w,
                                                    (std::cos(yaw0) - std::cos(yaw)) * 2.0 / w,
                                                    vz * t)
                                  : Eigen::Vector3d(2.0 * t * std::cos(yaw0),
                                                    2.0 * t * std::sin(yaw0), vz * t));
    yaws[j] = yaw;
  }
}

struct Args {
  std::string only;
  int repeats = 300;
};

Args parseArgs(int argc, char** argv) {
  Args a;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--repeats") == 0) {
      a.repeats = std::max(1, std::atoi(argv[i + 1]));
    } else if (std::strcmp(argv[i], "--only") == 0) {
      a.only = argv[i + 1];
    }
  }
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parseArgs(argc, argv);
  constexpr int kPaths = 200, kSamples = 40;
  const int repeats = args.repeats;

  // Field: 128 x 128 x 32 voxels around the vehicle at the origin; 30 trees. Voxel (x, y, z) has
  // its centre at (-6.35, -6.35, 0.05) + 0.1 (x, y, z) (EsdfView's origin = centre of voxel 0).
  const int nx = 128, ny = 128, nz = 32;
  const Eigen::Vector3d origin_W(-6.35, -6.35, 0.05);
  std::vector<float> voxels(static_cast<size_t>(nx) * ny * nz);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> uxy(-6.0, 6.0), ur(0.15, 0.35);
  std::vector<Eigen::Vector3d> trees;  // x, y, radius
  while (trees.size() < 30) {
    const Eigen::Vector3d t(uxy(rng), uxy(rng), ur(rng));
    if (std::hypot(t.x(), t.y()) > 1.0) {  // keep the start free
      trees.push_back(t);
    }
  }
  for (int z = 0; z < nz; ++z) {
    for (int y = 0; y < ny; ++y) {
      for (int x = 0; x < nx; ++x) {
        const Eigen::Vector3d c = origin_W + 0.1 * Eigen::Vector3d(x, y, z);
        double d = 10.0;
        for (const auto& t : trees) {
          d = std::min(d, std::hypot(c.x() - t.x(), c.y() - t.y()) - t.z());
        }
        voxels[static_cast<size_t>(x) + nx * (static_cast<size_t>(y) + ny * z)] =
            static_cast<float>(d);
      }
    }
  }
  const EsdfView grid(voxels.data(), Eigen::Vector3i(nx, ny, nz), origin_W, 0.1);
  QueryField per_query(grid);

  // 200 candidate arcs: v = 2 m/s, yaw rate in [-0.75, 0.75], climb in [-0.3, 0.3] m/s.
  std::uniform_real_distribution<double> uw(-0.75, 0.75), uvz(-0.3, 0.3);
  std::vector<Eigen::Vector3d> positions(kPaths * kSamples), velocities(kPaths * kSamples);
  std::vector<double> yaws(kPaths * kSamples);
  for (int c = 0; c < kPaths; ++c) {
    const double w = uw(rng), vz = uvz(rng), yaw0 = 0.3 * uw(rng);
    const size_t k = static_cast<size_t>(c * kSamples);
    arc(Eigen::Vector3d(0.0, 0.0, 1.5), yaw0, w, vz, kSamples, &positions[k], &velocities[k],
        &yaws[k]);
  }

  // Tree: level sizes 5, 25, 100, 200 (branching 5, 5, 4, 2), edges of 10 samples; node e's
  // samples are [10 e, 10 e + 10) of the edge arrays, its parent parent[e] (-1 = root).
  constexpr int kEdgeSamples = 10;
  const int branching[4] = {5, 5, 4, 2};
  std::vector<int> parent, level_begin{0};
  std::vector<Eigen::Vector3d> edge_p, edge_v;
  std::vector<double> edge_yaw;
  {
    std::vector<int> previous{-1};
    for (int level = 0; level < 4; ++level) {
      std::vector<int> current;
      for (const int par : previous) {
        for (int b = 0; b < branching[level]; ++b) {
          const int e = static_cast<int>(parent.size());
          parent.push_back(par);
          edge_p.resize(edge_p.size() + kEdgeSamples);
          edge_v.resize(edge_v.size() + kEdgeSamples);
          edge_yaw.resize(edge_yaw.size() + kEdgeSamples);
          // Continue from the parent's last sample, one Δt on.
          Eigen::Vector3d p0(0.0, 0.0, 1.5);
          double yaw0 = 0.3 * uw(rng);
          if (par >= 0) {
            const size_t last = static_cast<size_t>(par * kEdgeSamples + kEdgeSamples - 1);
            p0 = edge_p[last] + 0.05 * edge_v[last];
            yaw0 = edge_yaw[last];
          }
          const size_t k = static_cast<size_t>(e * kEdgeSamples);
          arc(p0, yaw0, uw(rng), uvz(rng), kEdgeSamples, &edge_p[k], &edge_v[k], &edge_yaw[k]);
          current.push_back(e);
        }
      }
      previous = current;
      level_begin.push_back(static_cast<int>(parent.size()));
    }
  }
  const int edges = static_cast<int>(parent.size());
  const int leaf_begin = level_begin[3];
  // Leaf paths, concatenated (for the whole-path reference).
  std::vector<Eigen::Vector3d> leaf_p, leaf_v;
  std::vector<double> leaf_yaw;
  for (int leaf = leaf_begin; leaf < edges; ++leaf) {
    std::vector<int> chain;
    for (int e = leaf; e >= 0; e = parent[static_cast<size_t>(e)]) chain.push_back(e);
    std::reverse(chain.begin(), chain.end());
    for (const int e : chain) {
      for (int j = 0; j < kEdgeSamples; ++j) {
        const size_t k = static_cast<size_t>(e * kEdgeSamples + j);
        leaf_p.push_back(edge_p[k]);
        leaf_v.push_back(edge_v[k]);
        leaf_yaw.push_back(edge_yaw[k]);
      }
    }
  }
  const int leaves = edges - leaf_begin;

  const TrustConfig config;  // prediction.mode fast (the default)
  TrustConfig exact_config = config;
  exact_config.prediction = trustfly::trust::PredictionMode::kExact;
  const trustfly::trust::TrustModel model(config);
  TrustState start = model.initialState();
  for (int i = 0; i < 13; ++i) {  // mid-window, like a live state
    model.addSample(&start, 0.9, 0.85, 0.05 * i);
  }

  // One timed run = all 200 predictions; repeated, median reported.
  double checksum = 0.0;
  std::vector<double> wall_ms;  // of the last variant measured
  auto measure = [&](const char* name, auto&& run_once) {
    std::vector<double> ms;
    wall_ms.clear();
    if (!args.only.empty() && args.only != name) {
      return ms;
    }
    ms.reserve(static_cast<size_t>(repeats));
    for (int r = 0; r < repeats; ++r) {
      const double w0 = trustfly::bench::nowSeconds();
      const double t0 = threadCpuSeconds();
      checksum += run_once();
      ms.push_back((threadCpuSeconds() - t0) * 1e3);
      wall_ms.push_back((trustfly::bench::nowSeconds() - w0) * 1e3);
    }
    return ms;
  };
  auto paths = [&](auto&& predict_one) {
    double sum = 0.0;
    for (int c = 0; c < kPaths; ++c) {
      sum += predict_one(static_cast<size_t>(c * kSamples));
    }
    return sum;
  };
  const DistanceField& as_interface = grid;
  const DistanceField& per_query_interface = per_query;

  // (a) headline: the production entry point on the EsdfView.
  const auto headline_ms = measure("headline", [&] {
    return paths([&](size_t k) {
      return trustfly::trust::predictAverageTrust(config, start, &positions[k], &velocities[k],
                                                  &yaws[k], kSamples, as_interface);
    });
  });
  const std::vector<double> headline_wall_ms = wall_ms;
  // (a'') the exact mode (the oracle of the fast kernel).
  const auto exact_ms = measure("exact", [&] {
    return paths([&](size_t k) {
      return trustfly::trust::predictAverageTrust(exact_config, start, &positions[k],
                                                  &velocities[k], &yaws[k], kSamples,
                                                  as_interface);
    });
  });
  // (a') exact, with the sphere kernel capped at AVX2 and at scalar code.
  namespace td = trustfly::trust::detail;
  const td::GridSimd best = td::gridSimd();
  auto at_level = [&](td::GridSimd level, const char* name) {
    std::vector<double> ms;
    if (td::setGridSimd(level) == level && level != best) {
      ms = measure(name, [&] {
        return paths([&](size_t k) {
          return trustfly::trust::predictAverageTrust(exact_config, start, &positions[k],
                                                      &velocities[k], &yaws[k], kSamples,
                                                      as_interface);
        });
      });
    }
    td::setGridSimd(best);
    return ms;
  };
  const auto avx2_ms = at_level(td::GridSimd::kAvx2, "avx2");
  const auto scalar_ms = at_level(td::GridSimd::kScalar, "scalar");
  // (b) per-query, inlined (final field class).
  const auto generic_ms = measure("generic", [&] {
    return paths([&](size_t k) {
      return trustfly::trust::predictAverageTrustWith(config, start, &positions[k], &velocities[k],
                                                      &yaws[k], kSamples, per_query);
    });
  });
  // (c) per-query through the DistanceField interface.
  const auto virtual_ms = measure("virtual", [&] {
    return paths([&](size_t k) {
      return trustfly::trust::predictAverageTrust(config, start, &positions[k], &velocities[k],
                                                  &yaws[k], kSamples, per_query_interface);
    });
  });
  // (d) per-query, nearest voxel (approximation).
  per_query.setNearest(true);
  const auto nearest_ms = measure("nearest", [&] {
    return paths([&](size_t k) {
      return trustfly::trust::predictAverageTrustWith(config, start, &positions[k], &velocities[k],
                                                      &yaws[k], kSamples, per_query);
    });
  });
  per_query.setNearest(false);
  // (e) tree: every edge once from its parent's prediction (parents precede children).
  std::vector<TrustPrediction> node(static_cast<size_t>(edges));
  const TrustPrediction root = trustfly::trust::startPrediction(start);
  auto run_tree_with = [&](const TrustConfig& c) {
    for (int e = 0; e < edges; ++e) {
      const size_t k = static_cast<size_t>(e * kEdgeSamples);
      const int par = parent[static_cast<size_t>(e)];
      trustfly::trust::predictTrustSegment(c, par < 0 ? root : node[static_cast<size_t>(par)],
                                           &edge_p[k], &edge_v[k], &edge_yaw[k], kEdgeSamples,
                                           as_interface, &node[static_cast<size_t>(e)]);
    }
    double sum = 0.0;
    for (int leaf = leaf_begin; leaf < edges; ++leaf) {
      sum += node[static_cast<size_t>(leaf)].averageTrust();
    }
    return sum;
  };
  auto run_tree = [&] { return run_tree_with(config); };
  auto run_leaves_whole = [&] {
    double sum = 0.0;
    for (int i = 0; i < leaves; ++i) {
      const size_t k = static_cast<size_t>(i * 4 * kEdgeSamples);
      sum += trustfly::trust::predictAverageTrust(config, start, &leaf_p[k], &leaf_v[k],
                                                  &leaf_yaw[k], 4 * kEdgeSamples, as_interface);
    }
    return sum;
  };
  const auto tree_ms = measure("tree", run_tree);
  const auto tree_exact_ms = measure("tree_exact", [&] { return run_tree_with(exact_config); });
  const auto tree_whole_ms = measure("tree_whole", run_leaves_whole);
  // Exactness of the tree form: every leaf's average equals its whole-path prediction.
  // (Skipped with --only, so a callgrind run counts one variant only.)
  const bool verify = args.only.empty();
  if (verify) run_tree();
  int tree_mismatches = 0;
  for (int i = 0; verify && i < leaves; ++i) {
    const size_t k = static_cast<size_t>(i * 4 * kEdgeSamples);
    const double whole = trustfly::trust::predictAverageTrust(
        config, start, &leaf_p[k], &leaf_v[k], &leaf_yaw[k], 4 * kEdgeSamples, as_interface);
    tree_mismatches += node[static_cast<size_t>(leaf_begin + i)].averageTrust() == whole ? 0 : 1;
  }
  // Error of the fast mode against the exact one: the 200 candidates and the 200 tree leaves.
  double max_abs_trust_error = 0.0;
  for (int c = 0; verify && c < kPaths; ++c) {
    const size_t k = static_cast<size_t>(c * kSamples);
    const double fast = trustfly::trust::predictAverageTrust(
        config, start, &positions[k], &velocities[k], &yaws[k], kSamples, as_interface);
    const double exact = trustfly::trust::predictAverageTrust(
        exact_config, start, &positions[k], &velocities[k], &yaws[k], kSamples, as_interface);
    max_abs_trust_error = std::max(max_abs_trust_error, std::abs(fast - exact));
  }
  for (int i = 0; verify && i < leaves; ++i) {
    const size_t k = static_cast<size_t>(i * 4 * kEdgeSamples);
    const double fast = trustfly::trust::predictAverageTrust(
        config, start, &leaf_p[k], &leaf_v[k], &leaf_yaw[k], 4 * kEdgeSamples, as_interface);
    const double exact =
        trustfly::trust::predictAverageTrust(exact_config, start, &leaf_p[k], &leaf_v[k],
                                             &leaf_yaw[k], 4 * kEdgeSamples, as_interface);
    max_abs_trust_error = std::max(max_abs_trust_error, std::abs(fast - exact));
  }
  // Exactness of the grid kernel (exact mode): same result as the per-query path.
  int kernel_mismatches = 0;
  for (int c = 0; verify && c < kPaths; ++c) {
    const size_t k = static_cast<size_t>(c * kSamples);
    kernel_mismatches +=
        trustfly::trust::predictAverageTrust(exact_config, start, &positions[k], &velocities[k],
                                             &yaws[k], kSamples, as_interface) ==
                trustfly::trust::predictAverageTrustWith(config, start, &positions[k],
                                                         &velocities[k], &yaws[k], kSamples,
                                                         per_query)
            ? 0
            : 1;
  }

  const double queries = kPaths * kSamples * (1.0 + config.visibility_spheres);
  using trustfly::bench::median;
  using trustfly::bench::percentile;
  using trustfly::bench::Report;
  Report report("trust");
  auto metric = [&](const char* key, const std::vector<double>& ms) {
    if (!ms.empty()) report.metric(key, median(ms));
  };
  metric("predict_200x40_ms_p50", headline_ms);
  if (!headline_ms.empty()) {
    report.metric("predict_200x40_ms_p99", percentile(headline_ms, 99.0));
    report.metric("predict_200x40_wall_ms_p50", median(headline_wall_ms));
    report.metric("ns_per_query_p50", median(headline_ms) * 1e6 / queries);
  }
  metric("predict_200x40_exact_ms_p50", exact_ms);
  if (!exact_ms.empty()) report.metric("predict_200x40_exact_ms_p99", percentile(exact_ms, 99.0));
  report.metric("prediction_fast",
                config.prediction == trustfly::trust::PredictionMode::kFast ? 1.0 : 0.0);
  if (verify) report.metric("max_abs_trust_error", max_abs_trust_error);
  metric("predict_200x40_avx2_kernel_ms_p50", avx2_ms);
  metric("predict_200x40_scalar_kernel_ms_p50", scalar_ms);
  report.metric("grid_kernel_level", static_cast<double>(best));  // 0 scalar, 1 AVX2, 2 AVX-512
  metric("predict_200x40_generic_ms_p50", generic_ms);
  metric("predict_200x40_virtual_ms_p50", virtual_ms);
  metric("predict_200x40_nearest_ms_p50", nearest_ms);
  metric("predict_tree_200x40_ms_p50", tree_ms);
  metric("predict_tree_200x40_exact_ms_p50", tree_exact_ms);
  metric("predict_tree_200x40_whole_paths_ms_p50", tree_whole_ms);
  report.metric("field_queries_per_run", queries);
  report.metric("tree_edges", edges);
  report.metric("tree_mismatches", tree_mismatches);
  report.metric("kernel_mismatches", kernel_mismatches);
  auto row = [&](const char* name, const std::vector<double>& ms, int samples) {
    if (ms.empty()) return;
    report.row({{"variant", name},
                {"samples/run", std::to_string(samples)},
                {"p50 CPU [ms]", Report::fmt(median(ms), 4)},
                {"p99 CPU [ms]", Report::fmt(percentile(ms, 99.0), 4)},
                {"ns/sample", Report::fmt(median(ms) * 1e6 / samples, 1)},
                {"goal [ms]", "0.5"}});
  };
  row("EsdfView, default = fast (headline)", headline_ms, kPaths * kSamples);
  row("EsdfView, exact, best SIMD level", exact_ms, kPaths * kSamples);
  row("EsdfView, exact, capped at AVX2", avx2_ms, kPaths * kSamples);
  row("EsdfView, exact, scalar", scalar_ms, kPaths * kSamples);
  row("per-query field, inlined", generic_ms, kPaths * kSamples);
  row("per-query field, DistanceField interface", virtual_ms, kPaths * kSamples);
  row("per-query field, nearest voxel (approx.)", nearest_ms, kPaths * kSamples);
  row("tree 200 leaves x 40, per edge (shared prefixes)", tree_ms, edges * kEdgeSamples);
  row("tree 200 leaves x 40, per edge, exact", tree_exact_ms, edges * kEdgeSamples);
  row("tree 200 leaves x 40, each leaf path whole", tree_whole_ms, leaves * 4 * kEdgeSamples);
  std::fprintf(stderr,
               "checksum %.6f, tree mismatches %d, kernel mismatches %d, max |fast - exact| "
               "%.3g\n",
               checksum / repeats, tree_mismatches, kernel_mismatches, max_abs_trust_error);
  return report.finish(argc, argv) != 0 || tree_mismatches != 0 || kernel_mismatches != 0 ? 1 : 0;
}
