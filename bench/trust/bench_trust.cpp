// Forward trust prediction, as the planner runs it every cycle: 200 candidate paths of 40
// samples (2 s at Δt = 0.05 s) through a dense forest window, each costing 40 x (1 + N = 21)
// distance-field queries. The field is a local ESDF-like grid (12.8 x 12.8 x 3.2 m at 0.1 m,
// trilinear interpolation) filled with exact distances to 30 random trees.
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

#include "trustfly/bench/report.hpp"
#include "trustfly/trust/trust_model.hpp"

namespace {

using trustfly::DistanceField;

// CPU time of this thread [s]: the machine is shared, so wall time would count the time other
// processes hold our core; the goal is about the work done on one core.
double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Local ESDF-like grid. distance(): trilinear, or nearest voxel when `nearest` (the visibility
// spheres have radii of 0.12..2.4 m, so 0.05 m of quantisation is immaterial there).
class GridField final : public DistanceField {
 public:
  GridField(const Eigen::Vector3d& origin_W, double voxel_m, int nx, int ny, int nz)
      : origin_(origin_W),
        voxel_(voxel_m),
        inv_voxel_(1.0 / voxel_m),
        nx_(nx),
        ny_(ny),
        nz_(nz),
        data_(static_cast<size_t>(nx) * ny * nz, 0.0f) {}
  void setNearest(bool nearest) { nearest_ = nearest; }

  float& at(int x, int y, int z) { return data_[index(x, y, z)]; }
  Eigen::Vector3d centre(int x, int y, int z) const {
    return origin_ + voxel_ * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5);
  }

  bool distance(const Eigen::Vector3d& p_W, double* d) const override {
    int i[3];
    double f[3];
    if (!locate(p_W, i, f)) {
      return false;
    }
    const float* c = &data_[index(i[0], i[1], i[2])];
    const size_t sy = static_cast<size_t>(nx_), sz = static_cast<size_t>(nx_) * ny_;
    if (nearest_) {
      *d = c[(f[0] >= 0.5 ? 1 : 0) + (f[1] >= 0.5 ? sy : 0) + (f[2] >= 0.5 ? sz : 0)];
      return true;
    }
    const double c00 = c[0] + f[0] * (c[1] - c[0]);
    const double c10 = c[sy] + f[0] * (c[sy + 1] - c[sy]);
    const double c01 = c[sz] + f[0] * (c[sz + 1] - c[sz]);
    const double c11 = c[sz + sy] + f[0] * (c[sz + sy + 1] - c[sz + sy]);
    const double c0 = c00 + f[1] * (c10 - c00);
    const double c1 = c01 + f[1] * (c11 - c01);
    *d = c0 + f[2] * (c1 - c0);
    return true;
  }

  bool distanceAndGradient(const Eigen::Vector3d& p_W, double* d,
                           Eigen::Vector3d* g) const override {
    int i[3];
    double f[3];
    if (!locate(p_W, i, f)) {
      return false;
    }
    const float* c = &data_[index(i[0], i[1], i[2])];
    const size_t sy = static_cast<size_t>(nx_), sz = static_cast<size_t>(nx_) * ny_;
    const double v000 = c[0], v100 = c[1], v010 = c[sy], v110 = c[sy + 1];
    const double v001 = c[sz], v101 = c[sz + 1], v011 = c[sz + sy], v111 = c[sz + sy + 1];
    const double c00 = v000 + f[0] * (v100 - v000), c10 = v010 + f[0] * (v110 - v010);
    const double c01 = v001 + f[0] * (v101 - v001), c11 = v011 + f[0] * (v111 - v011);
    const double c0 = c00 + f[1] * (c10 - c00), c1 = c01 + f[1] * (c11 - c01);
    *d = c0 + f[2] * (c1 - c0);
    const double gx0 = (v100 - v000) + f[1] * ((v110 - v010) - (v100 - v000));
    const double gx1 = (v101 - v001) + f[1] * ((v111 - v011) - (v101 - v001));
    (*g)[0] = (gx0 + f[2] * (gx1 - gx0)) * inv_voxel_;
    (*g)[1] = ((c10 - c00) + f[2] * ((c11 - c01) - (c10 - c00))) * inv_voxel_;
    (*g)[2] = (c1 - c0) * inv_voxel_;
    return true;
  }

 private:
  size_t index(int x, int y, int z) const { return (static_cast<size_t>(z) * ny_ + y) * nx_ + x; }
  bool locate(const Eigen::Vector3d& p, int* i, double* f) const {
    const int n[3] = {nx_, ny_, nz_};
    for (int a = 0; a < 3; ++a) {
      const double u = (p[a] - origin_[a]) * inv_voxel_ - 0.5;
      if (!(u >= 0.0) || u >= n[a] - 1) {
        return false;
      }
      i[a] = static_cast<int>(u);
      f[a] = u - i[a];
    }
    return true;
  }

  Eigen::Vector3d origin_;
  double voxel_, inv_voxel_;
  int nx_, ny_, nz_;
  std::vector<float> data_;
  bool nearest_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  using trustfly::trust::TrustConfig;
  using trustfly::trust::TrustState;
  constexpr int kPaths = 200, kSamples = 40, kRepeats = 300;

  // Field: 128 x 128 x 32 voxels around the vehicle at the origin; 30 trees.
  GridField field(Eigen::Vector3d(-6.4, -6.4, 0.0), 0.1, 128, 128, 32);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> uxy(-6.0, 6.0), ur(0.15, 0.35);
  std::vector<Eigen::Vector3d> trees;  // x, y, radius
  while (trees.size() < 30) {
    const Eigen::Vector3d t(uxy(rng), uxy(rng), ur(rng));
    if (std::hypot(t.x(), t.y()) > 1.0) {  // keep the start free
      trees.push_back(t);
    }
  }
  for (int z = 0; z < 32; ++z) {
    for (int y = 0; y < 128; ++y) {
      for (int x = 0; x < 128; ++x) {
        const Eigen::Vector3d c = field.centre(x, y, z);
        double d = 10.0;
        for (const auto& t : trees) {
          d = std::min(d, std::hypot(c.x() - t.x(), c.y() - t.y()) - t.z());
        }
        field.at(x, y, z) = static_cast<float>(d);
      }
    }
  }

  // 200 candidate arcs: v = 2 m/s, yaw rate in [-0.75, 0.75], climb in [-0.3, 0.3] m/s.
  std::uniform_real_distribution<double> uw(-0.75, 0.75), uvz(-0.3, 0.3);
  std::vector<Eigen::Vector3d> positions(kPaths * kSamples), velocities(kPaths * kSamples);
  std::vector<double> yaws(kPaths * kSamples);
  for (int c = 0; c < kPaths; ++c) {
    const double w = uw(rng), vz = uvz(rng), yaw0 = 0.3 * uw(rng);
    for (int j = 0; j < kSamples; ++j) {
      const double t = 0.05 * j, yaw = yaw0 + w * t;
      const size_t k = static_cast<size_t>(c * kSamples + j);
      velocities[k] = Eigen::Vector3d(2.0 * std::cos(yaw), 2.0 * std::sin(yaw), vz);
      positions[k] = w != 0.0
                         ? Eigen::Vector3d((std::sin(yaw) - std::sin(yaw0)) * 2.0 / w,
                                           (std::cos(yaw0) - std::cos(yaw)) * 2.0 / w, 1.5 + vz * t)
                         : Eigen::Vector3d(2.0 * t, 0.0, 1.5 + vz * t);
      yaws[k] = yaw;
    }
  }

  const TrustConfig config;
  const trustfly::trust::TrustModel model(config);
  TrustState start = model.initialState();
  for (int i = 0; i < 13; ++i) {  // mid-window, like a live state
    model.addSample(&start, 0.9, 0.85, 0.05 * i);
  }

  // One timed run = all 200 predictions; repeated, median reported.
  double checksum = 0.0;
  std::vector<double> wall_ms;  // of the headline variant
  auto measure = [&](auto&& predict_one) {
    std::vector<double> ms;
    ms.reserve(kRepeats);
    wall_ms.clear();
    for (int r = 0; r < kRepeats; ++r) {
      const double w0 = trustfly::bench::nowSeconds();
      const double t0 = threadCpuSeconds();
      for (int c = 0; c < kPaths; ++c) {
        checksum += predict_one(static_cast<size_t>(c * kSamples));
      }
      ms.push_back((threadCpuSeconds() - t0) * 1e3);
      wall_ms.push_back((trustfly::bench::nowSeconds() - w0) * 1e3);
    }
    return ms;
  };
  const DistanceField& as_interface = field;
  // (a) through the DistanceField interface (virtual call per query), trilinear.
  const auto virtual_ms = measure([&](size_t k) {
    return model.predictAverageTrust(start, &positions[k], &velocities[k], &yaws[k], kSamples,
                                     as_interface);
  });
  // (b) inlined on the concrete final field type, trilinear.
  const auto inlined_ms = measure([&](size_t k) {
    return trustfly::trust::predictAverageTrustWith(config, start, &positions[k], &velocities[k],
                                                    &yaws[k], kSamples, field);
  });
  const std::vector<double> inlined_wall_ms = wall_ms;
  // (c) inlined, nearest-voxel visibility/safety distance.
  field.setNearest(true);
  const auto nearest_ms = measure([&](size_t k) {
    return trustfly::trust::predictAverageTrustWith(config, start, &positions[k], &velocities[k],
                                                    &yaws[k], kSamples, field);
  });
  field.setNearest(false);

  const double queries = kPaths * kSamples * (1.0 + config.visibility_spheres);
  using trustfly::bench::median;
  using trustfly::bench::percentile;
  using trustfly::bench::Report;
  Report report("trust");
  report.metric("predict_200x40_ms_p50", median(inlined_ms));
  report.metric("predict_200x40_ms_p99", percentile(inlined_ms, 99.0));
  report.metric("predict_200x40_virtual_ms_p50", median(virtual_ms));
  report.metric("predict_200x40_nearest_ms_p50", median(nearest_ms));
  report.metric("predict_200x40_wall_ms_p50", median(inlined_wall_ms));
  report.metric("field_queries_per_run", queries);
  report.metric("ns_per_query_p50", median(inlined_ms) * 1e6 / queries);
  auto row = [&](const char* name, const std::vector<double>& ms) {
    report.row({{"variant", name},
                {"p50 CPU [ms]", Report::fmt(median(ms), 4)},
                {"p99 CPU [ms]", Report::fmt(percentile(ms, 99.0), 4)},
                {"ns/query", Report::fmt(median(ms) * 1e6 / queries, 2)},
                {"goal [ms]", "0.5"}});
  };
  row("inlined, trilinear grid (headline)", inlined_ms);
  row("DistanceField interface, trilinear grid", virtual_ms);
  row("inlined, nearest-voxel grid", nearest_ms);
  std::fprintf(stderr, "checksum %.6f\n", checksum / (3.0 * kRepeats));
  return report.finish(argc, argv);
}
