#include "trustfly/perception/signed_edt.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace trustfly::perception {

namespace {

using Parabola = SignedEdt::Parabola;

// Squared distances are exact integers in float (< 2^24) and the envelope's products fit int64
// for windows up to this many voxels along an axis.
constexpr int kMaxDimension = 2048;

// ceil(a / b) for b > 0 (integer division truncates towards zero).
inline int ceilDiv(int a, int b) { return a >= 0 ? (a + b - 1) / b : -((-a) / b); }

// Felzenszwalb-Huttenlocher lower envelope of the parabolas (q - p)^2 + f[p], in exact integer
// arithmetic and division-free: the top parabola k is popped when the new one q meets parabola
// k - 1 no later than k does (s(k-1, q) <= s(k-1, k), cross-multiplied; equivalent to FH's
// s(k, q) <= z[k]). The intersections of the parabolas left on the hull strictly increase.
inline void pushParabola(Parabola* hull, int* top, std::int32_t q, std::int32_t g) {
  const std::int32_t h = g + q * q;
  int k = *top;
  while (k > 0 && static_cast<std::int64_t>(h - hull[k - 1].h) * (hull[k].v - hull[k - 1].v) <=
                      static_cast<std::int64_t>(hull[k].h - hull[k - 1].h) * (q - hull[k - 1].v)) {
    --k;
  }
  hull[++k] = Parabola{q, h, g};
  *top = k;
}

// Hull of the finite entries of f[0], f[stride], ..., f[(n - 1) * stride] (kInfinity entries are
// not parabolas). Returns the number of hull parabolas.
inline int buildHull(const float* f, std::ptrdiff_t stride, int n, Parabola* hull) {
  int top = -1;
  for (int q = 0; q < n; ++q) {
    const float fq = f[q * stride];
    if (fq < SignedEdt::kInfinity) {
      pushParabola(hull, &top, q, static_cast<std::int32_t>(fq));
    }
  }
  return top + 1;
}

// d[q * stride] = lower envelope at q, q in [0, n), for a hull of m >= 1 parabolas. With few hull
// parabolas: parabola j is the lowest on [ceil(s(j-1, j)), ceil(s(j, j+1))) with s(j, j+1) =
// (h[j+1] - h[j]) / (2 (v[j+1] - v[j])), so one division per hull parabola replaces a test per
// output and each segment is a branch-free loop (vectorised for unit stride); (q - v)^2 + g is an
// exact integer below 2^24, so float arithmetic gives the same value as integer arithmetic.
template <bool kUnitStride>
inline void evalHull(const Parabola* hull, int m, int n, float* d, std::ptrdiff_t stride) {
  if (4 * m > n) {
    // Many short segments (the dense rows: nearly every site stays on the hull): advance to the
    // next parabola while it is no higher at q, h[j+1] - h[j] <= 2 q (v[j+1] - v[j]).
    int j = 0;
    for (int q = 0; q < n; ++q) {
      while (j + 1 < m && hull[j + 1].h - hull[j].h <= 2 * q * (hull[j + 1].v - hull[j].v)) {
        ++j;
      }
      const std::int32_t t = q - hull[j].v;
      d[q * stride] = static_cast<float>(t * t + hull[j].g);
    }
    return;
  }
  int q = 0;
  for (int j = 0; j < m && q < n; ++j) {
    int end = n;
    if (j + 1 < m) {
      end = std::min(n, ceilDiv(hull[j + 1].h - hull[j].h, 2 * (hull[j + 1].v - hull[j].v)));
    }
    const float v = static_cast<float>(hull[j].v);
    const float g = static_cast<float>(hull[j].g);
    if constexpr (kUnitStride) {
      for (int p = q; p < end; ++p) {
        const float t = static_cast<float>(p) - v;
        d[p] = t * t + g;
      }
    } else {
      for (int p = q; p < end; ++p) {
        const float t = static_cast<float>(p) - v;
        d[p * stride] = t * t + g;
      }
    }
    q = std::max(q, end);
  }
}

}  // namespace

SignedEdt::SignedEdt(const Eigen::Vector3i& size) { resize(size); }

void SignedEdt::resize(const Eigen::Vector3i& size) {
  size_ = size.cwiseMax(1);
  if (size_.maxCoeff() > kMaxDimension) {
    throw std::invalid_argument(
        "SignedEdt: every dimension must be <= " + std::to_string(kMaxDimension) + " voxels");
  }
  n_ = static_cast<std::size_t>(size_.x()) * size_.y() * size_.z();
  out_sq_.assign(n_, kInfinity);
  in_sq_.assign(n_, kInfinity);
  const std::size_t sxy = static_cast<std::size_t>(size_.x()) * size_.y();
  if (size_.z() < 255) {
    column_u8_.assign(n_, 0u);
    column_u32_.clear();
  } else {
    column_u8_.clear();
    column_u32_.assign(n_, 0u);
  }
  sites_.assign(sxy, 0);
  site_begin_.assign(static_cast<std::size_t>(size_.x()) + 1, 0);
  x_sites_.assign(static_cast<std::size_t>(size_.x()), 0);
  x_site_count_ = 0;
  const int longest = size_.maxCoeff();
  row_occupied_.assign(static_cast<std::size_t>(size_.y()) * size_.z(), 0u);
  column_occupied_.assign(static_cast<std::size_t>(size_.x()) * size_.z(), 0u);
  block_.assign(static_cast<std::size_t>(longest), 0.0f);
  hull_.assign(static_cast<std::size_t>(longest), Parabola{0, 0, 0});
  layer_keep_.assign(static_cast<std::size_t>(size_.z()), 0);
  inside_ran_ = true;
  in_sq_valid_ = true;
}

const std::vector<float>& SignedEdt::squaredDistanceToFree() const {
  if (!in_sq_valid_) {
    // The inside transform was skipped because every occupied voxel (out_sq_ == 0) has a free
    // face neighbour: its squared distance to free space is exactly 1.
    for (std::size_t i = 0; i < n_; ++i) {
      in_sq_[i] = out_sq_[i] == 0.0f ? 1.0f : 0.0f;
    }
    in_sq_valid_ = true;
  }
  return in_sq_;
}

template <typename ColumnT>
const ColumnT* SignedEdt::columnDistances() const {
  if constexpr (std::is_same_v<ColumnT, std::uint8_t>) {
    return column_u8_.data();
  } else {
    return column_u32_.data();
  }
}

template <typename ColumnT>
void SignedEdt::passZColumns(const std::uint8_t* occupied) {
  // First axis (z): the exact 1-D distance to the nearest occupied voxel of the column, by a
  // forward and a backward sweep over whole xy slices in small integers (one byte per voxel for
  // the default 32-layer window): contiguous, vectorised loops over a quarter of the memory of a
  // float sweep. kNone (no occupied voxel in the column) saturates.
  constexpr ColumnT kNone = std::numeric_limits<ColumnT>::max();
  ColumnT* d = const_cast<ColumnT*>(columnDistances<ColumnT>());
  const std::size_t sxy = static_cast<std::size_t>(size_.x()) * size_.y();
  const int sz = size_.z();
  for (std::size_t i = 0; i < sxy; ++i) {
    d[i] = occupied[i] != 0 ? ColumnT{0} : kNone;
  }
  for (int z = 1; z < sz; ++z) {
    const std::uint8_t* occ = occupied + z * sxy;
    ColumnT* cur = d + z * sxy;
    const ColumnT* prev = cur - sxy;
    for (std::size_t i = 0; i < sxy; ++i) {
      const ColumnT p = prev[i];
      cur[i] = occ[i] != 0 ? ColumnT{0} : static_cast<ColumnT>(p + (p != kNone ? 1 : 0));
    }
  }
  for (int z = sz - 2; z >= 0; --z) {
    ColumnT* cur = d + z * sxy;
    const ColumnT* next = cur + sxy;
    for (std::size_t i = 0; i < sxy; ++i) {
      const ColumnT nx = next[i];
      cur[i] = std::min(cur[i], static_cast<ColumnT>(nx + (nx != kNone ? 1 : 0)));
    }
  }
  // The top layer of the forward sweep is finite exactly in the columns holding an occupied
  // voxel. Per x, the y of those columns are the only finite sites of the y lines (the same for
  // every z); the x holding at least one are the only finite sites of the x rows after the y pass.
  const ColumnT* top = d + static_cast<std::size_t>(sz - 1) * sxy;
  const int sx = size_.x();
  const int sy = size_.y();
  std::int32_t count = 0;
  std::int32_t x_count = 0;
  for (int x = 0; x < sx; ++x) {
    site_begin_[x] = count;
    for (int y = 0; y < sy; ++y) {
      sites_[count] = y;
      count += top[static_cast<std::size_t>(y) * sx + x] != kNone ? 1 : 0;
    }
    x_sites_[x_count] = x;
    x_count += count > site_begin_[x] ? 1 : 0;
  }
  site_begin_[sx] = count;
  x_site_count_ = x_count;
}

template <typename ColumnT>
void SignedEdt::passYSites() {
  // y lines (stride size_x): the envelope over the sites of the line only (columns with an
  // occupied voxel; every other entry is infinite), written along the line. Lines without a site
  // are neither read nor written: the x pass only reads the x that have sites.
  const ColumnT* d = columnDistances<ColumnT>();
  const int sx = size_.x();
  const int sy = size_.y();
  const int sz = size_.z();
  const std::size_t sxy = static_cast<std::size_t>(sx) * sy;
  // A site whose dz^2 reaches the layer's keep bound cannot bring any value of the layer below
  // its clamp (its parabola is >= dz^2 everywhere), so it is left out; a line left without a site
  // is infinite.
  Parabola* hull = hull_.data();
  for (int z = 0; z < sz; ++z) {
    const std::size_t layer = static_cast<std::size_t>(z) * sxy;
    const std::int32_t keep = layer_keep_[z];
    for (std::int32_t k = 0; k < x_site_count_; ++k) {
      const std::int32_t x = x_sites_[k];
      const ColumnT* col = d + layer + x;
      int top = -1;
      for (std::int32_t s = site_begin_[x]; s < site_begin_[x + 1]; ++s) {
        const std::int32_t q = sites_[s];
        const std::int32_t dz = col[static_cast<std::size_t>(q) * sx];
        if (dz * dz < keep) {  // finite: a site column holds an occupied voxel
          pushParabola(hull, &top, q, dz * dz);
        }
      }
      float* line = out_sq_.data() + layer + x;
      if (top < 0) {
        for (int q = 0; q < sy; ++q) {
          line[static_cast<std::size_t>(q) * sx] = kInfinity;
        }
        continue;
      }
      evalHull<false>(hull, top + 1, sy, line, sx);
    }
  }
}

void SignedEdt::passXDense() {
  // x rows (contiguous), in place: the envelope over the x that have sites whose value after the
  // y pass lies below the layer's keep bound (the others, infinite ones included, cannot bring a
  // value of the row below its clamp). A row without such a site is infinite.
  const int sx = size_.x();
  const int sy = size_.y();
  const std::size_t rows = static_cast<std::size_t>(sy) * size_.z();
  const std::int32_t* xs = x_sites_.data();
  const std::int32_t count = x_site_count_;
  Parabola* hull = hull_.data();
  for (std::size_t r = 0; r < rows; ++r) {
    float* row = out_sq_.data() + r * sx;
    const float keep = static_cast<float>(layer_keep_[r / static_cast<std::size_t>(sy)]);
    std::int32_t k = 0;
    while (k < count && !(row[xs[k]] < keep)) {
      ++k;
    }
    if (k == count) {
      std::fill(row, row + sx, kInfinity);
      continue;
    }
    // pushParabola with the top two hull parabolas kept in registers: nearly every site stays on
    // the hull here, so the common push reads nothing back from the hull array.
    std::int32_t tv = xs[k];
    std::int32_t tg = static_cast<std::int32_t>(row[tv]);
    std::int32_t th = tg + tv * tv;
    hull[0] = Parabola{tv, th, tg};
    std::int32_t bv = 0;
    std::int32_t bh = 0;
    int top = 0;
    for (++k; k < count; ++k) {
      const std::int32_t q = xs[k];
      const float fq = row[q];
      if (!(fq < keep)) {
        continue;
      }
      const std::int32_t g = static_cast<std::int32_t>(fq);
      const std::int32_t h = g + q * q;
      while (top > 0 && static_cast<std::int64_t>(h - bh) * (tv - bv) <=
                            static_cast<std::int64_t>(th - bh) * (q - bv)) {
        --top;
        tv = bv;
        th = bh;
        if (top > 0) {
          bv = hull[top - 1].v;
          bh = hull[top - 1].h;
        }
      }
      bv = tv;
      bh = th;
      tv = q;
      th = h;
      hull[++top] = Parabola{q, h, g};
    }
    evalHull<true>(hull, top + 1, sx, row, 1);
  }
}

bool SignedEdt::hasInteriorVoxel(const std::uint8_t* occupied) const {
  // An occupied voxel is interior when none of its face neighbours inside the window is free
  // (a missing neighbour counts as occupied: there is no free voxel there). Otherwise its
  // distance to free space is exactly 1 voxel. Only the columns holding an occupied voxel
  // (the site lists of the z pass) are visited.
  const int sx = size_.x();
  const int sy = size_.y();
  const int sz = size_.z();
  const std::ptrdiff_t sxy = static_cast<std::ptrdiff_t>(sx) * sy;
  for (int x = 0; x < sx; ++x) {
    for (std::int32_t s = site_begin_[x]; s < site_begin_[x + 1]; ++s) {
      const int y = sites_[s];
      const std::uint8_t* column = occupied + static_cast<std::ptrdiff_t>(y) * sx + x;
      for (int z = 0; z < sz; ++z) {
        const std::uint8_t* v = column + z * sxy;
        if (*v == 0) {
          continue;
        }
        const bool free_neighbour = (x > 0 && v[-1] == 0) || (x + 1 < sx && v[1] == 0) ||
                                    (y > 0 && v[-sx] == 0) || (y + 1 < sy && v[sx] == 0) ||
                                    (z > 0 && v[-sxy] == 0) || (z + 1 < sz && v[sxy] == 0);
        if (!free_neighbour) {
          return true;
        }
      }
    }
  }
  return false;
}

void SignedEdt::passZInside(const std::uint8_t* occupied) {
  // Inside transform, first axis (z), in float: binary two-sweep over whole xy slices.
  const std::size_t sxy = static_cast<std::size_t>(size_.x()) * size_.y();
  const int sz = size_.z();
  float* in = in_sq_.data();
  for (std::size_t i = 0; i < sxy; ++i) {
    in[i] = occupied[i] ? kInfinity : 0.0f;
  }
  for (int z = 1; z < sz; ++z) {
    const std::uint8_t* occ = occupied + z * sxy;
    float* n = in + z * sxy;
    const float* np = n - sxy;
    for (std::size_t i = 0; i < sxy; ++i) {
      n[i] = occ[i] ? np[i] + 1.0f : 0.0f;  // kInfinity + 1 == kInfinity in float
    }
  }
  // Backward sweep; layer z + 1 is final once layer z has read it, so square it right away
  // (kInfinity^2 overflows to inf and is brought back to kInfinity).
  auto square = [](float* layer, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) {
      layer[i] = std::min(layer[i] * layer[i], kInfinity);
    }
  };
  for (int z = sz - 2; z >= 0; --z) {
    float* n = in + z * sxy;
    float* nn = n + sxy;
    for (std::size_t i = 0; i < sxy; ++i) {
      n[i] = std::min(n[i], nn[i] + 1.0f);
    }
    square(nn, sxy);
  }
  square(in, sxy);
}

void SignedEdt::envelopeRuns(float* f, int n) {
  // Inside transform: free voxels are zero-valued sites, so the value inside a run of positive
  // entries [a, b] only depends on sites in [a - 1, b + 1] (any farther site is dominated by the
  // zero at a - 1 or b + 1). Cost follows the obstacle volume, not the window. In place: the
  // bounding zeros stay zero.
  Parabola* hull = hull_.data();
  int q = 0;
  while (q < n) {
    if (f[q] == 0.0f) {
      ++q;
      continue;
    }
    const int a = q;
    while (q < n && f[q] != 0.0f) {
      ++q;
    }
    const int lo = a > 0 ? a - 1 : 0;
    const int hi = q < n ? q + 1 : n;  // exclusive
    const int m = buildHull(f + lo, 1, hi - lo, hull);
    if (m > 0) {
      evalHull<true>(hull, m, hi - lo, f + lo, 1);
    }
  }
}

void SignedEdt::passContiguousInside() {
  const int sx = size_.x();
  const std::size_t lines = static_cast<std::size_t>(size_.y()) * size_.z();
  for (std::size_t l = 0; l < lines; ++l) {
    if (row_occupied_[l] != 0) {
      envelopeRuns(in_sq_.data() + l * sx, sx);
    }
  }
}

void SignedEdt::passStridedInside() {
  // y lines that hold an occupied voxel: gathered, transformed over their occupied runs,
  // scattered.
  const int sx = size_.x();
  const int sy = size_.y();
  const int sz = size_.z();
  const std::size_t sxy = static_cast<std::size_t>(sx) * sy;
  float* block = block_.data();
  for (int z = 0; z < sz; ++z) {
    const std::uint8_t* cols = column_occupied_.data() + static_cast<std::size_t>(z) * sx;
    for (int x = 0; x < sx; ++x) {
      if (cols[x] == 0) {
        continue;
      }
      float* column = in_sq_.data() + static_cast<std::size_t>(z) * sxy + x;
      for (int q = 0; q < sy; ++q) {
        block[q] = column[static_cast<std::size_t>(q) * sx];
      }
      envelopeRuns(block, sy);
      for (int q = 0; q < sy; ++q) {
        column[static_cast<std::size_t>(q) * sx] = block[q];
      }
    }
  }
}

void SignedEdt::compute(const std::uint8_t* occupied, double resolution_m, float max_distance_m,
                        const float* layer_bound_m, float* out_m, bool signed_inside) {
  const int sx = size_.x();
  const int sy = size_.y();
  const int sz = size_.z();
  const std::size_t sxy = static_cast<std::size_t>(sx) * sy;

  // Per layer, the squared distance (voxels) from which every value is clamped: values >= keep
  // come out as min(sqrt(keep) * res, ...) >= the clamp, so sites at or beyond it are dropped in
  // the y and x passes (the ground bound makes this a few voxels in the low layers). 1 when the
  // clamp is <= 0 (every value of the layer is the clamp): the occupied voxels themselves
  // (distance 0) are always kept, so squaredDistanceToOccupied() is exactly 0 on them.
  const double max_keep = 1 << 30;
  for (int z = 0; z < sz; ++z) {
    const double bound = layer_bound_m != nullptr ? layer_bound_m[z] : max_distance_m;
    const double upper = std::min<double>(max_distance_m, bound);
    const double u = upper / resolution_m;
    layer_keep_[z] = upper <= 0.0 ? 1 : static_cast<std::int32_t>(std::min(max_keep, u * u + 2.0));
  }

  // Outside transform (distance to the nearest occupied voxel): z columns in small integers, y
  // lines over their sites only (the strided pass is the sparse one), x rows dense and contiguous
  // (vectorised fill).
  if (!column_u8_.empty()) {
    passZColumns<std::uint8_t>(occupied);
  } else {
    passZColumns<std::uint32_t>(occupied);
  }
  if (x_site_count_ == 0) {
    std::fill(out_sq_.begin(), out_sq_.end(), kInfinity);  // no occupied voxel at all
  } else {
    if (!column_u8_.empty()) {
      passYSites<std::uint8_t>();
    } else {
      passYSites<std::uint32_t>();
    }
    passXDense();
  }

  // Inside transform (distance to the nearest free voxel), only if some occupied voxel has no
  // free face neighbour; then only over the x rows and y lines holding an occupied voxel.
  inside_ran_ = signed_inside && hasInteriorVoxel(occupied);
  in_sq_valid_ = inside_ran_;
  if (inside_ran_) {
    for (int z = 0; z < sz; ++z) {
      std::uint8_t* cols = column_occupied_.data() + static_cast<std::size_t>(z) * sx;
      std::fill(cols, cols + sx, std::uint8_t{0});
      for (int y = 0; y < sy; ++y) {
        const std::uint8_t* row =
            occupied + static_cast<std::size_t>(z) * sxy + static_cast<std::size_t>(y) * sx;
        std::uint8_t any = 0;
        for (int x = 0; x < sx; ++x) {
          cols[x] |= row[x];
          any |= row[x];
        }
        row_occupied_[static_cast<std::size_t>(y) + static_cast<std::size_t>(sy) * z] = any;
      }
    }
    passZInside(occupied);
    passContiguousInside();
    passStridedInside();
  }

  // Branch-free combination (vectorises; the library is built with -fno-math-errno):
  // kInfinity maps beyond max_d and is clamped.
  const float res = static_cast<float>(resolution_m);
  const float max_d = max_distance_m;
  for (int z = 0; z < sz; ++z) {
    const float bound = layer_bound_m != nullptr ? layer_bound_m[z] : max_d;
    const float upper = std::min(max_d, bound);
    const std::size_t begin = static_cast<std::size_t>(z) * sxy;
    const float* so = out_sq_.data() + begin;
    float* o = out_m + begin;
    if (!inside_ran_) {
      // Every occupied voxel is on the boundary layer: its value -(1 - 1) * res is 0, which is
      // also sqrt(0) * res of the outside transform there. Values are >= 0, so no lower clamp.
      for (std::size_t i = 0; i < sxy; ++i) {
        o[i] = std::min(std::sqrt(so[i]) * res, upper);
      }
      continue;
    }
    const std::uint8_t* occ = occupied + begin;
    const float* si = in_sq_.data() + begin;
    for (std::size_t i = 0; i < sxy; ++i) {
      const float outside = std::sqrt(so[i]) * res;
      const float inside = (1.0f - std::sqrt(si[i])) * res;
      const float occupied_f = static_cast<float>(occ[i] != 0);  // float compare: vectorises
      const float value = occupied_f > 0.5f ? inside : outside;
      o[i] = std::min(std::max(value, -max_d), upper);
    }
  }
}

}  // namespace trustfly::perception
