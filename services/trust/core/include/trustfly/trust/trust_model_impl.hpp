// Template bodies of the per-sample factors and of the forward prediction (included by
// trust_model.hpp; do not include directly). Kept in a header so a concrete `final` field type
// gets its queries inlined; trust_model.cpp instantiates them with DistanceField and EsdfView.
//
// Where the time goes (callgrind, bench/trust): visibility (13)-(15) is 20 trilinear reads per
// sample, ~85 % of the work; safety (10)-(12) one gradient read; the filter (16)-(19) the rest.
// The dense-grid path below (EsdfView) does the same arithmetic as EsdfView per query, in the
// same order, so its S and F are bit-identical to the generic path; what it saves is the
// bookkeeping around the reads (sphere table and grid geometry once per prediction, the z cell
// shared by the vehicle and its spheres, the domain test on the end spheres only) and, in
// grid_kernel.cpp, it evaluates the spheres 8 (AVX-512) or 4 (AVX2) at a time (the prediction:
// 8 samples per vector at AVX-512). PredictionMode::kFast (fast_kernel.cpp) is the planner's
// bounded approximation of the same. The filter update is inline.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>

// Force-inlined helpers: the grid kernels (grid_kernel.cpp) compile them inside functions built
// for AVX2 / AVX-512, which only happens when they are inlined there.
#if defined(__GNUC__) || defined(__clang__)
#define TRUSTFLY_TRUST_INLINE __attribute__((always_inline)) inline
#else
#define TRUSTFLY_TRUST_INLINE inline
#endif

namespace trustfly::trust {

namespace detail {

// Per-config constants of eq. (13): ψ_i = i/N and r_i^2 = (ρ ψ_i L)^2, and Σ r_i^2, computed
// with exactly the operations of the per-sample formula (so results do not depend on whether
// the table is used).
struct SphereTable {
  int count = 0;
  double total = 0.0;  // Σ r_i^2 (summed in i order)
  double psi[kMaxVisibilitySpheres] = {};
  double radius_sq[kMaxVisibilitySpheres] = {};
};

inline SphereTable makeSphereTable(const TrustConfig& config) {
  SphereTable table;
  table.count = std::clamp(config.visibility_spheres, 0, kMaxVisibilitySpheres);
  const double inv_n = 1.0 / static_cast<double>(config.visibility_spheres);
  for (int i = 1; i <= table.count; ++i) {
    const double psi = static_cast<double>(i) * inv_n;                           // ψ_i = i/N
    const double radius = config.visibility_rho * psi * config.visibility_range_m;  // eq. (13)
    table.psi[i - 1] = psi;
    table.radius_sq[i - 1] = radius * radius;
    table.total += radius * radius;
  }
  return table;
}

// F = 1 - occluded / Σ r_i^2, eq. (15); no spheres -> 1.
TRUSTFLY_TRUST_INLINE double visibilityFrom(const SphereTable& table, double occluded) {
  return table.total > 0.0 ? 1.0 - occluded / table.total : 1.0;
}

// Generic field: one distance() per sphere. A centre outside the field counts clear (its term is
// exactly 0: unknown space is not an observed occluder); Ξ = max(ESDF, 0) (a centre inside an
// obstacle is fully occluded).
template <class Field>
double visibility(const SphereTable& table, const Eigen::Vector3d& position_W,
                  const Eigen::Vector3d& to_target_W, const Field& field, int* outside_out) {
  double occluded = 0.0;  // Σ max(0, r_i^2 - Ξ(c_i)^2), eq. (14)
  int outside = 0;
  for (int i = 0; i < table.count; ++i) {
    const Eigen::Vector3d centre = position_W + table.psi[i] * to_target_W;  // eq. (13)
    double xi = 0.0;
    if (field.distance(centre, &xi)) {
      xi = std::max(xi, 0.0);
      occluded += std::max(0.0, table.radius_sq[i] - xi * xi);
    } else {
      ++outside;
    }
  }
  *outside_out = outside;
  return visibilityFrom(table, occluded);
}

// ---- Dense grid (EsdfView, the published local ESDF) -----------------------------------------

// What EsdfView computes per query that depends on the grid only, computed once per prediction:
// the geometry in the exact form EsdfView uses (u = (p - o) * (1/h), domain
// -kEps <= u <= size - 1 + kEps, cell k = min(trunc(u), size - 2)).
struct GridGeometry {
  static constexpr double kEps = 1e-9;  // EsdfView::contains() tolerance [voxel]
  const float* data = nullptr;
  std::size_t stride_y = 0;  // floats between y rows (= size x)
  std::size_t stride_z = 0;  // floats between z layers
  int max_cell[3] = {0, 0, 0};     // size - 2
  double u_max[3] = {0, 0, 0};     // size - 1 + kEps
  double origin[3] = {0, 0, 0};    // centre of voxel 0 [m]
  double inv_h = 0.0;              // 1 / voxel size [1/m] (== EsdfView's inv_resolution_)
};

// false when the view is invalid (every query would fail).
inline bool makeGridGeometry(const EsdfView& grid, GridGeometry* g) {
  if (!grid.valid()) {
    return false;
  }
  g->data = grid.data();
  g->stride_y = static_cast<std::size_t>(grid.size().x());
  g->stride_z = g->stride_y * static_cast<std::size_t>(grid.size().y());
  for (int a = 0; a < 3; ++a) {
    g->max_cell[a] = grid.size()[a] - 2;
    g->u_max[a] = grid.size()[a] - 1 + GridGeometry::kEps;
    g->origin[a] = grid.origin()[a];
  }
  g->inv_h = 1.0 / grid.resolution();
  return true;
}

TRUSTFLY_TRUST_INLINE bool inDomain(const GridGeometry& g, int axis, double u) {
  return u >= -GridGeometry::kEps && u <= g.u_max[axis];
}

// One sample's sphere line, all spheres inside the domain: the z cell (layer, fz) is shared;
// per sphere u = (p + ψ_i (c - p) - o) / h in x and y.
struct GridLine {
  const float* layer = nullptr;  // voxel (0, 0, kz)
  std::size_t stride_y = 0;
  std::size_t stride_z = 0;
  int max_cell_x = 0, max_cell_y = 0;  // size - 2: the last cell
  double px = 0.0, py = 0.0;           // vehicle position [m]
  double tx = 0.0, ty = 0.0;           // c - p [m]
  double ox = 0.0, oy = 0.0;           // grid origin [m]
  double inv_h = 0.0;                  // 1 / voxel size [1/m]
  double fz = 0.0;                     // z weight in the cell
};

// Σ_{i in [begin, end)} max(0, r_i^2 - Ξ(c_i)^2), added in i order onto *occluded: per sphere
// exactly EsdfView::distance() (cell k = trunc(u) clamped to size - 2, t = u - k, lerp in x,
// then y, then z), with Ξ = max(distance, 0) (eq. (14)).
TRUSTFLY_TRUST_INLINE void occludedOnLine(const GridLine& g, const SphereTable& table, int begin, int end,
                           double* occluded) {
  double sum = *occluded;
  for (int i = begin; i < end; ++i) {
    const double ux = (g.px + table.psi[i] * g.tx - g.ox) * g.inv_h;  // eq. (13), then the cell
    const double uy = (g.py + table.psi[i] * g.ty - g.oy) * g.inv_h;
    const int kx = std::min(static_cast<int>(ux), g.max_cell_x);
    const int ky = std::min(static_cast<int>(uy), g.max_cell_y);
    const double fx = ux - kx, fy = uy - ky;
    const float* c =
        g.layer + static_cast<std::size_t>(kx) + g.stride_y * static_cast<std::size_t>(ky);
    const std::size_t sy = g.stride_y, sz = g.stride_z;
    const double c000 = c[0], c100 = c[1], c010 = c[sy], c110 = c[sy + 1];
    const double c001 = c[sz], c101 = c[sz + 1], c011 = c[sz + sy], c111 = c[sz + sy + 1];
    const double c00 = c000 + fx * (c100 - c000);
    const double c10 = c010 + fx * (c110 - c010);
    const double c01 = c001 + fx * (c101 - c001);
    const double c11 = c011 + fx * (c111 - c011);
    const double c0 = c00 + fy * (c10 - c00);
    const double c1 = c01 + fy * (c11 - c01);
    const double xi = std::max(c0 + g.fz * (c1 - c0), 0.0);  // Ξ(c_i)
    sum += std::max(0.0, table.radius_sq[i] - xi * xi);      // eq. (14)
  }
  *occluded = sum;
}

// Instruction sets of the sphere kernel (grid_kernel.cpp). Every level gives the same bits.
enum class GridSimd { kScalar = 0, kAvx2 = 1, kAvx512 = 2 };
// The same sum over all spheres, 8 (AVX-512) or 4 (AVX2) spheres per vector where the CPU has
// it: the same IEEE operations per lane, no FMA, terms added in i order, so bit-identical to
// occludedOnLine(); occludedOnLine() otherwise.
double occludedOnLineSimd(const GridLine& line, const SphereTable& table);
struct OccludedOnLineSimd {
  double operator()(const GridLine& line, const SphereTable& table) const {
    return occludedOnLineSimd(line, table);
  }
};
// The level in use: the best the CPU supports, unless lowered by setGridSimd().
GridSimd gridSimd();
// Caps the level (tests compare all levels; the bench reports them). Thread-safe; returns the
// level now in use (the request clamped to what the CPU supports).
GridSimd setGridSimd(GridSimd level);
// Best level the CPU supports.
GridSimd gridSimdSupported();

// Visibility (13)-(15) on the grid for a vehicle whose own cell is known to have z index kz and
// weight fz (the spheres share its altitude: c_z = p_z + ψ·0 = p_z). Since every operation from
// ψ to u is a rounded monotone function, the computed u_x, u_y are monotone in ψ: when the first
// and last sphere lie in the domain, every sphere does, and the line runs without per-sphere
// domain tests (else each sphere is tested as EsdfView::contains() does; outside = clear).
// `occluded(line, table)` sums the line (occludedOnLineSimd, or one kernel level directly).
template <class Occluded>
TRUSTFLY_TRUST_INLINE double visibilityOnGridAt(const GridGeometry& g, const SphereTable& table,
                                                double px, double py, int kz, double fz,
                                                double tx, double ty, int* outside_out,
                                                const Occluded& occluded_on_line) {
  const int n = table.count;
  if (n == 0) {
    *outside_out = 0;
    return 1.0;
  }
  GridLine line;
  line.layer = g.data + g.stride_z * static_cast<std::size_t>(kz);
  line.stride_y = g.stride_y;
  line.stride_z = g.stride_z;
  line.max_cell_x = g.max_cell[0];
  line.max_cell_y = g.max_cell[1];
  line.px = px;
  line.py = py;
  line.tx = tx;
  line.ty = ty;
  line.ox = g.origin[0];
  line.oy = g.origin[1];
  line.inv_h = g.inv_h;
  line.fz = fz;
  auto inside = [&](int i) {
    return inDomain(g, 0, (px + table.psi[i] * tx - line.ox) * g.inv_h) &&
           inDomain(g, 1, (py + table.psi[i] * ty - line.oy) * g.inv_h);
  };
  if (inside(0) && inside(n - 1)) {
    *outside_out = 0;
    return visibilityFrom(table, occluded_on_line(line, table));
  }
  double occluded = 0.0;  // the line leaves the window
  int outside = 0;
  for (int i = 0; i < n; ++i) {
    if (inside(i)) {
      occludedOnLine(line, table, i, i + 1, &occluded);
    } else {
      ++outside;
    }
  }
  *outside_out = outside;
  return visibilityFrom(table, occluded);
}

// Visibility on the grid from a position alone (visibilityFactorWith<EsdfView>).
inline double visibilityOnGrid(const SphereTable& table, const Eigen::Vector3d& position_W,
                               const Eigen::Vector3d& to_target_W, const EsdfView& grid,
                               int* outside_out) {
  GridGeometry g;
  if (!makeGridGeometry(grid, &g)) {
    *outside_out = table.count;  // every query fails: all counted clear
    return 1.0;
  }
  if (to_target_W.z() != 0.0 || table.count == 0) {  // not the SPEC geometry: per sphere
    return visibility(table, position_W, to_target_W, grid, outside_out);
  }
  const double uz = (position_W.z() + table.psi[0] * to_target_W.z() - g.origin[2]) * g.inv_h;
  if (!inDomain(g, 2, uz)) {
    *outside_out = table.count;  // every centre is above or below the window
    return 1.0;
  }
  const int kz = std::min(static_cast<int>(uz), g.max_cell[2]);
  return visibilityOnGridAt(g, table, position_W.x(), position_W.y(), kz, uz - kz,
                            to_target_W.x(), to_target_W.y(), outside_out, OccludedOnLineSimd{});
}

// Overload set used by visibilityFactorWith(): the grid kernel for EsdfView, one query per
// sphere else.
template <class Field>
double visibilityDispatch(const SphereTable& table, const Eigen::Vector3d& position_W,
                          const Eigen::Vector3d& to_target_W, const Field& field,
                          int* outside_out) {
  return visibility(table, position_W, to_target_W, field, outside_out);
}
inline double visibilityDispatch(const SphereTable& table, const Eigen::Vector3d& position_W,
                                 const Eigen::Vector3d& to_target_W, const EsdfView& field,
                                 int* outside_out) {
  return visibilityOnGrid(table, position_W, to_target_W, field, outside_out);
}

// EsdfView::distanceAndGradient(p) bit for bit (same operations, same order), plus the z cell
// (kz, fz) the visibility spheres share. false outside the domain.
TRUSTFLY_TRUST_INLINE bool gridDistanceAndGradient(const GridGeometry& g, const Eigen::Vector3d& p,
                                    double* distance_m, Eigen::Vector3d* gradient_W, int* kz,
                                    double* fz) {
  double u[3];
  for (int a = 0; a < 3; ++a) {
    u[a] = (p[a] - g.origin[a]) * g.inv_h;
  }
  if (!(inDomain(g, 0, u[0]) && inDomain(g, 1, u[1]) && inDomain(g, 2, u[2]))) {
    return false;
  }
  int k[3];
  double t[3];
  for (int a = 0; a < 3; ++a) {
    k[a] = std::min(static_cast<int>(u[a]), g.max_cell[a]);
    t[a] = u[a] - k[a];
  }
  const std::size_t sx = g.stride_y, sxy = g.stride_z;
  const float* c = g.data + static_cast<std::size_t>(k[0]) + sx * static_cast<std::size_t>(k[1]) +
                   sxy * static_cast<std::size_t>(k[2]);
  const double c0_ = c[0], c1_ = c[1], c2_ = c[sx], c3_ = c[sx + 1];
  const double c4_ = c[sxy], c5_ = c[sxy + 1], c6_ = c[sxy + sx], c7_ = c[sxy + sx + 1];
  const double c00 = c0_ + t[0] * (c1_ - c0_);
  const double c10 = c2_ + t[0] * (c3_ - c2_);
  const double c01 = c4_ + t[0] * (c5_ - c4_);
  const double c11 = c6_ + t[0] * (c7_ - c6_);
  const double c0 = c00 + t[1] * (c10 - c00);
  const double c1 = c01 + t[1] * (c11 - c01);
  *distance_m = c0 + t[2] * (c1 - c0);
  const double dx00 = c1_ - c0_;
  const double dx10 = c3_ - c2_;
  const double dx01 = c5_ - c4_;
  const double dx11 = c7_ - c6_;
  const double dx0 = dx00 + t[1] * (dx10 - dx00);
  const double dx1 = dx01 + t[1] * (dx11 - dx01);
  const double dy0 = c10 - c00;
  const double dy1 = c11 - c01;
  gradient_W->x() = (dx0 + t[2] * (dx1 - dx0)) * g.inv_h;
  gradient_W->y() = (dy0 + t[2] * (dy1 - dy0)) * g.inv_h;
  gradient_W->z() = (c1 - c0) * g.inv_h;
  *kz = k[2];
  *fz = t[2];
  return true;
}

// SPEC 3.4: viewing target c = p + L (cos θ, sin θ, 0).
inline Eigen::Vector3d toTarget(const TrustConfig& config, double yaw_rad) {
  const double range_m = config.visibility_range_m;
  return Eigen::Vector3d(range_m * std::cos(yaw_rad), range_m * std::sin(yaw_rad), 0.0);
}

// Safety factor (10)-(12), see safetyFactor(); *approach_speed_mps = the v_d used.
TRUSTFLY_TRUST_INLINE double safety(const TrustConfig& config, double clearance_m,
                     const Eigen::Vector3d& gradient_W, const Eigen::Vector3d& velocity_W,
                     double* approach_speed_mps) {
  // eq. (11): v_d = v·d/Δd with d = -Δd ĝ the vector to the nearest obstacle, i.e. v_d = -v·ĝ.
  const double gradient_norm = gradient_W.norm();
  double v_d = gradient_norm > 1e-9 ? -velocity_W.dot(gradient_W) / gradient_norm
                                    : velocity_W.norm();  // no direction known: worst case
  if (config.approach_mode == ApproachMode::kApproachOnly) {
    v_d = std::max(v_d, 0.0);  // SPEC 3.4: only approach counts
  }
  *approach_speed_mps = v_d;
  if (clearance_m <= 0.0 && config.safety_zero_in_collision) {
    return 0.0;
  }
  // eq. (10) with Δd floored at ε, then eq. (12): S = exp(-γ_s v_d^2 / (2 Δd)).
  const double delta_d = std::max(clearance_m, config.safety_min_distance_m);
  const double exponent = -config.safety_gamma_s2pm * v_d * v_d / (2.0 * delta_d);
  // exp(±0) is exactly 1 (IEEE 754, libm): skipping the call when not approaching (v_d = 0,
  // about half the samples) changes no bit.
  return exponent == 0.0 ? 1.0 : std::exp(exponent);
}

// S and F of one sample; false = no sample (outside the field, non-finite input).
template <class Field>
bool sampleOnce(const TrustConfig& config, const SphereTable& table,
                const Eigen::Vector3d& position_W, const Eigen::Vector3d& velocity_W,
                double yaw_rad, const Field& field, SampleFactors* out) {
  if (!position_W.allFinite() || !velocity_W.allFinite() || !std::isfinite(yaw_rad)) {
    return false;
  }
  double clearance_m = 0.0;
  Eigen::Vector3d gradient_W = Eigen::Vector3d::Zero();
  if (!field.distanceAndGradient(position_W, &clearance_m, &gradient_W) ||
      !std::isfinite(clearance_m) || !gradient_W.allFinite()) {
    return false;
  }
  out->clearance_m = clearance_m;
  out->safety = safety(config, clearance_m, gradient_W, velocity_W, &out->approach_speed_mps);
  out->visibility = visibilityDispatch(table, position_W, toTarget(config, yaw_rad), field,
                                       &out->spheres_outside_field);
  return true;
}

// The same on the grid: one query at the vehicle, whose z cell the spheres reuse.
template <class Occluded = OccludedOnLineSimd>
TRUSTFLY_TRUST_INLINE bool sampleOnGrid(const TrustConfig& config, const SphereTable& table,
                                        const GridGeometry& g, const Eigen::Vector3d& position_W,
                                        const Eigen::Vector3d& velocity_W, double yaw_rad,
                                        SampleFactors* out, const Occluded& occluded = {}) {
  if (!position_W.allFinite() || !velocity_W.allFinite() || !std::isfinite(yaw_rad)) {
    return false;
  }
  double clearance_m = 0.0;
  Eigen::Vector3d gradient_W = Eigen::Vector3d::Zero();
  int kz = 0;
  double fz = 0.0;
  if (!gridDistanceAndGradient(g, position_W, &clearance_m, &gradient_W, &kz, &fz) ||
      !std::isfinite(clearance_m) || !gradient_W.allFinite()) {
    return false;
  }
  out->clearance_m = clearance_m;
  out->safety = safety(config, clearance_m, gradient_W, velocity_W, &out->approach_speed_mps);
  const double range_m = config.visibility_range_m;  // SPEC 3.4: c - p = L (cos θ, sin θ, 0)
  out->visibility =
      visibilityOnGridAt(g, table, position_W.x(), position_W.y(), kz, fz,
                         range_m * std::cos(yaw_rad), range_m * std::sin(yaw_rad),
                         &out->spheres_outside_field, occluded);
  return true;
}
inline bool sampleOnce(const TrustConfig& config, const SphereTable& table,
                       const Eigen::Vector3d& position_W, const Eigen::Vector3d& velocity_W,
                       double yaw_rad, const EsdfView& field, SampleFactors* out) {
  GridGeometry g;
  return makeGridGeometry(field, &g) &&
         sampleOnGrid(config, table, g, position_W, velocity_W, yaw_rad, out);
}

// Weighted mean of eq. (16) over the ring buffer, newest first with weights α^{i-1}.
// Written as x_newest + Σ w (x_i - x_newest) / Σ w: mathematically the same, but a constant
// window returns exactly that constant (no rounding in Σ w x / Σ w).
inline double ewma(const TrustConfig& config, const TrustState& state,
                   const std::array<double, kMaxWindowSamples>& window) {
  const int n_w = config.window_samples;
  if (state.window_count <= 0) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  int index = state.window_head > 0 ? state.window_head - 1 : n_w - 1;
  const double newest = window[static_cast<std::size_t>(index)];
  double weight = 1.0;  // α^{i-1}, i = 1 for the newest sample
  double weight_sum = 0.0;
  double deviation_sum = 0.0;
  for (int i = 0; i < state.window_count; ++i) {
    deviation_sum += weight * (window[static_cast<std::size_t>(index)] - newest);
    weight_sum += weight;
    weight *= config.ewma_decay;
    index = index > 0 ? index - 1 : n_w - 1;
  }
  return newest + deviation_sum / weight_sum;
}

inline bool isUnit(double x) { return std::isfinite(x) && x >= 0.0 && x <= 1.0; }

// The filter step of addTrustSample() (see there); returns false when the input is rejected.
inline bool addSample(const TrustConfig& config, TrustState* state, double safety,
                      double visibility, double t_s, bool* updated) {
  *updated = false;
  if (!isUnit(safety) || !isUnit(visibility)) {
    ++state->samples_rejected;  // dropped and counted, never propagated (STYLE)
    return false;
  }
  const int n_w = config.window_samples;
  const auto head = static_cast<std::size_t>(state->window_head);
  state->window_safety[head] = safety;
  state->window_visibility[head] = visibility;
  state->window_head = state->window_head + 1 < n_w ? state->window_head + 1 : 0;
  state->window_count = std::min(state->window_count + 1, n_w);
  ++state->samples_total;
  state->last_sample_time_s = t_s;
  if (++state->samples_since_update < n_w) {
    return true;
  }
  // A trust update k: the window [t_{k-1}, t_k] of N_w samples is complete.
  state->samples_since_update = 0;
  const double c_prev = state->capability;  // C(k-1)
  const double t_prev = state->trust;       // T(k-1)

  const double p_s = ewma(config, *state, state->window_safety);                 // eq. (16)
  const double p_f = ewma(config, *state, state->window_visibility);             // eq. (16)
  const double p = config.weight_safety * p_s + config.weight_visibility * p_f;  // eq. (17)

  // eq. (8): Δ*P(k) = α_h^P P(Δk) - T(k-1) C(k-1).
  const double delta_star = config.performance_factor * p - t_prev * c_prev;
  // eq. (7), with a dead band standing for "= 0" (exact zero never happens in floats).
  double alpha_star = 0.0;
  if (delta_star > config.dead_band) {
    alpha_star = config.rate_increase;
  } else if (delta_star < -config.dead_band) {
    alpha_star = config.rate_decrease;
  }
  // eq. (6): ∂P_k = P(Δk) / C(k-1). C stays > 0: it is a convex combination of C(0) > 0
  // and P >= 0, and P = 0 with α_m = 1 is the only way to reach 0; guard it anyway.
  const double partial_p = c_prev > 1e-12 ? p / c_prev : 0.0;
  // eq. (19): T(k) = (1 - α*) T(k-1) + α* α_h^P ∂P_k.
  state->trust = (1.0 - alpha_star) * t_prev + alpha_star * config.performance_factor * partial_p;
  // eq. (18): C(k) = (1 - α_m) C(k-1) + α_m P(Δk).
  state->capability = (1.0 - config.capability_rate) * c_prev + config.capability_rate * p;

  state->performance_safety = p_s;
  state->performance_visibility = p_f;
  state->performance = p;
  state->delta_star_performance = delta_star;
  state->alpha_star = alpha_star;
  ++state->k;
  *updated = true;
  return true;
}

// The forward loop shared by every prediction: feeds samples j = 0..n-1 to *state and adds
// T(t_j) (the trust held after sample j) to *trust_sum, in j order, so continuing a sum from a
// parent segment gives bit for bit the sum over the concatenated samples.
template <class Field>
void runSamples(const TrustConfig& config, const SphereTable& table, TrustState* state,
                double* trust_sum, const Eigen::Vector3d* positions_W,
                const Eigen::Vector3d* velocities_W, const double* yaws_rad, int n,
                const Field& field) {
  double sum = *trust_sum;
  for (int j = 0; j < n; ++j) {
    SampleFactors factors;
    if (sampleOnce(config, table, positions_W[j], velocities_W[j], yaws_rad[j], field,
                   &factors)) {
      bool updated = false;
      addSample(config, state, factors.safety, factors.visibility, 0.0, &updated);
    }
    sum += state->trust;  // T(t_j): piecewise constant between updates, eq. (19)
  }
  *trust_sum = sum;
}

// S_j, F_j of samples [0, n) on the grid (ok[j] = 0: no sample), at the best kernel level
// (grid_kernel.cpp): the per-sample work of runSamples() below, built for the CPU's vector ISA.
void gridFactors(const TrustConfig& config, const SphereTable& table, const GridGeometry& g,
                 const Eigen::Vector3d* positions_W, const Eigen::Vector3d* velocities_W,
                 const double* yaws_rad, int n, double* safety, double* visibility,
                 unsigned char* ok);

// The same for PredictionMode::kFast (fast_kernel.cpp): float sphere reads, polynomial
// sin/cos/exp, 16 samples per vector. false (nothing written) where the CPU has no AVX-512F or
// the grid needs 64-bit indices; gridFactors() then runs the exact kernel.
bool fastGridFactors(const TrustConfig& config, const SphereTable& table, const GridGeometry& g,
                     const Eigen::Vector3d* positions_W, const Eigen::Vector3d* velocities_W,
                     const double* yaws_rad, int n, double* safety, double* visibility,
                     unsigned char* ok);

// Grid form of runSamples(): factors a chunk at a time (gridFactors), then the filter.
inline void runSamples(const TrustConfig& config, const SphereTable& table, TrustState* state,
                       double* trust_sum, const Eigen::Vector3d* positions_W,
                       const Eigen::Vector3d* velocities_W, const double* yaws_rad, int n,
                       const EsdfView& field) {
  GridGeometry g;
  if (!makeGridGeometry(field, &g)) {  // no sample can be taken: T holds
    for (int j = 0; j < n; ++j) {
      *trust_sum += state->trust;
    }
    return;
  }
  constexpr int kChunk = 64;
  double s[kChunk], f[kChunk];
  unsigned char ok[kChunk];
  double sum = *trust_sum;
  for (int begin = 0; begin < n; begin += kChunk) {
    const int count = std::min(kChunk, n - begin);
    gridFactors(config, table, g, positions_W + begin, velocities_W + begin, yaws_rad + begin,
                count, s, f, ok);
    for (int j = 0; j < count; ++j) {
      if (ok[j] != 0) {
        bool updated = false;
        addSample(config, state, s[j], f[j], 0.0, &updated);
      }
      sum += state->trust;  // T(t_j), eq. (19)
    }
  }
  *trust_sum = sum;
}

}  // namespace detail

template <class Field>
double visibilityFactorWith(const TrustConfig& config, const Eigen::Vector3d& position_W,
                            double yaw_rad, const Field& field, int* spheres_outside_field) {
  const detail::SphereTable table = detail::makeSphereTable(config);
  int outside = 0;
  const double f = detail::visibilityDispatch(table, position_W, detail::toTarget(config, yaw_rad),
                                              field, &outside);
  if (spheres_outside_field != nullptr) {
    *spheres_outside_field = outside;
  }
  return f;
}

template <class Field>
std::optional<SampleFactors> sampleFactorsWith(const TrustConfig& config,
                                               const Eigen::Vector3d& position_W,
                                               const Eigen::Vector3d& velocity_W, double yaw_rad,
                                               const Field& field) {
  SampleFactors factors;
  if (!detail::sampleOnce(config, detail::makeSphereTable(config), position_W, velocity_W,
                          yaw_rad, field, &factors)) {
    return std::nullopt;
  }
  return factors;
}

template <class Field>
double predictAverageTrustWith(const TrustConfig& config, const TrustState& start,
                               const Eigen::Vector3d* positions_W,
                               const Eigen::Vector3d* velocities_W, const double* yaws_rad, int n,
                               const Field& field, TrustState* end_state) {
  if (n <= 0) {
    if (end_state != nullptr) {
      *end_state = start;
    }
    return start.trust;
  }
  const detail::SphereTable table = detail::makeSphereTable(config);
  TrustState state = start;  // fixed-size copy: no allocation
  double trust_sum = 0.0;
  detail::runSamples(config, table, &state, &trust_sum, positions_W, velocities_W, yaws_rad, n,
                     field);
  if (end_state != nullptr) {
    *end_state = state;
  }
  return trust_sum / static_cast<double>(n);
}

template <class Field>
void predictTrustSegmentWith(const TrustConfig& config, const TrustPrediction& parent,
                             const Eigen::Vector3d* positions_W,
                             const Eigen::Vector3d* velocities_W, const double* yaws_rad, int n,
                             const Field& field, TrustPrediction* out) {
  if (out != &parent) {
    *out = parent;
  }
  if (n <= 0) {
    return;
  }
  const detail::SphereTable table = detail::makeSphereTable(config);
  detail::runSamples(config, table, &out->end, &out->trust_sum, positions_W, velocities_W,
                     yaws_rad, n, field);
  out->samples += n;
}

}  // namespace trustfly::trust
