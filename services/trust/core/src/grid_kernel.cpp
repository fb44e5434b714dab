// Visibility spheres on a dense grid, 8 (AVX-512) or 4 (AVX2) spheres per vector (eqs.
// (13)-(15); occludedOnLine() in trust_model_impl.hpp is the scalar reference).
//
// Bit-identical to the scalar kernel by construction: every lane runs the same IEEE double
// operations in the same order (no FMA: this file is compiled with -ffp-contract=off, see
// core/CMakeLists.txt; AVX-512F has FMA instructions and GCC contracts a * b + c by default),
// truncation and clamping as static_cast<int> + std::min, max() with the operand
// order of std::max (NaN and -0 behave alike), and the per-sphere terms are summed in sphere
// order afterwards. The two x-neighbours of a cell are adjacent floats, so one 64-bit gather
// element fetches both: 4 gathers per vector of spheres instead of 8 scalar loads per sphere.
// The level is chosen at run time (__builtin_cpu_supports), so the binary runs on any x86-64;
// other architectures use the scalar kernel.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "trustfly/trust/trust_model.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define TRUSTFLY_TRUST_SIMD_KERNELS 1
// GCC 12 reports the intrinsics that start from an undefined register (_mm512_undefined_pd()
// and friends, inside immintrin.h) as maybe-uninitialized once inlined: a false positive.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>
#endif

namespace trustfly::trust::detail {

namespace {

#ifdef TRUSTFLY_TRUST_SIMD_KERNELS
#define TRUSTFLY_AVX2_INLINE __attribute__((target("avx2"), always_inline)) inline
#define TRUSTFLY_AVX512_INLINE __attribute__((target("avx512f"), always_inline)) inline

// ---- 4 spheres (AVX2) ---------------------------------------------------------------------

TRUSTFLY_AVX2_INLINE __m256d lerp4(__m256d a, __m256d b, __m256d t) {  // a + t (b - a)
  return _mm256_add_pd(a, _mm256_mul_pd(t, _mm256_sub_pd(b, a)));
}

// The x-neighbour pair (x0, x1) of one cell row for four spheres: one 64-bit gather element of
// two adjacent floats per sphere, split into two vectors of doubles.
TRUSTFLY_AVX2_INLINE void corners4(const float* row, __m128i index, __m256d* x0, __m256d* x1) {
  const __m256 pairs =
      _mm256_castpd_ps(_mm256_i32gather_pd(reinterpret_cast<const double*>(row), index, 4));
  // [a0 b0 a1 b1 a2 b2 a3 b3] -> [a0 a1 a2 a3 b0 b1 b2 b3]
  const __m256 split = _mm256_permutevar8x32_ps(pairs, _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7));
  *x0 = _mm256_cvtps_pd(_mm256_castps256_ps128(split));
  *x1 = _mm256_cvtps_pd(_mm256_extractf128_ps(split, 1));
}

// Terms of spheres i..i+3 into terms[i..i+3].
TRUSTFLY_AVX2_INLINE void terms4(const GridLine& g, const SphereTable& table, int i,
                                 double* terms) {
  const __m256d zero = _mm256_setzero_pd();
  const __m256d inv_h = _mm256_set1_pd(g.inv_h);
  const __m256d psi = _mm256_loadu_pd(&table.psi[i]);
  const __m256d ux = _mm256_mul_pd(
      _mm256_sub_pd(_mm256_add_pd(_mm256_set1_pd(g.px), _mm256_mul_pd(psi, _mm256_set1_pd(g.tx))),
                    _mm256_set1_pd(g.ox)),
      inv_h);
  const __m256d uy = _mm256_mul_pd(
      _mm256_sub_pd(_mm256_add_pd(_mm256_set1_pd(g.py), _mm256_mul_pd(psi, _mm256_set1_pd(g.ty))),
                    _mm256_set1_pd(g.oy)),
      inv_h);
  const __m128i kx = _mm_min_epi32(_mm256_cvttpd_epi32(ux), _mm_set1_epi32(g.max_cell_x));
  const __m128i ky = _mm_min_epi32(_mm256_cvttpd_epi32(uy), _mm_set1_epi32(g.max_cell_y));
  const __m256d fx = _mm256_sub_pd(ux, _mm256_cvtepi32_pd(kx));
  const __m256d fy = _mm256_sub_pd(uy, _mm256_cvtepi32_pd(ky));
  const __m128i index =
      _mm_add_epi32(kx, _mm_mullo_epi32(ky, _mm_set1_epi32(static_cast<int>(g.stride_y))));
  __m256d c000, c100, c010, c110, c001, c101, c011, c111;
  corners4(g.layer, index, &c000, &c100);
  corners4(g.layer + g.stride_y, index, &c010, &c110);
  corners4(g.layer + g.stride_z, index, &c001, &c101);
  corners4(g.layer + g.stride_z + g.stride_y, index, &c011, &c111);
  const __m256d c0 = lerp4(lerp4(c000, c100, fx), lerp4(c010, c110, fx), fy);
  const __m256d c1 = lerp4(lerp4(c001, c101, fx), lerp4(c011, c111, fx), fy);
  // std::max(xi, 0.0) == (xi < 0 ? 0 : xi) == maxpd(0, xi) (second operand on NaN / equal).
  const __m256d xi = _mm256_max_pd(zero, lerp4(c0, c1, _mm256_set1_pd(g.fz)));
  const __m256d excess =
      _mm256_sub_pd(_mm256_loadu_pd(&table.radius_sq[i]), _mm256_mul_pd(xi, xi));
  // std::max(0.0, a) == (0 < a ? a : 0) == maxpd(a, 0).
  _mm256_storeu_pd(&terms[i], _mm256_max_pd(excess, zero));
}

TRUSTFLY_AVX2_INLINE double occludedAvx2(const GridLine& g, const SphereTable& table) {
  double terms[kMaxVisibilitySpheres];
  int i = 0;
  for (; i + 4 <= table.count; i += 4) {
    terms4(g, table, i, terms);
  }
  double occluded = 0.0;
  for (int j = 0; j < i; ++j) {
    occluded += terms[j];  // in sphere order, as the scalar kernel adds them
  }
  occludedOnLine(g, table, i, table.count, &occluded);
  return occluded;
}

// ---- 8 spheres (AVX-512F) -----------------------------------------------------------------

TRUSTFLY_AVX512_INLINE __m512d lerp8(__m512d a, __m512d b, __m512d t) {
  return _mm512_add_pd(a, _mm512_mul_pd(t, _mm512_sub_pd(b, a)));
}

TRUSTFLY_AVX512_INLINE void corners8(const float* row, __m256i index, __m512d* x0, __m512d* x1) {
  const __m512 pairs = _mm512_castpd_ps(_mm512_i32gather_pd(index, row, 4));
  // [a0 b0 ... a7 b7] -> [a0 .. a7 | b0 .. b7]
  const __m512 split = _mm512_permutexvar_ps(
      _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 1, 3, 5, 7, 9, 11, 13, 15), pairs);
  *x0 = _mm512_cvtps_pd(_mm512_castps512_ps256(split));
  *x1 = _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(split), 1)));
}

TRUSTFLY_AVX512_INLINE void terms8(const GridLine& g, const SphereTable& table, int i,
                                   double* terms) {
  const __m512d zero = _mm512_setzero_pd();
  const __m512d inv_h = _mm512_set1_pd(g.inv_h);
  const __m512d psi = _mm512_loadu_pd(&table.psi[i]);
  const __m512d ux = _mm512_mul_pd(
      _mm512_sub_pd(_mm512_add_pd(_mm512_set1_pd(g.px), _mm512_mul_pd(psi, _mm512_set1_pd(g.tx))),
                    _mm512_set1_pd(g.ox)),
      inv_h);
  const __m512d uy = _mm512_mul_pd(
      _mm512_sub_pd(_mm512_add_pd(_mm512_set1_pd(g.py), _mm512_mul_pd(psi, _mm512_set1_pd(g.ty))),
                    _mm512_set1_pd(g.oy)),
      inv_h);
  const __m256i kx = _mm256_min_epi32(_mm512_cvttpd_epi32(ux), _mm256_set1_epi32(g.max_cell_x));
  const __m256i ky = _mm256_min_epi32(_mm512_cvttpd_epi32(uy), _mm256_set1_epi32(g.max_cell_y));
  const __m512d fx = _mm512_sub_pd(ux, _mm512_cvtepi32_pd(kx));
  const __m512d fy = _mm512_sub_pd(uy, _mm512_cvtepi32_pd(ky));
  const __m256i index = _mm256_add_epi32(
      kx, _mm256_mullo_epi32(ky, _mm256_set1_epi32(static_cast<int>(g.stride_y))));
  __m512d c000, c100, c010, c110, c001, c101, c011, c111;
  corners8(g.layer, index, &c000, &c100);
  corners8(g.layer + g.stride_y, index, &c010, &c110);
  corners8(g.layer + g.stride_z, index, &c001, &c101);
  corners8(g.layer + g.stride_z + g.stride_y, index, &c011, &c111);
  const __m512d c0 = lerp8(lerp8(c000, c100, fx), lerp8(c010, c110, fx), fy);
  const __m512d c1 = lerp8(lerp8(c001, c101, fx), lerp8(c011, c111, fx), fy);
  const __m512d xi = _mm512_max_pd(zero, lerp8(c0, c1, _mm512_set1_pd(g.fz)));
  const __m512d excess =
      _mm512_sub_pd(_mm512_loadu_pd(&table.radius_sq[i]), _mm512_mul_pd(xi, xi));
  _mm512_storeu_pd(&terms[i], _mm512_max_pd(excess, zero));
}

TRUSTFLY_AVX512_INLINE double occludedAvx512(const GridLine& g, const SphereTable& table) {
  double terms[kMaxVisibilitySpheres];
  int i = 0;
  for (; i + 8 <= table.count; i += 8) {
    terms8(g, table, i, terms);
  }
  for (; i + 4 <= table.count; i += 4) {
    terms4(g, table, i, terms);
  }
  double occluded = 0.0;
  for (int j = 0; j < i; ++j) {
    occluded += terms[j];  // in sphere order, as the scalar kernel adds them
  }
  occludedOnLine(g, table, i, table.count, &occluded);
  return occluded;
}

__attribute__((target("avx512f"))) double occludedAvx512Entry(const GridLine& g,
                                                              const SphereTable& t) {
  return occludedAvx512(g, t);
}
__attribute__((target("avx2"))) double occludedAvx2Entry(const GridLine& g, const SphereTable& t) {
  return occludedAvx2(g, t);
}

// Kernel entry points by level. They are called once per sample (not inlined: GCC does not
// inline a function built for AVX-512 into a template instantiated for the baseline ISA, even
// when that instantiation is itself inlined into an AVX-512 function).
struct OccludedAvx512 {
  double operator()(const GridLine& g, const SphereTable& t) const {
    return occludedAvx512Entry(g, t);
  }
};
struct OccludedAvx2 {
  double operator()(const GridLine& g, const SphereTable& t) const {
    return occludedAvx2Entry(g, t);
  }
};
#endif

struct OccludedScalar {
  double operator()(const GridLine& g, const SphereTable& t) const {
    double occluded = 0.0;
    occludedOnLine(g, t, 0, t.count, &occluded);
    return occluded;
  }
};

// The per-sample work of a prediction, compiled once per instruction set (the scalar parts
// too: VEX encoding and more registers help them as well; the values do not change, no FMA).
template <class Occluded>
TRUSTFLY_TRUST_INLINE void factorsLoop(const TrustConfig& config, const SphereTable& table,
                                       const GridGeometry& g, const Eigen::Vector3d* p,
                                       const Eigen::Vector3d* v, const double* yaw, int n,
                                       double* safety, double* visibility, unsigned char* ok,
                                       const Occluded& occluded) {
  for (int j = 0; j < n; ++j) {
    SampleFactors f;
    ok[j] = sampleOnGrid(config, table, g, p[j], v[j], yaw[j], &f, occluded) ? 1 : 0;
    safety[j] = f.safety;
    visibility[j] = f.visibility;
  }
}

void factorsScalar(const TrustConfig& config, const SphereTable& table, const GridGeometry& g,
                   const Eigen::Vector3d* p, const Eigen::Vector3d* v, const double* yaw, int n,
                   double* safety, double* visibility, unsigned char* ok) {
  factorsLoop(config, table, g, p, v, yaw, n, safety, visibility, ok, OccludedScalar{});
}

#ifdef TRUSTFLY_TRUST_SIMD_KERNELS
__attribute__((target("avx2"))) void factorsAvx2(
    const TrustConfig& config, const SphereTable& table, const GridGeometry& g,
    const Eigen::Vector3d* p, const Eigen::Vector3d* v, const double* yaw, int n, double* safety,
    double* visibility, unsigned char* ok) {
  factorsLoop(config, table, g, p, v, yaw, n, safety, visibility, ok, OccludedAvx2{});
}

// ---- 8 samples per vector (AVX-512F): the prediction's kernel --------------------------------
//
// The per-sphere kernels above put the spheres of ONE sample in the lanes, which leaves a
// horizontal, strictly ordered 20-term sum, a call and a spill per sample. Here the lanes are
// 8 samples and the loop runs over the spheres: every lane does the scalar kernel's operations
// for its own sample (same IEEE operations, same order), and the sum over the spheres is a
// vertical add per sphere, i.e. each lane adds its terms in sphere order starting from 0.0,
// exactly as occludedOnLine() does. The domain test runs per sphere and per lane (what the
// scalar path does when the line leaves the window; when both end spheres are inside, every
// sphere is, see visibilityOnGridAt()); a sphere outside the domain leaves its lane's sum
// unchanged (the scalar path skips it; its corners are read from a clamped in-grid cell and
// ignored).
// The vehicle query (distance, gradient, S of eqs. (10)-(12)) and sin/cos stay scalar (libm),
// one pass over the block before the sphere pass.

// Samples per block of the two passes (the callers pass chunks of <= 64).
constexpr int kLaneBlock = 64;

TRUSTFLY_AVX512_INLINE __m512d lerpLanes(__m512d a, __m512d b, __m512d t) {  // a + t (b - a)
  return _mm512_add_pd(a, _mm512_mul_pd(t, _mm512_sub_pd(b, a)));
}

// The x-neighbour pair of 8 cells (one per lane) of the row starting at `row`: two adjacent
// floats per lane, one scalar 64-bit load each (faster than the microcoded 64-bit gather on the
// CPUs measured); offsets[l] must address the grid for every lane.
TRUSTFLY_AVX512_INLINE void pairsLanes(const float* row, const std::int32_t* offsets, __m512d* x0,
                                       __m512d* x1) {
  auto at = [row, offsets](int l) {
    double pair;
    std::memcpy(&pair, row + offsets[l], sizeof pair);
    return pair;
  };
  const __m512 pairs = _mm512_castpd_ps(
      _mm512_setr_pd(at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7)));
  const __m512 split = _mm512_permutexvar_ps(
      _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 1, 3, 5, 7, 9, 11, 13, 15), pairs);
  *x0 = _mm512_cvtps_pd(_mm512_castps512_ps256(split));
  *x1 = _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(split), 1)));
}

// Σ_i max(0, r_i^2 - Ξ(c_i)^2) of eq. (14) for the 8 samples j0..j0+7 whose lanes are in
// `live`, in sphere order per lane. Inputs per sample: vehicle x, y, c - p (tx, ty), z weight fz
// and the offset of its z layer (floats).
TRUSTFLY_AVX512_INLINE __m512d occludedLanes(const GridGeometry& g, const SphereTable& table,
                                             __mmask8 live, const double* px, const double* py,
                                             const double* tx, const double* ty, const double* fz,
                                             const std::int32_t* layer) {
  const __m512d zero = _mm512_setzero_pd();
  const __m512d vpx = _mm512_loadu_pd(px), vpy = _mm512_loadu_pd(py);
  const __m512d vtx = _mm512_loadu_pd(tx), vty = _mm512_loadu_pd(ty);
  const __m512d vfz = _mm512_loadu_pd(fz);
  const __m256i vlayer = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(layer));
  const __m512d ox = _mm512_set1_pd(g.origin[0]), oy = _mm512_set1_pd(g.origin[1]);
  const __m512d inv_h = _mm512_set1_pd(g.inv_h);
  const __m512d u_min = _mm512_set1_pd(-GridGeometry::kEps);
  const __m512d ux_max = _mm512_set1_pd(g.u_max[0]), uy_max = _mm512_set1_pd(g.u_max[1]);
  const __m256i max_kx = _mm256_set1_epi32(g.max_cell[0]);
  const __m256i max_ky = _mm256_set1_epi32(g.max_cell[1]);
  const __m256i zero_i = _mm256_setzero_si256();
  const __m256i stride_y = _mm256_set1_epi32(static_cast<int>(g.stride_y));
  const float* row00 = g.data;                          // (y, z)
  const float* row10 = g.data + g.stride_y;             // (y + 1, z)
  const float* row01 = g.data + g.stride_z;             // (y, z + 1)
  const float* row11 = g.data + g.stride_z + g.stride_y;  // (y + 1, z + 1)
  __m512d sum = zero;
  for (int i = 0; i < table.count; ++i) {
    const __m512d psi = _mm512_set1_pd(table.psi[i]);
    // eq. (13), then the cell coordinate: ((p + ψ_i (c - p)) - o) / h, as the scalar kernel.
    const __m512d ux =
        _mm512_mul_pd(_mm512_sub_pd(_mm512_add_pd(vpx, _mm512_mul_pd(psi, vtx)), ox), inv_h);
    const __m512d uy =
        _mm512_mul_pd(_mm512_sub_pd(_mm512_add_pd(vpy, _mm512_mul_pd(psi, vty)), oy), inv_h);
    // inDomain(): -kEps <= u <= size - 1 + kEps on x and y (ordered compares: NaN is outside).
    __mmask8 in = _mm512_mask_cmp_pd_mask(live, ux, u_min, _CMP_GE_OQ);
    in = _mm512_mask_cmp_pd_mask(in, ux, ux_max, _CMP_LE_OQ);
    in = _mm512_mask_cmp_pd_mask(in, uy, u_min, _CMP_GE_OQ);
    in = _mm512_mask_cmp_pd_mask(in, uy, uy_max, _CMP_LE_OQ);
    // Cell k = min(trunc(u), size - 2), also clamped at 0: that changes no lane inside the
    // domain (u >= -kEps truncates to >= 0) and keeps every lane's loads inside the grid.
    const __m256i kx = _mm256_max_epi32(_mm256_min_epi32(_mm512_cvttpd_epi32(ux), max_kx), zero_i);
    const __m256i ky = _mm256_max_epi32(_mm256_min_epi32(_mm512_cvttpd_epi32(uy), max_ky), zero_i);
    const __m512d fx = _mm512_sub_pd(ux, _mm512_cvtepi32_pd(kx));
    const __m512d fy = _mm512_sub_pd(uy, _mm512_cvtepi32_pd(ky));
    const __m256i index =
        _mm256_add_epi32(vlayer, _mm256_add_epi32(kx, _mm256_mullo_epi32(ky, stride_y)));
    alignas(32) std::int32_t offsets[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(offsets), index);
    __m512d c000, c100, c010, c110, c001, c101, c011, c111;
    pairsLanes(row00, offsets, &c000, &c100);
    pairsLanes(row10, offsets, &c010, &c110);
    pairsLanes(row01, offsets, &c001, &c101);
    pairsLanes(row11, offsets, &c011, &c111);
    const __m512d c0 = lerpLanes(lerpLanes(c000, c100, fx), lerpLanes(c010, c110, fx), fy);
    const __m512d c1 = lerpLanes(lerpLanes(c001, c101, fx), lerpLanes(c011, c111, fx), fy);
    // std::max(xi, 0.0) == maxpd(0, xi); std::max(0.0, a) == maxpd(a, 0) (see terms4()).
    const __m512d xi = _mm512_max_pd(zero, lerpLanes(c0, c1, vfz));
    const __m512d excess =
        _mm512_sub_pd(_mm512_set1_pd(table.radius_sq[i]), _mm512_mul_pd(xi, xi));
    sum = _mm512_mask_add_pd(sum, in, sum, _mm512_max_pd(excess, zero));  // eq. (14), i order
  }
  return sum;
}

__attribute__((target("avx512f"))) void factorsAvx512(
    const TrustConfig& config, const SphereTable& table, const GridGeometry& g,
    const Eigen::Vector3d* p, const Eigen::Vector3d* v, const double* yaw, int n, double* safety,
    double* visibility, unsigned char* ok) {
  alignas(64) double px[kLaneBlock], py[kLaneBlock], tx[kLaneBlock], ty[kLaneBlock],
      fz[kLaneBlock];
  alignas(64) std::int32_t layer[kLaneBlock];
  const double range_m = config.visibility_range_m;  // SPEC 3.4: c - p = L (cos θ, sin θ, 0)
  for (int begin = 0; begin < n; begin += kLaneBlock) {
    const int count = std::min(kLaneBlock, n - begin);
    const int padded = (count + 7) & ~7;
    // Pass 1, per sample: the vehicle query and S (sampleOnGrid() without the spheres).
    for (int j = 0; j < padded; ++j) {
      const int s = begin + j;
      px[j] = py[j] = tx[j] = ty[j] = fz[j] = 0.0;
      layer[j] = 0;
      if (j >= count) {
        continue;
      }
      ok[s] = 0;
      safety[s] = 1.0;  // SampleFactors' defaults when no sample is taken
      visibility[s] = 1.0;
      if (!p[s].allFinite() || !v[s].allFinite() || !std::isfinite(yaw[s])) {
        continue;
      }
      double clearance_m = 0.0;
      Eigen::Vector3d gradient_W = Eigen::Vector3d::Zero();
      int kz = 0;
      double weight_z = 0.0;
      if (!gridDistanceAndGradient(g, p[s], &clearance_m, &gradient_W, &kz, &weight_z) ||
          !std::isfinite(clearance_m) || !gradient_W.allFinite()) {
        continue;
      }
      double approach_speed_mps = 0.0;
      safety[s] = detail::safety(config, clearance_m, gradient_W, v[s], &approach_speed_mps);
      ok[s] = 1;
      px[j] = p[s].x();
      py[j] = p[s].y();
      tx[j] = range_m * std::cos(yaw[s]);
      ty[j] = range_m * std::sin(yaw[s]);
      fz[j] = weight_z;
      layer[j] = static_cast<std::int32_t>(g.stride_z * static_cast<std::size_t>(kz));
    }
    if (table.count == 0) {
      continue;  // F = 1
    }
    // Pass 2, 8 samples per vector: the spheres of eqs. (13)-(15).
    for (int j0 = 0; j0 < count; j0 += 8) {
      __mmask8 live = 0;
      for (int l = 0; l < 8 && j0 + l < count; ++l) {
        live = static_cast<__mmask8>(live | (ok[begin + j0 + l] != 0 ? 1u << l : 0u));
      }
      if (live == 0) {
        continue;
      }
      const __m512d occluded = occludedLanes(g, table, live, px + j0, py + j0, tx + j0, ty + j0,
                                             fz + j0, layer + j0);
      // visibilityFrom(): F = 1 - occluded / Σ r_i^2 (Σ r_i^2 > 0 when there are spheres
      // unless ρ L = 0; then F = 1).
      const __m512d f =
          table.total > 0.0
              ? _mm512_sub_pd(_mm512_set1_pd(1.0),
                              _mm512_div_pd(occluded, _mm512_set1_pd(table.total)))
              : _mm512_set1_pd(1.0);
      _mm512_mask_storeu_pd(visibility + begin + j0, live, f);
    }
  }
}

GridSimd cpuLevel() {
  if (__builtin_cpu_supports("avx512f")) return GridSimd::kAvx512;
  if (__builtin_cpu_supports("avx2")) return GridSimd::kAvx2;
  return GridSimd::kScalar;
}
#else
GridSimd cpuLevel() { return GridSimd::kScalar; }
#endif

// 32-bit gather indices within a layer (the LocalEsdf window has 2^14 voxels per layer).
bool indicesFit(std::size_t stride_z) {
  return stride_z < static_cast<std::size_t>(std::numeric_limits<int>::max());
}

std::atomic<int>& levelInUse() {
  static std::atomic<int> level{static_cast<int>(cpuLevel())};
  return level;
}

}  // namespace

GridSimd gridSimdSupported() {
  static const GridSimd supported = cpuLevel();
  return supported;
}

GridSimd gridSimd() { return static_cast<GridSimd>(levelInUse().load(std::memory_order_relaxed)); }

GridSimd setGridSimd(GridSimd level) {
  const int use = std::min(static_cast<int>(level), static_cast<int>(gridSimdSupported()));
  levelInUse().store(use, std::memory_order_relaxed);
  return static_cast<GridSimd>(use);
}

double occludedOnLineSimd(const GridLine& line, const SphereTable& table) {
#ifdef TRUSTFLY_TRUST_SIMD_KERNELS
  const GridSimd level = indicesFit(line.stride_z) ? gridSimd() : GridSimd::kScalar;
  if (level == GridSimd::kAvx512) {
    return occludedAvx512Entry(line, table);
  }
  if (level == GridSimd::kAvx2) {
    return occludedAvx2Entry(line, table);
  }
#endif
  return OccludedScalar{}(line, table);
}

void gridFactors(const TrustConfig& config, const SphereTable& table, const GridGeometry& g,
                 const Eigen::Vector3d* positions_W, const Eigen::Vector3d* velocities_W,
                 const double* yaws_rad, int n, double* safety, double* visibility,
                 unsigned char* ok) {
  if (config.prediction == PredictionMode::kFast &&
      fastGridFactors(config, table, g, positions_W, velocities_W, yaws_rad, n, safety,
                      visibility, ok)) {
    return;
  }
#ifdef TRUSTFLY_TRUST_SIMD_KERNELS
  const GridSimd level = indicesFit(g.stride_z) ? gridSimd() : GridSimd::kScalar;
  if (level == GridSimd::kAvx512 &&
      indicesFit(g.stride_z * static_cast<std::size_t>(g.max_cell[2] + 2))) {
    factorsAvx512(config, table, g, positions_W, velocities_W, yaws_rad, n, safety, visibility,
                  ok);
    return;
  }
  if (level == GridSimd::kAvx2) {
    factorsAvx2(config, table, g, positions_W, velocities_W, yaws_rad, n, safety, visibility, ok);
    return;
  }
#endif
  factorsScalar(config, table, g, positions_W, velocities_W, yaws_rad, n, safety, visibility, ok);
}

}  // namespace trustfly::trust::detail
