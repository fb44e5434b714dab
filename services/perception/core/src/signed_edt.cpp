#include "trustfly/perception/signed_edt.hpp"

#include <algorithm>
#include <cmath>

namespace trustfly::perception {

SignedEdt::SignedEdt(const Eigen::Vector3i& size) { resize(size); }

void SignedEdt::resize(const Eigen::Vector3i& size) {
  size_ = size.cwiseMax(1);
  n_ = static_cast<std::size_t>(size_.x()) * size_.y() * size_.z();
  out_sq_.assign(n_, kInfinity);
  in_sq_.assign(n_, kInfinity);
  const int longest = size_.maxCoeff();
  row_occupied_.assign(static_cast<std::size_t>(size_.y()) * size_.z(), 0u);
  column_occupied_.assign(static_cast<std::size_t>(size_.x()) * size_.z(), 0u);
  block_.assign(static_cast<std::size_t>(kBlock) * longest, 0.0f);
  hull_v_.assign(longest, 0);
  hull_h_.assign(longest, 0);
  hull_g_.assign(longest, 0);
}

namespace {

// True when the line is all kInfinity or all zero (each is its own transform). Exits at the first
// entry that decides it: lines that need the envelope are found after one or two entries.
bool isConstantLine(const float* line, int n) {
  const float first = line[0];
  if (first != 0.0f && first < SignedEdt::kInfinity) {
    return false;
  }
  for (int q = 1; q < n; ++q) {
    if (line[q] != first) {
      return false;
    }
  }
  return true;
}

}  // namespace

void SignedEdt::passZBinary(const std::uint8_t* occupied) {
  // First axis (z): the exact 1-D binary distance by a forward and a backward sweep over whole
  // xy slices, so every step is a contiguous, vectorisable loop (no strided line gathers).
  const std::size_t sxy = static_cast<std::size_t>(size_.x()) * size_.y();
  const int sz = size_.z();
  float* out = out_sq_.data();
  float* in = in_sq_.data();
  for (std::size_t i = 0; i < sxy; ++i) {
    out[i] = occupied[i] ? 0.0f : kInfinity;
    in[i] = occupied[i] ? kInfinity : 0.0f;
  }
  for (int z = 1; z < sz; ++z) {
    const std::uint8_t* occ = occupied + z * sxy;
    float* o = out + z * sxy;
    float* n = in + z * sxy;
    const float* op = o - sxy;
    const float* np = n - sxy;
    for (std::size_t i = 0; i < sxy; ++i) {
      o[i] = occ[i] ? 0.0f : op[i] + 1.0f;  // kInfinity + 1 == kInfinity in float
      n[i] = occ[i] ? np[i] + 1.0f : 0.0f;
    }
  }
  // Backward sweep; layer z + 1 is final once layer z has read it, so square it right away
  // (kInfinity^2 overflows to inf and is brought back to kInfinity).
  auto square = [](float* layer_out, float* layer_in, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) {
      layer_out[i] = std::min(layer_out[i] * layer_out[i], kInfinity);
      layer_in[i] = std::min(layer_in[i] * layer_in[i], kInfinity);
    }
  };
  for (int z = sz - 2; z >= 0; --z) {
    float* o = out + z * sxy;
    float* n = in + z * sxy;
    float* on = o + sxy;
    float* nn = n + sxy;
    for (std::size_t i = 0; i < sxy; ++i) {
      o[i] = std::min(o[i], on[i] + 1.0f);
      n[i] = std::min(n[i], nn[i] + 1.0f);
    }
    square(on, nn, sxy);
  }
  square(out, in, sxy);
}

void SignedEdt::passContiguous(std::vector<float>* grid, bool inside) {
  // x lines are contiguous: transform each in place.
  const int sx = size_.x();
  const std::size_t lines = static_cast<std::size_t>(size_.y()) * size_.z();
  for (std::size_t l = 0; l < lines; ++l) {
    if (inside && row_occupied_[l] == 0) {
      continue;  // no occupied voxel: the inside line is all zero, its own transform
    }
    float* line = grid->data() + l * sx;
    if (isConstantLine(line, sx)) {
      continue;  // constant-infinite and all-zero lines are their own transform
    }
    if (inside) {
      envelopeRuns(line, sx, line);
    } else {
      envelope1d(line, sx, line);
    }
  }
}

void SignedEdt::envelope1d(const float* f, int n, float* d) {
  // Felzenszwalb-Huttenlocher lower envelope of the parabolas (q - p)^2 + f[p]; sites with an
  // infinite f are not parabolas and are skipped. Every finite f is an integer (a sum of squared
  // voxel offsets), so the envelope runs in exact integer arithmetic and division-free: the top
  // parabola k is popped when the new one q meets parabola k - 1 no later than k does
  // (s(k-1, q) <= s(k-1, k), cross-multiplied), and the evaluation advances to the next hull
  // parabola while it is no higher at q. No breakpoint array, no division on the dependency chain
  // of the pops. The hull holds apex v, offset h = f[v] + v^2 and f[v]; f is read completely before
  // d is written, so d may alias f (the passes transform in place).
  std::int64_t* v = hull_v_.data();
  std::int64_t* h = hull_h_.data();
  std::int64_t* g = hull_g_.data();
  int k = -1;
  for (int q = 0; q < n; ++q) {
    const float fq = f[q];
    if (fq >= kInfinity) {
      continue;
    }
    const std::int64_t qi = q;
    const std::int64_t gq = static_cast<std::int64_t>(fq);
    const std::int64_t hq = gq + qi * qi;
    while (k > 0 && (hq - h[k - 1]) * (v[k] - v[k - 1]) <= (h[k] - h[k - 1]) * (qi - v[k - 1])) {
      --k;
    }
    ++k;
    v[k] = qi;
    h[k] = hq;
    g[k] = gq;
  }
  if (k < 0) {
    std::fill(d, d + n, kInfinity);
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    const std::int64_t qi = q;
    // Parabola j + 1 is no higher at q: h[j+1] - h[j] <= 2 q (v[j+1] - v[j]).
    while (j < k && h[j + 1] - h[j] <= 2 * qi * (v[j + 1] - v[j])) {
      ++j;
    }
    const std::int64_t dq = qi - v[j];
    d[q] = static_cast<float>(dq * dq + g[j]);
  }
}

void SignedEdt::envelopeRuns(const float* f, int n, float* d) {
  // Inside transform: free voxels are zero-valued sites, so the value inside a run of positive
  // entries [a, b] only depends on sites in [a - 1, b + 1] (any farther site is dominated by the
  // zero at a - 1 or b + 1). Cost follows the obstacle volume, not the window.
  int q = 0;
  while (q < n) {
    if (f[q] == 0.0f) {
      d[q] = 0.0f;
      ++q;
      continue;
    }
    const int a = q;
    while (q < n && f[q] != 0.0f) {
      ++q;
    }
    const int lo = a > 0 ? a - 1 : 0;
    const int hi = q < n ? q + 1 : n;  // exclusive
    envelope1d(f + lo, hi - lo, d + lo);
  }
}

void SignedEdt::passStrided(std::vector<float>* grid, int length, std::size_t stride,
                            int outer_count, std::size_t outer_stride, int inner_count,
                            bool inside) {
  // Lines along a strided axis, kBlock neighbouring lines at a time: the block is gathered and
  // scattered one contiguous row segment (one cache line) per position instead of one float per
  // line, and transformed from an L1-resident buffer.
  float* g = grid->data();
  float* block = block_.data();
  for (int o = 0; o < outer_count; ++o) {
    for (int i0 = 0; i0 < inner_count; i0 += kBlock) {
      const int width = std::min(kBlock, inner_count - i0);
      if (inside) {
        // Inside values are non-zero only at occupied voxels, so only the lines holding one are
        // transformed (known from the occupancy, without gathering the block): each is gathered,
        // transformed over its occupied runs and scattered on its own.
        const std::uint8_t* cols =
            column_occupied_.data() + static_cast<std::size_t>(o) * inner_count + i0;
        for (int b = 0; b < width; ++b) {
          if (cols[b] == 0) {
            continue;
          }
          float* column =
              g + static_cast<std::size_t>(o) * outer_stride + static_cast<std::size_t>(i0 + b);
          for (int q = 0; q < length; ++q) {
            block[q] = column[static_cast<std::size_t>(q) * stride];
          }
          envelopeRuns(block, length, block);
          for (int q = 0; q < length; ++q) {
            column[static_cast<std::size_t>(q) * stride] = block[q];
          }
        }
        continue;
      }
      float* base = g + static_cast<std::size_t>(o) * outer_stride + static_cast<std::size_t>(i0);
      for (int q = 0; q < length; ++q) {
        const float* row = base + static_cast<std::size_t>(q) * stride;
        for (int b = 0; b < width; ++b) {
          block[b * length + q] = row[b];
        }
      }
      bool changed = false;
      for (int b = 0; b < width; ++b) {
        float* line = block + b * length;
        if (isConstantLine(line, length)) {
          continue;  // constant-infinite and all-zero lines are their own transform
        }
        envelope1d(line, length, line);
        changed = true;
      }
      if (!changed) {
        continue;
      }
      for (int q = 0; q < length; ++q) {
        float* row = base + static_cast<std::size_t>(q) * stride;
        for (int b = 0; b < width; ++b) {
          row[b] = block[b * length + q];
        }
      }
    }
  }
}

void SignedEdt::compute(const std::uint8_t* occupied, double resolution_m, float max_distance_m,
                        const float* layer_bound_m, float* out_m) {
  const int sx = size_.x();
  const int sy = size_.y();
  const int sz = size_.z();
  const std::size_t sxy = static_cast<std::size_t>(sx) * sy;
  // Pass order z (binary, slice-vectorised), x (contiguous lines), y (strided lines): the one
  // strided pass has the short 512-byte stride.
  // Which x rows (y, z) and which (x, z) lines along y hold an occupied voxel: the inside
  // transform skips the rest (vectorised OR over the occupancy bytes, 1/4 of a float sweep).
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
  passZBinary(occupied);
  passContiguous(&out_sq_, false);
  passContiguous(&in_sq_, true);
  // y pass: lines along y for every (x, z); x innermost keeps neighbouring lines in cache.
  passStrided(&out_sq_, sy, sx, sz, sxy, sx, false);
  passStrided(&in_sq_, sy, sx, sz, sxy, sx, true);

  // Branch-free combination (vectorises; the library is built with -fno-math-errno):
  // kInfinity maps beyond max_d and is clamped.
  const float res = static_cast<float>(resolution_m);
  const float max_d = max_distance_m;
  for (int z = 0; z < sz; ++z) {
    const float bound = layer_bound_m != nullptr ? layer_bound_m[z] : max_d;
    const float upper = std::min(max_d, bound);
    const std::size_t begin = static_cast<std::size_t>(z) * sxy;
    const std::uint8_t* occ = occupied + begin;
    const float* so = out_sq_.data() + begin;
    const float* si = in_sq_.data() + begin;
    float* o = out_m + begin;
    for (std::size_t i = 0; i < sxy; ++i) {
      const float outside = std::sqrt(so[i]) * res;
      const float inside = (1.0f - std::sqrt(si[i])) * res;
      const float occupied_f = static_cast<float>(occ[i]);  // float compare: vectorises
      const float value = occupied_f > 0.5f ? inside : outside;
      o[i] = std::min(std::max(value, -max_d), upper);
    }
  }
}

}  // namespace trustfly::perception
