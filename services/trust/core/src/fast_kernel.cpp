// Fast forward-prediction kernel (TrustConfig::prediction = PredictionMode::kFast; AVX-512F).
//
// The same equations as the exact kernels (grid_kernel.cpp), with three bounded
// approximations, each far below the model's own resolution:
//   * visibility (13)-(15): the trilinear ESDF reads at the sphere centres, Ξ^2 and the sum of
//     eq. (14) in float, 16 samples per vector (lanes = samples, loop over the spheres); the
//     cell coordinate is u = u_0 + ψ_i du in float with u_0, du rounded from the exact doubles.
//     Which spheres lie in the window is decided exactly as the exact path does (doubles, per
//     line), so the only error is float rounding of a continuous function (measured
//     |ΔF| <= 2.2e-7);
//   * sin/cos of the yaw: Cody-Waite reduction by π/2 and Taylor polynomials to degree 15/16
//     (a few ulp in double); |yaw| > 1e5 rad uses libm;
//   * exp of eq. (12): reduction by ln 2 and a degree-13 Taylor polynomial (a few ulp).
// The vehicle query (distance, gradient, v_d of eqs. (10)-(11)) is the exact kernel's double
// arithmetic, 8 samples per vector. Every lane depends on its own sample only, so results do not
// depend on how samples are blocked: chained tree segments equal whole paths bit for bit, and
// the same inputs give the same bits. The measured error bound is asserted in
// tests/unit/trust/test_trust_fast_prediction.cpp and reported by bench/trust.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "trustfly/trust/trust_model.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define TRUSTFLY_TRUST_FAST_KERNEL 1
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // immintrin.h, see grid_kernel.cpp
#endif
#include <immintrin.h>
#endif

namespace trustfly::trust::detail {

#ifdef TRUSTFLY_TRUST_FAST_KERNEL
namespace {

#define TRUSTFLY_FAST_INLINE __attribute__((target("avx512f"), always_inline)) inline

constexpr int kBlock = 16;  // samples per sphere pass (one float vector)

// exp(x) for x <= 0, 8 lanes: x = k ln2 + r, |r| <= ln2/2, exp(r) by Taylor to r^13 (truncation
// < 2e-17 relative), 2^k by scalef (exact scaling, gradual underflow; x < -746 gives 0).
TRUSTFLY_FAST_INLINE __m512d expNonPositive(__m512d x) {
  x = _mm512_max_pd(x, _mm512_set1_pd(-746.0));
  const __m512d k = _mm512_roundscale_pd(_mm512_mul_pd(x, _mm512_set1_pd(1.4426950408889634)),
                                         _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  // fdlibm's split of ln 2: k * ln2_hi is exact for |k| < 2^11.
  __m512d r = _mm512_fnmadd_pd(k, _mm512_set1_pd(6.93147180369123816490e-01), x);
  r = _mm512_fnmadd_pd(k, _mm512_set1_pd(1.90821492927058770002e-10), r);
  static constexpr double kInvFact[] = {1.0 / 6227020800.0, 1.0 / 479001600.0, 1.0 / 39916800.0,
                                        1.0 / 3628800.0,    1.0 / 362880.0,    1.0 / 40320.0,
                                        1.0 / 5040.0,       1.0 / 720.0,       1.0 / 120.0,
                                        1.0 / 24.0,         1.0 / 6.0,         0.5,
                                        1.0,                1.0};  // 1/13! .. 1/0!
  __m512d p = _mm512_set1_pd(kInvFact[0]);
  for (int i = 1; i < 14; ++i) {
    p = _mm512_fmadd_pd(p, r, _mm512_set1_pd(kInvFact[i]));
  }
  return _mm512_scalef_pd(p, k);
}

// sin and cos, 8 lanes, |x| <= 1e5: n = round(2x/π), r = x - n π/2 (three-part Cody-Waite,
// fdlibm's constants; the products are exact by FMA), |r| <= π/4; Taylor to r^15 / r^16
// (truncation < 5e-17); quadrant n mod 4 by masks.
TRUSTFLY_FAST_INLINE void sinCos(__m512d x, __m512d* sin_out, __m512d* cos_out) {
  const __m512d n = _mm512_roundscale_pd(_mm512_mul_pd(x, _mm512_set1_pd(0.63661977236758134)),
                                         _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m512d r = _mm512_fnmadd_pd(n, _mm512_set1_pd(1.57079632673412561417e+00), x);
  r = _mm512_fnmadd_pd(n, _mm512_set1_pd(6.07710050630396597660e-11), r);
  r = _mm512_fnmadd_pd(n, _mm512_set1_pd(2.02226624871116645580e-21), r);
  const __m512d r2 = _mm512_mul_pd(r, r);
  // sin r = r (1 - r^2/3! + ... - r^14/15!), cos r = 1 - r^2/2! + ... + r^16/16!
  static constexpr double kSin[] = {-1.0 / 1307674368000.0, 1.0 / 6227020800.0,
                                    -1.0 / 39916800.0,      1.0 / 362880.0,
                                    -1.0 / 5040.0,          1.0 / 120.0,
                                    -1.0 / 6.0,             1.0};
  static constexpr double kCos[] = {1.0 / 20922789888000.0, -1.0 / 87178291200.0,
                                    1.0 / 479001600.0,      -1.0 / 3628800.0,
                                    1.0 / 40320.0,          -1.0 / 720.0,
                                    1.0 / 24.0,             -0.5,
                                    1.0};
  __m512d s = _mm512_set1_pd(kSin[0]);
  for (int i = 1; i < 8; ++i) s = _mm512_fmadd_pd(s, r2, _mm512_set1_pd(kSin[i]));
  s = _mm512_mul_pd(s, r);
  __m512d c = _mm512_set1_pd(kCos[0]);
  for (int i = 1; i < 9; ++i) c = _mm512_fmadd_pd(c, r2, _mm512_set1_pd(kCos[i]));
  // q = n mod 4 in {0, 1, 2, 3}, exactly (n is an integer-valued double).
  const __m512d q = _mm512_sub_pd(
      n, _mm512_mul_pd(_mm512_set1_pd(4.0),
                       _mm512_roundscale_pd(_mm512_mul_pd(n, _mm512_set1_pd(0.25)),
                                            _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC)));
  const __mmask8 q1 = _mm512_cmp_pd_mask(q, _mm512_set1_pd(1.0), _CMP_EQ_OQ);
  const __mmask8 q2 = _mm512_cmp_pd_mask(q, _mm512_set1_pd(2.0), _CMP_EQ_OQ);
  const __mmask8 q3 = _mm512_cmp_pd_mask(q, _mm512_set1_pd(3.0), _CMP_EQ_OQ);
  const __mmask8 swap = static_cast<__mmask8>(q1 | q3);
  const __m512d zero = _mm512_setzero_pd();
  __m512d sin_x = _mm512_mask_blend_pd(swap, s, c);  // q: 0 s, 1 c, 2 -s, 3 -c
  __m512d cos_x = _mm512_mask_blend_pd(swap, c, s);  // q: 0 c, 1 -s, 2 -c, 3 s
  sin_x = _mm512_mask_sub_pd(sin_x, static_cast<__mmask8>(q2 | q3), zero, sin_x);
  cos_x = _mm512_mask_sub_pd(cos_x, static_cast<__mmask8>(q1 | q2), zero, cos_x);
  *sin_out = sin_x;
  *cos_out = cos_x;
}

TRUSTFLY_FAST_INLINE __m512d lerpD(__m512d a, __m512d b, __m512d t) {  // a + t (b - a)
  return _mm512_add_pd(a, _mm512_mul_pd(t, _mm512_sub_pd(b, a)));
}

// Two adjacent floats c[o], c[o + 1] of `row` per lane, from scalar 64-bit loads (faster than
// the microcoded gathers on the CPUs measured); offsets[l] must address the grid for every lane
// (the callers clamp the cells).
TRUSTFLY_FAST_INLINE __m512d pairs8(const float* row, const std::int32_t* offsets) {
  auto at = [row, offsets](int l) {
    double pair;
    std::memcpy(&pair, row + offsets[l], sizeof pair);
    return pair;
  };
  return _mm512_setr_pd(at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7));
}

// The x-neighbour pairs of 8 cells (double lanes) of `row`, split into c[o] and c[o + 1].
TRUSTFLY_FAST_INLINE void pairsLoadD(const float* row, const std::int32_t* offsets, __m512d* x0,
                                     __m512d* x1) {
  const __m512 split = _mm512_permutexvar_ps(
      _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 1, 3, 5, 7, 9, 11, 13, 15),
      _mm512_castpd_ps(pairs8(row, offsets)));
  *x0 = _mm512_cvtps_pd(_mm512_castps512_ps256(split));
  *x1 = _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(split), 1)));
}

TRUSTFLY_FAST_INLINE __mmask8 finiteMask(__m512d x) {  // x - x == 0 unless x is inf or NaN
  return _mm512_cmp_pd_mask(_mm512_sub_pd(x, x), _mm512_setzero_pd(), _CMP_EQ_OQ);
}

TRUSTFLY_FAST_INLINE __mmask8 inDomainMask(__mmask8 m, __m512d u, double u_max) {
  m = _mm512_mask_cmp_pd_mask(m, u, _mm512_set1_pd(-GridGeometry::kEps), _CMP_GE_OQ);
  return _mm512_mask_cmp_pd_mask(m, u, _mm512_set1_pd(u_max), _CMP_LE_OQ);
}

// Lanes of m whose sphere at ψ has its centre p + ψ (c - p) in the window (x, y), computed as
// visibilityOnGridAt()'s inside().
TRUSTFLY_FAST_INLINE __mmask8 sphereInside(const GridGeometry& g, __mmask8 m, __m512d px,
                                           __m512d py, __m512d dx, __m512d dy, double psi) {
  const __m512d vpsi = _mm512_set1_pd(psi), inv_h = _mm512_set1_pd(g.inv_h);
  const __m512d sx = _mm512_mul_pd(
      _mm512_sub_pd(_mm512_add_pd(px, _mm512_mul_pd(vpsi, dx)), _mm512_set1_pd(g.origin[0])),
      inv_h);
  const __m512d sy = _mm512_mul_pd(
      _mm512_sub_pd(_mm512_add_pd(py, _mm512_mul_pd(vpsi, dy)), _mm512_set1_pd(g.origin[1])),
      inv_h);
  return inDomainMask(inDomainMask(m, sx, g.u_max[0]), sy, g.u_max[1]);
}

// Per-sample inputs of the sphere pass (SoA, one block).
struct Lines {
  alignas(64) float u0x[kBlock], u0y[kBlock], dux[kBlock], duy[kBlock], fz[kBlock];
  alignas(64) std::int32_t layer[kBlock], lo[kBlock], hi[kBlock];
};

// x, y, z of `count` (1..8) consecutive Vector3d (3 contiguous doubles each) into lanes; lanes
// >= count are 0.
TRUSTFLY_FAST_INLINE void deinterleave3(const double* xyz, int count, __m512d* x, __m512d* y,
                                        __m512d* z) {
  const std::uint32_t bits = (1u << (3 * count)) - 1u;
  const __m512d a = _mm512_maskz_loadu_pd(static_cast<__mmask8>(bits), xyz);
  const __m512d b = _mm512_maskz_loadu_pd(static_cast<__mmask8>(bits >> 8), xyz + 8);
  const __m512d c = _mm512_maskz_loadu_pd(static_cast<__mmask8>(bits >> 16), xyz + 16);
  // element e of the 24 is in a (e < 8), b (8 <= e < 16) or c; x = 0, 3, .., 21, y = 1, 4, ..,
  // z = 2, 5, ...: first from a|b (indices 0..15), then the rest from c (indices 8..15).
  *x = _mm512_permutex2var_pd(
      _mm512_permutex2var_pd(a, _mm512_setr_epi64(0, 3, 6, 9, 12, 15, 0, 0), b),
      _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 10, 13), c);
  *y = _mm512_permutex2var_pd(
      _mm512_permutex2var_pd(a, _mm512_setr_epi64(1, 4, 7, 10, 13, 0, 0, 0), b),
      _mm512_setr_epi64(0, 1, 2, 3, 4, 8, 11, 14), c);
  *z = _mm512_permutex2var_pd(
      _mm512_permutex2var_pd(a, _mm512_setr_epi64(2, 5, 8, 11, 14, 0, 0, 0), b),
      _mm512_setr_epi64(0, 1, 2, 3, 4, 9, 12, 15), c);
}

// Pass 1 for the first min(count, 8) samples (lanes) at p, v, yaw: validity, the vehicle query and S (eqs. (10)-(12))
// in the exact kernel's double arithmetic (gridDistanceAndGradient(), safety()) except exp;
// c - p = L (cos θ, sin θ, 0); the line inputs of the sphere pass. Returns the lanes that take a
// sample.
TRUSTFLY_FAST_INLINE __mmask8 vehicleLanes(const TrustConfig& config, const SphereTable& table,
                                           const GridGeometry& g, const Eigen::Vector3d* p,
                                           const Eigen::Vector3d* v, const double* yaw, int count,
                                           double* safety, Lines* lines, int lane0) {
  count = std::min(count, 8);
  // AoS -> SoA: Vector3d arrays are 3 contiguous doubles per element.
  const auto lanes = static_cast<__mmask8>((1u << count) - 1u);  // count in [1, 8]
  __m512d px, py, pz, vx, vy, vz;
  deinterleave3(p[0].data(), count, &px, &py, &pz);
  deinterleave3(v[0].data(), count, &vx, &vy, &vz);
  __m512d theta = _mm512_maskz_loadu_pd(lanes, yaw);
  const auto finite = static_cast<__mmask8>(
      lanes & finiteMask(px) & finiteMask(py) & finiteMask(pz) & finiteMask(vx) &
      finiteMask(vy) & finiteMask(vz) & finiteMask(theta));
  // Lanes without a sample compute on zeros (never NaN).
  px = _mm512_maskz_mov_pd(finite, px);
  py = _mm512_maskz_mov_pd(finite, py);
  pz = _mm512_maskz_mov_pd(finite, pz);
  vx = _mm512_maskz_mov_pd(finite, vx);
  vy = _mm512_maskz_mov_pd(finite, vy);
  vz = _mm512_maskz_mov_pd(finite, vz);
  theta = _mm512_maskz_mov_pd(finite, theta);
  const __m512d inv_h = _mm512_set1_pd(g.inv_h);
  const __m512d zero = _mm512_setzero_pd();
  // gridDistanceAndGradient(): u = (p - o) / h, domain, cell k = min(trunc(u), size - 2).
  const __m512d ux = _mm512_mul_pd(_mm512_sub_pd(px, _mm512_set1_pd(g.origin[0])), inv_h);
  const __m512d uy = _mm512_mul_pd(_mm512_sub_pd(py, _mm512_set1_pd(g.origin[1])), inv_h);
  const __m512d uz = _mm512_mul_pd(_mm512_sub_pd(pz, _mm512_set1_pd(g.origin[2])), inv_h);
  __mmask8 ok = inDomainMask(finite, ux, g.u_max[0]);
  ok = inDomainMask(ok, uy, g.u_max[1]);
  ok = inDomainMask(ok, uz, g.u_max[2]);
  if (ok == 0) {
    return 0;
  }
  // Cells clamped to [0, size - 2]: every lane addresses the grid (loads are not masked).
  const __m256i kx = _mm256_max_epi32(
      _mm256_min_epi32(_mm512_cvttpd_epi32(ux), _mm256_set1_epi32(g.max_cell[0])),
      _mm256_setzero_si256());
  const __m256i ky = _mm256_max_epi32(
      _mm256_min_epi32(_mm512_cvttpd_epi32(uy), _mm256_set1_epi32(g.max_cell[1])),
      _mm256_setzero_si256());
  // kz also clamped below at 0: lanes without a sample keep an in-grid layer (the sphere pass
  // reads every lane's cells unmasked).
  const __m256i kz = _mm256_max_epi32(
      _mm256_min_epi32(_mm512_cvttpd_epi32(uz), _mm256_set1_epi32(g.max_cell[2])),
      _mm256_setzero_si256());
  const __m512d tx = _mm512_sub_pd(ux, _mm512_cvtepi32_pd(kx));
  const __m512d ty = _mm512_sub_pd(uy, _mm512_cvtepi32_pd(ky));
  const __m512d tz = _mm512_sub_pd(uz, _mm512_cvtepi32_pd(kz));
  const __m256i layer =
      _mm256_mullo_epi32(kz, _mm256_set1_epi32(static_cast<std::int32_t>(g.stride_z)));
  const __m256i index = _mm256_add_epi32(
      layer,
      _mm256_add_epi32(kx, _mm256_mullo_epi32(ky, _mm256_set1_epi32(static_cast<std::int32_t>(
                                                      g.stride_y)))));
  __m512d c0_, c1_, c2_, c3_, c4_, c5_, c6_, c7_;
  alignas(32) std::int32_t offsets[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(offsets), index);
  pairsLoadD(g.data, offsets, &c0_, &c1_);
  pairsLoadD(g.data + g.stride_y, offsets, &c2_, &c3_);
  pairsLoadD(g.data + g.stride_z, offsets, &c4_, &c5_);
  pairsLoadD(g.data + g.stride_z + g.stride_y, offsets, &c6_, &c7_);
  const __m512d c00 = lerpD(c0_, c1_, tx), c10 = lerpD(c2_, c3_, tx);
  const __m512d c01 = lerpD(c4_, c5_, tx), c11 = lerpD(c6_, c7_, tx);
  const __m512d c0 = lerpD(c00, c10, ty), c1 = lerpD(c01, c11, ty);
  const __m512d distance = lerpD(c0, c1, tz);
  const __m512d dx00 = _mm512_sub_pd(c1_, c0_), dx10 = _mm512_sub_pd(c3_, c2_);
  const __m512d dx01 = _mm512_sub_pd(c5_, c4_), dx11 = _mm512_sub_pd(c7_, c6_);
  const __m512d dx0 = lerpD(dx00, dx10, ty), dx1 = lerpD(dx01, dx11, ty);
  const __m512d gx = _mm512_mul_pd(lerpD(dx0, dx1, tz), inv_h);
  const __m512d gy =
      _mm512_mul_pd(lerpD(_mm512_sub_pd(c10, c00), _mm512_sub_pd(c11, c01), tz), inv_h);
  const __m512d gz = _mm512_mul_pd(_mm512_sub_pd(c1, c0), inv_h);
  ok = static_cast<__mmask8>(ok & finiteMask(distance) & finiteMask(gx) & finiteMask(gy) &
                             finiteMask(gz));
  // safety(): v_d = -v·ĝ (|g| > 1e-9) else |v|; approach-only max(v_d, 0); S = exp(-γ v_d^2 /
  // (2 max(Δd, ε))); contact gives 0 (zero_in_collision).
  const __m512d g_norm = _mm512_sqrt_pd(
      _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(gx, gx), _mm512_mul_pd(gy, gy)),
                    _mm512_mul_pd(gz, gz)));
  const __m512d v_dot_g =
      _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(vx, gx), _mm512_mul_pd(vy, gy)),
                    _mm512_mul_pd(vz, gz));
  const __mmask8 has_direction = _mm512_cmp_pd_mask(g_norm, _mm512_set1_pd(1e-9), _CMP_GT_OQ);
  // |v| only where no direction is known (flat field; rare).
  const __m512d v_norm =
      (ok & ~has_direction) != 0
          ? _mm512_sqrt_pd(_mm512_add_pd(
                _mm512_add_pd(_mm512_mul_pd(vx, vx), _mm512_mul_pd(vy, vy)),
                _mm512_mul_pd(vz, vz)))
          : zero;
  __m512d v_d = _mm512_mask_div_pd(v_norm, has_direction, _mm512_sub_pd(zero, v_dot_g), g_norm);
  if (config.approach_mode == ApproachMode::kApproachOnly) {
    v_d = _mm512_max_pd(v_d, zero);
  }
  const __m512d delta_d = _mm512_max_pd(distance, _mm512_set1_pd(config.safety_min_distance_m));
  const __m512d exponent = _mm512_div_pd(
      _mm512_mul_pd(_mm512_mul_pd(_mm512_set1_pd(-config.safety_gamma_s2pm), v_d), v_d),
      _mm512_mul_pd(_mm512_set1_pd(2.0), delta_d));
  // min(., 1): the polynomial may round a hair above 1 for exponents near 0 (S is in [0, 1]).
  __m512d s = _mm512_min_pd(expNonPositive(exponent), _mm512_set1_pd(1.0));
  if (config.safety_zero_in_collision) {
    s = _mm512_mask_mov_pd(s, _mm512_cmp_pd_mask(distance, zero, _CMP_LE_OQ), zero);
  }
  _mm512_mask_storeu_pd(safety, ok, s);
  // c - p = L (cos θ, sin θ, 0) (SPEC 3.4); |θ| > 1e5 rad (beyond the reduction): libm.
  __m512d sin_t, cos_t;
  sinCos(theta, &sin_t, &cos_t);
  const __m512d range = _mm512_set1_pd(config.visibility_range_m);
  __m512d dx = _mm512_mul_pd(range, cos_t), dy = _mm512_mul_pd(range, sin_t);
  const auto big = static_cast<__mmask8>(
      ok & ~_mm512_cmp_pd_mask(_mm512_abs_pd(theta), _mm512_set1_pd(1e5), _CMP_LE_OQ));
  if (big != 0) {
    alignas(64) double t[8], cx[8], cy[8];
    _mm512_store_pd(t, theta);
    _mm512_store_pd(cx, dx);
    _mm512_store_pd(cy, dy);
    for (int l = 0; l < 8; ++l) {
      if ((big >> l & 1u) != 0) {
        cx[l] = config.visibility_range_m * std::cos(t[l]);
        cy[l] = config.visibility_range_m * std::sin(t[l]);
      }
    }
    dx = _mm512_load_pd(cx);
    dy = _mm512_load_pd(cy);
  }
  // The spheres in the window, decided in double as visibilityOnGridAt() does: when the first
  // and the last are inside, all are; else (the line leaves the window) they form an interval
  // [lo, hi) in ψ (the computed u are monotone in ψ).
  __mmask8 full = 0;
  if (table.count > 0) {
    full = sphereInside(g, sphereInside(g, ok, px, py, dx, dy, table.psi[0]), px, py, dx, dy,
                        table.psi[table.count - 1]);
  }
  _mm256_storeu_ps(lines->u0x + lane0, _mm512_cvtpd_ps(ux));
  _mm256_storeu_ps(lines->u0y + lane0, _mm512_cvtpd_ps(uy));
  _mm256_storeu_ps(lines->dux + lane0, _mm512_cvtpd_ps(_mm512_mul_pd(dx, inv_h)));
  _mm256_storeu_ps(lines->duy + lane0, _mm512_cvtpd_ps(_mm512_mul_pd(dy, inv_h)));
  _mm256_storeu_ps(lines->fz + lane0, _mm512_cvtpd_ps(tz));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(lines->layer + lane0), layer);
  // [lo, hi): all spheres where both ends are inside; else the first and one past the last
  // sphere inside (an interval, see above; empty = 0, 0), scanned 8 lanes at a time.
  __m512d lo = zero;
  __m512d hi = _mm512_maskz_mov_pd(full, _mm512_set1_pd(static_cast<double>(table.count)));
  const auto partial = static_cast<__mmask8>(table.count > 0 ? ok & ~full : 0);
  if (partial != 0) {
    __mmask8 seen = 0;
    for (int i = 0; i < table.count; ++i) {
      const __mmask8 in = sphereInside(g, partial, px, py, dx, dy, table.psi[i]);
      lo = _mm512_mask_mov_pd(lo, static_cast<__mmask8>(in & ~seen),
                              _mm512_set1_pd(static_cast<double>(i)));
      hi = _mm512_mask_mov_pd(hi, in, _mm512_set1_pd(static_cast<double>(i + 1)));
      seen = static_cast<__mmask8>(seen | in);
    }
  }
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(lines->lo + lane0), _mm512_cvtpd_epi32(lo));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(lines->hi + lane0), _mm512_cvtpd_epi32(hi));
  return ok;
}

TRUSTFLY_FAST_INLINE __m512 lerpF(__m512 a, __m512 b, __m512 t) {  // a + t (b - a)
  return _mm512_fmadd_ps(t, _mm512_sub_ps(b, a), a);
}

// The same for 16 cells (float lanes): two halves of 8.
TRUSTFLY_FAST_INLINE void pairsLoadF(const float* row, const std::int32_t* offsets, bool upper,
                                     __m512* x0, __m512* x1) {
  const __m512i lo = _mm512_castpd_si512(pairs8(row, offsets));
  // Lanes 8..15 only when one of them is live (a block's tail often fills the lower half only).
  const __m512i hi =
      upper ? _mm512_castpd_si512(pairs8(row, offsets + 8)) : _mm512_setzero_si512();
  *x0 = _mm512_castsi512_ps(_mm512_permutex2var_epi32(
      lo, _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30), hi));
  *x1 = _mm512_castsi512_ps(_mm512_permutex2var_epi32(
      lo, _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31), hi));
}

// Pass 2: Σ_i max(0, r_i^2 - Ξ(c_i)^2) (eq. (14)) of 16 samples, spheres [lo, hi) per lane.
TRUSTFLY_FAST_INLINE __m512 occludedF(const GridGeometry& g, const SphereTable& table,
                                      const Lines& lines, __mmask16 live) {
  const __m512 u0x = _mm512_load_ps(lines.u0x), u0y = _mm512_load_ps(lines.u0y);
  const __m512 dux = _mm512_load_ps(lines.dux), duy = _mm512_load_ps(lines.duy);
  const __m512 fz = _mm512_load_ps(lines.fz);
  const __m512i layer = _mm512_load_si512(lines.layer);
  const __m512i lo = _mm512_load_si512(lines.lo), hi = _mm512_load_si512(lines.hi);
  const __m512i zero_i = _mm512_setzero_si512();
  const __m512i max_kx = _mm512_set1_epi32(g.max_cell[0]);
  const __m512i max_ky = _mm512_set1_epi32(g.max_cell[1]);
  const __m512i stride_y = _mm512_set1_epi32(static_cast<std::int32_t>(g.stride_y));
  const __m512 zero = _mm512_setzero_ps();
  const float* row00 = g.data;
  const float* row10 = g.data + g.stride_y;
  const float* row01 = g.data + g.stride_z;
  const float* row11 = g.data + g.stride_z + g.stride_y;
  const bool upper = (live >> 8) != 0;
  __m512 sum = zero;
  for (int i = 0; i < table.count; ++i) {
    const __m512i vi = _mm512_set1_epi32(i);
    const __mmask16 in = _mm512_mask_cmpgt_epi32_mask(
        _mm512_mask_cmple_epi32_mask(live, lo, vi), hi, vi);  // lo <= i < hi
    if (in == 0) {
      continue;
    }
    const __m512 psi = _mm512_set1_ps(static_cast<float>(table.psi[i]));
    const __m512 ux = _mm512_fmadd_ps(psi, dux, u0x);
    const __m512 uy = _mm512_fmadd_ps(psi, duy, u0y);
    // Cell clamped to [0, size - 2] both ways (float u may pass a window edge by rounding).
    const __m512i kx = _mm512_min_epi32(_mm512_max_epi32(_mm512_cvttps_epi32(ux), zero_i), max_kx);
    const __m512i ky = _mm512_min_epi32(_mm512_max_epi32(_mm512_cvttps_epi32(uy), zero_i), max_ky);
    const __m512 fx = _mm512_sub_ps(ux, _mm512_cvtepi32_ps(kx));
    const __m512 fy = _mm512_sub_ps(uy, _mm512_cvtepi32_ps(ky));
    const __m512i index =
        _mm512_add_epi32(layer, _mm512_add_epi32(kx, _mm512_mullo_epi32(ky, stride_y)));
    __m512 c000, c100, c010, c110, c001, c101, c011, c111;
    alignas(64) std::int32_t offsets[kBlock];
    _mm512_store_si512(offsets, index);
    pairsLoadF(row00, offsets, upper, &c000, &c100);
    pairsLoadF(row10, offsets, upper, &c010, &c110);
    pairsLoadF(row01, offsets, upper, &c001, &c101);
    pairsLoadF(row11, offsets, upper, &c011, &c111);
    const __m512 c0 = lerpF(lerpF(c000, c100, fx), lerpF(c010, c110, fx), fy);
    const __m512 c1 = lerpF(lerpF(c001, c101, fx), lerpF(c011, c111, fx), fy);
    const __m512 xi = _mm512_max_ps(lerpF(c0, c1, fz), zero);  // Ξ = max(ESDF, 0)
    const __m512 excess =
        _mm512_fnmadd_ps(xi, xi, _mm512_set1_ps(static_cast<float>(table.radius_sq[i])));
    sum = _mm512_mask_add_ps(sum, in, sum, _mm512_max_ps(excess, zero));
  }
  return sum;
}

__attribute__((target("avx512f"))) void fastFactorsAvx512(
    const TrustConfig& config, const SphereTable& table, const GridGeometry& g,
    const Eigen::Vector3d* p, const Eigen::Vector3d* v, const double* yaw, int n, double* safety,
    double* visibility, unsigned char* ok) {
  Lines lines{};
  for (int begin = 0; begin < n; begin += kBlock) {
    const int count = std::min(kBlock, n - begin);
    for (int j = 0; j < count; ++j) {
      safety[begin + j] = 1.0;  // SampleFactors' defaults when no sample is taken
      visibility[begin + j] = 1.0;
    }
    const __mmask8 ok_lo = vehicleLanes(config, table, g, p + begin, v + begin, yaw + begin,
                                        count, safety + begin, &lines, 0);
    const __mmask8 ok_hi =
        count > 8 ? vehicleLanes(config, table, g, p + begin + 8, v + begin + 8, yaw + begin + 8,
                                 count - 8, safety + begin + 8, &lines, 8)
                  : static_cast<__mmask8>(0);
    if (count <= 8) {
      for (int j = 8; j < kBlock; ++j) lines.lo[j] = lines.hi[j] = 0;
    }
    const auto live = static_cast<__mmask16>(ok_lo | (static_cast<unsigned>(ok_hi) << 8));
    for (int j = 0; j < count; ++j) {
      ok[begin + j] = (live >> j & 1u) != 0 ? 1 : 0;
    }
    if (live == 0 || table.count == 0) {
      continue;
    }
    const __m512 occluded = occludedF(g, table, lines, live);
    // F = 1 - Σ / Σ r_i^2 (eq. (15)) in double.
    const __m512d total = _mm512_set1_pd(table.total);
    const __m512d one = _mm512_set1_pd(1.0);
    const __m512d occ_lo = _mm512_cvtps_pd(_mm512_castps512_ps256(occluded));
    const __m512d occ_hi = _mm512_cvtps_pd(
        _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(occluded), 1)));
    // Clamped at 0: the float terms (r_i^2 rounded to float) may sum to a hair above Σ r_i^2
    // when every sphere is fully occluded; the exact F is in [0, 1] (and the filter rejects
    // anything else).
    const __m512d zero = _mm512_setzero_pd();
    if (table.total > 0.0) {
      _mm512_mask_storeu_pd(visibility + begin, ok_lo,
                            _mm512_max_pd(_mm512_sub_pd(one, _mm512_div_pd(occ_lo, total)), zero));
      _mm512_mask_storeu_pd(
          visibility + begin + 8, ok_hi,
          _mm512_max_pd(_mm512_sub_pd(one, _mm512_div_pd(occ_hi, total)), zero));
    }
  }
}

}  // namespace
#endif

bool fastGridFactors(const TrustConfig& config, const SphereTable& table, const GridGeometry& g,
                     const Eigen::Vector3d* positions_W, const Eigen::Vector3d* velocities_W,
                     const double* yaws_rad, int n, double* safety, double* visibility,
                     unsigned char* ok) {
#ifdef TRUSTFLY_TRUST_FAST_KERNEL
  // 32-bit voxel indices over the whole grid (the LocalEsdf window has 2^19 voxels).
  const std::size_t voxels = g.stride_z * static_cast<std::size_t>(g.max_cell[2] + 2);
  if (gridSimd() == GridSimd::kAvx512 &&
      voxels < static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    fastFactorsAvx512(config, table, g, positions_W, velocities_W, yaws_rad, n, safety,
                      visibility, ok);
    return true;
  }
#endif
  (void)config, (void)table, (void)g, (void)positions_W, (void)velocities_W, (void)yaws_rad,
      (void)n, (void)safety, (void)visibility, (void)ok;
  return false;
}

}  // namespace trustfly::trust::detail
