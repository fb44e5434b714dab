#include "trustfly/perception/local_mapper.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "trustfly/common/config.hpp"

namespace trustfly::perception {

namespace {

// Log-odds value of a never-observed voxel (outside every clamp range, compared exactly).
constexpr float kUnknown = -1e30f;
constexpr std::uint8_t kCommittedNone = 0;
constexpr std::uint8_t kCommittedFree = 1;
constexpr std::uint8_t kCommittedOccupied = 2;
// Checkpoint shells of the ray bundling (Manhattan voxels from the sensor voxel), outside in,
// terminated by -1. Inside 16 voxels the rays diverge too much within a voxel (the unit test's
// thin ray line loses voxels with a shell at 8).
constexpr int kBundleShells[] = {64, 32, 16, -1};

void validateConfig(const LocalMapper::Config& c) {
  auto fail = [](const std::string& key, const std::string& why) {
    throw ConfigError("perception.local_map." + key + ": " + why);
  };
  if (c.size_x_voxels < 2 || c.size_y_voxels < 2 || c.size_z_voxels < 2) {
    fail("size_x_voxels", "every window dimension must be >= 2 voxels");
  }
  if (c.size_x_voxels > 2048 || c.size_y_voxels > 2048 || c.size_z_voxels > 2048) {
    fail("size_x_voxels", "every window dimension must be <= 2048 voxels (exact EDT)");
  }
  const std::size_t n = static_cast<std::size_t>(c.size_x_voxels) * c.size_y_voxels *
                        static_cast<std::size_t>(c.size_z_voxels);
  if (n > kLocalEsdfCapacityFloats) {
    fail("size_x_voxels", "window of " + std::to_string(n) + " voxels exceeds the LocalEsdf " +
                              "capacity of " + std::to_string(kLocalEsdfCapacityFloats));
  }
  if (!(c.resolution_m > 0.0) || !std::isfinite(c.resolution_m)) {
    fail("resolution_m", "must be > 0");
  }
  if (!(c.max_range_m > c.min_range_m) || c.min_range_m < 0.0) {
    fail("max_range_m", "must exceed min_range_m >= 0");
  }
  if (!(c.log_odds_hit > 0.0)) {
    fail("log_odds_hit", "must be > 0");
  }
  if (!(c.log_odds_miss < 0.0)) {
    fail("log_odds_miss", "must be < 0");
  }
  if (!(c.log_odds_min < c.occupied_threshold_log_odds &&
        c.occupied_threshold_log_odds < c.log_odds_max)) {
    fail("occupied_threshold_log_odds", "must lie strictly inside (log_odds_min, log_odds_max)");
  }
  if (c.unknown_as != "free" && c.unknown_as != "occupied") {
    fail("unknown_as", "must be free or occupied");
  }
  if (!(c.unknown_near_obstacle_m >= 0.0 && c.unknown_near_obstacle_m <= 2.0)) {
    fail("unknown_near_obstacle_m", "must lie in [0, 2] m");
  }
  if (c.non_finite_points != "reject" && c.non_finite_points != "skip") {
    fail("non_finite_points", "must be reject or skip");
  }
  if (!(c.max_distance_m > 0.0)) {
    fail("max_distance_m", "must be > 0");
  }
  if (c.ray_early_stop_voxels < 0) {
    fail("ray_early_stop_voxels", "must be >= 0");
  }
  if (c.max_points < 1) {
    fail("max_points", "must be >= 1");
  }
}

}  // namespace

LocalMapper::LocalMapper(const Config& config) : config_(config), global_(config.resolution_m) {
  validateConfig(config_);
  size_ = Eigen::Vector3i(config_.size_x_voxels, config_.size_y_voxels, config_.size_z_voxels);
  n_ = static_cast<std::size_t>(size_.x()) * size_.y() * static_cast<std::size_t>(size_.z());
  hit_ = static_cast<float>(config_.log_odds_hit);
  miss_ = static_cast<float>(config_.log_odds_miss);
  lo_min_ = static_cast<float>(config_.log_odds_min);
  lo_max_ = static_cast<float>(config_.log_odds_max);
  threshold_ = static_cast<float>(config_.occupied_threshold_log_odds);
  unknown_occupied_ = config_.unknown_as == "occupied";
  skip_non_finite_ = config_.non_finite_points == "skip";

  log_odds_.assign(n_, kUnknown);
  stamp_.assign(n_, std::uint8_t{0});
  ray_start_.assign(n_, std::uint8_t{0});
  dedupe_rays_ = config_.dedupe_rays;
  committed_.assign(n_, kCommittedNone);
  scratch_f_.assign(n_, kUnknown);
  scratch_u8_.assign(n_, kCommittedNone);
  // Kept up to date by integrate() and recenter(), so computeEsdf() reads it as is.
  occupied_.assign(n_, unknown_occupied_ ? 1u : 0u);
  scratch_occ_.assign(n_, 0u);
  layer_bound_m_.assign(size_.z(), 0.0f);
  ray_end_g_.assign(static_cast<std::size_t>(config_.max_points), Eigen::Vector3f::Zero());
  ray_flags_.assign(static_cast<std::size_t>(config_.max_points), 0u);
  edt_.resize(size_);
  if (!unknown_occupied_ && config_.unknown_near_obstacle_m > 0.0) {
    // Ball of radius r voxels as x spans: for each (dy, dz) with dy^2 + dz^2 <= r^2 the dx with
    // dx^2 <= r^2 - dy^2 - dz^2.
    const double r = config_.unknown_near_obstacle_m / config_.resolution_m;
    const int reach = static_cast<int>(std::floor(r + 1e-9));
    for (int dz = -reach; dz <= reach; ++dz) {
      for (int dy = -reach; dy <= reach; ++dy) {
        const double left = r * r + 1e-9 - dy * dy - dz * dz;
        if (left < 0.0) {
          continue;
        }
        near_spans_.push_back(NearSpan{dy, dz, static_cast<int>(std::floor(std::sqrt(left)))});
        near_max_half_width_ = std::max(near_max_half_width_, near_spans_.back().half_width);
      }
    }
    near_dilated_.assign(static_cast<std::size_t>(near_max_half_width_ + 1) * size_.x(), 0u);
  }

  offset_ = Eigen::Vector3i(-size_.x() / 2, -size_.y() / 2,
                            static_cast<int>(std::lround(config_.z_min_m / config_.resolution_m)));
  if (config_.follow_z) {
    offset_.z() = -size_.z() / 2;
  }
  for (int z = 0; z < size_.z(); ++z) {
    layer_bound_m_[z] =
        static_cast<float>((offset_.z() + z + 0.5) * config_.resolution_m - config_.ground_z_m);
  }
}

LocalMapper::~LocalMapper() = default;

Eigen::Vector3d LocalMapper::origin() const {
  return (offset_.cast<double>().array() + 0.5).matrix() * config_.resolution_m;
}

Eigen::Vector3d LocalMapper::voxelCenter(std::size_t i) const {
  const int sx = size_.x();
  const int sy = size_.y();
  const int x = static_cast<int>(i % sx);
  const int y = static_cast<int>((i / sx) % sy);
  const int z = static_cast<int>(i / (static_cast<std::size_t>(sx) * sy));
  return ((offset_ + Eigen::Vector3i(x, y, z)).cast<double>().array() + 0.5).matrix() *
         config_.resolution_m;
}

bool LocalMapper::occupiedForEsdf(std::size_t i) const {
  const float l = log_odds_[i];
  return l == kUnknown ? unknown_occupied_ : l > threshold_;
}

int LocalMapper::voxelState(int x, int y, int z) const {
  if (x < 0 || y < 0 || z < 0 || x >= size_.x() || y >= size_.y() || z >= size_.z()) {
    return -1;
  }
  const float l = log_odds_[index(x, y, z)];
  if (l == kUnknown) {
    return -1;
  }
  return l > threshold_ ? 1 : 0;
}

int LocalMapper::stateAt(const Eigen::Vector3d& p_W) const {
  if (!p_W.allFinite()) {
    return -1;
  }
  const Eigen::Vector3d u = p_W / config_.resolution_m - offset_.cast<double>();
  return voxelState(static_cast<int>(std::floor(u.x())), static_cast<int>(std::floor(u.y())),
                    static_cast<int>(std::floor(u.z())));
}

bool LocalMapper::integrate(const PointCloudInput& cloud, std::string* error) {
  auto reject = [error](std::uint64_t* counter, const char* why) {
    ++*counter;
    if (error != nullptr) {
      *error = why;
    }
    return false;
  };
  if ((cloud.points_xyz == nullptr && cloud.num_points > 0) || cloud.point_stride_floats < 3) {
    return reject(&stats_.clouds_rejected_malformed, "malformed cloud: no data or stride < 3");
  }
  if (cloud.num_points > static_cast<std::size_t>(config_.max_points)) {
    return reject(&stats_.clouds_rejected_oversize, "cloud exceeds max_points");
  }
  if (!std::isfinite(cloud.stamp_s) || !cloud.sensor_origin_W.allFinite()) {
    return reject(&stats_.clouds_rejected_malformed, "non-finite stamp or sensor origin");
  }
  if (cloud.stamp_s < stats_.last_stamp_s) {
    return reject(&stats_.clouds_dropped_out_of_order,
                  "cloud older than the last integrated one (dropped)");
  }
  const std::size_t stride = cloud.point_stride_floats;
  std::size_t non_finite = 0;
  for (std::size_t k = 0; k < cloud.num_points; ++k) {
    const float* p = cloud.points_xyz + k * stride;
    non_finite += !(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]));
  }
  if (non_finite > 0 && !skip_non_finite_) {
    return reject(&stats_.clouds_rejected_malformed, "cloud contains non-finite points");
  }
  stats_.points_non_finite_skipped += non_finite;

  // Stamps: one update per voxel per cloud, hits before misses (a grazing ray never erodes a
  // voxel that another ray of the same cloud hit).
  // One byte per voxel keeps the array the rays walk through cache-sized (512 KiB for the
  // default window); it wraps every 127 clouds with a cheap reset.
  if (frame_ >= 127u) {
    std::fill(stamp_.begin(), stamp_.end(), std::uint8_t{0});
    std::fill(ray_start_.begin(), ray_start_.end(), std::uint8_t{0});
    frame_ = 0;
  }
  ++frame_;
  const std::uint8_t hit_stamp = static_cast<std::uint8_t>(2u * frame_ + 1u);

  const float inv_res = static_cast<float>(1.0 / config_.resolution_m);
  const Eigen::Vector3f offset_f = offset_.cast<float>();
  const Eigen::Vector3f origin_W = cloud.sensor_origin_W.cast<float>();
  const Eigen::Vector3f origin_g = origin_W * inv_res - offset_f;
  const float max_range = static_cast<float>(config_.max_range_m);
  const float min_range = static_cast<float>(config_.min_range_m);
  const float ground_hit_z =
      static_cast<float>(config_.ground_z_m + config_.ground_hit_tolerance_m);

  for (std::size_t k = 0; k < cloud.num_points; ++k) {
    ray_flags_[k] = 0;
    const float* p = cloud.points_xyz + k * stride;
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) {
      continue;
    }
    Eigen::Vector3f end_W(p[0], p[1], p[2]);
    const Eigen::Vector3f ray = end_W - origin_W;
    const float range = ray.norm();
    if (range < min_range) {
      continue;
    }
    bool hit = true;
    if (range > max_range) {
      end_W = origin_W + ray * (max_range / range);
      hit = false;
    } else if (end_W.z() <= ground_hit_z) {
      hit = false;  // the ground is analytic; its returns only clear space
    }
    const Eigen::Vector3f end_g = end_W * inv_res - offset_f;
    ray_end_g_[k] = end_g;
    ray_flags_[k] = 2;
    if (hit) {
      const int x = static_cast<int>(std::floor(end_g.x()));
      const int y = static_cast<int>(std::floor(end_g.y()));
      const int z = static_cast<int>(std::floor(end_g.z()));
      if (x >= 0 && y >= 0 && z >= 0 && x < size_.x() && y < size_.y() && z < size_.z()) {
        const std::size_t i = index(x, y, z);
        if (stamp_[i] == hit_stamp) {
          // Another ray already ended in this voxel: (nearly) the same traversal.
          ray_flags_[k] = dedupe_rays_ ? 0 : 1;
          continue;
        }
        stamp_[i] = hit_stamp;
        const float l = log_odds_[i] == kUnknown ? 0.0f : log_odds_[i];
        log_odds_[i] = std::min(l + hit_, lo_max_);
        occupied_[i] = static_cast<std::uint8_t>(log_odds_[i] > threshold_);
        ++stats_.voxel_visits;
        ray_flags_[k] = 1;
      }
    }
    ++stats_.points_integrated;
  }
  for (std::size_t k = 0; k < cloud.num_points; ++k) {
    if (ray_flags_[k] != 0) {
      castRay(ray_end_g_[k], origin_g);
    }
  }
  stats_.last_stamp_s = cloud.stamp_s;
  ++stats_.clouds_integrated;
  if (config_.global_map.enabled) {
    syncGlobal(config_.global_map.max_writes_per_cloud, config_.global_map.sweep_voxels_per_cloud);
  }
  return true;
}

void LocalMapper::castRay(const Eigen::Vector3f& from_g, const Eigen::Vector3f& to_g) {
  // Amanatides & Woo voxel traversal from the ray's end towards the sensor, clipped to the
  // window box [0, size) in grid units. The number of steps is exactly the Manhattan distance
  // between the first and last voxel, so the loop is bounded whatever rounding does.
  const Eigen::Vector3f dir = to_g - from_g;
  float t0 = 0.0f;
  float t1 = 1.0f;
  for (int a = 0; a < 3; ++a) {
    const float hi = static_cast<float>(size_[a]);
    if (std::abs(dir[a]) < 1e-12f) {
      if (from_g[a] < 0.0f || from_g[a] >= hi) {
        return;
      }
      continue;
    }
    float ta = (0.0f - from_g[a]) / dir[a];
    float tb = (hi - from_g[a]) / dir[a];
    if (ta > tb) {
      std::swap(ta, tb);
    }
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 > t1) {
    return;
  }
  // The sensor (to_g) lies inside the window: every ray ends in the same voxel, so the Manhattan
  // distance left to it is a property of the voxel alone (used by the bundling below).
  const bool ends_at_sensor = t1 >= 1.0f;
  const Eigen::Vector3f a = from_g + t0 * dir;
  const Eigen::Vector3f b = from_g + t1 * dir;
  const std::ptrdiff_t sx = size_.x();
  const std::ptrdiff_t sxy = sx * size_.y();
  const std::ptrdiff_t stride[3] = {1, sx, sxy};
  std::ptrdiff_t index_step[3];
  int remaining[3];
  float t_max[3];
  float t_delta[3];
  std::ptrdiff_t i = 0;
  for (int k = 0; k < 3; ++k) {
    const int v = std::clamp(static_cast<int>(std::floor(a[k])), 0, size_[k] - 1);
    const int e = std::clamp(static_cast<int>(std::floor(b[k])), 0, size_[k] - 1);
    i += v * stride[k];
    index_step[k] = e > v ? stride[k] : -stride[k];
    remaining[k] = std::abs(e - v);
    // An axis without steps left never wins the min below (t_max = inf).
    if (remaining[k] == 0 || std::abs(dir[k]) < 1e-12f) {
      t_max[k] = std::numeric_limits<float>::infinity();
      t_delta[k] = 0.0f;
    } else {
      const float boundary = static_cast<float>(v + (e > v ? 1 : 0));
      t_max[k] = (boundary - from_g[k]) / dir[k];
      t_delta[k] = 1.0f / std::abs(dir[k]);
    }
  }
  // Rays whose window-clipped far end falls in the voxel another ray of this cloud started from
  // are cast once: they are nearly parallel and closer than a voxel, so they cross the same voxels
  // (the same rule as for rays ending in one hit voxel). Mostly saves long no-return rays.
  if (dedupe_rays_) {
    const std::uint8_t start_stamp = static_cast<std::uint8_t>(frame_);
    if (ray_start_[static_cast<std::size_t>(i)] == start_stamp) {
      ++stats_.rays_deduplicated;
      return;
    }
    ray_start_[static_cast<std::size_t>(i)] = start_stamp;
  }
  ++stats_.rays_cast;
  const std::uint8_t miss_stamp = static_cast<std::uint8_t>(2u * frame_);
  const std::uint8_t hit_stamp = static_cast<std::uint8_t>(miss_stamp + 1u);
  const int early_stop = config_.ray_early_stop_voxels;
  int already_cleared = 0;
  std::uint8_t* stamp = stamp_.data();
  float* log_odds = log_odds_.data();
  const float miss = miss_;
  const float lo_min = lo_min_;
  std::uint64_t visits = 0;
  // Per-axis state in scalars (registers), updated branch-free: keeping it in small arrays
  // indexed by the chosen axis made every step wait on store-to-load forwarding.
  constexpr float kInf = std::numeric_limits<float>::infinity();
  float tx = t_max[0], ty = t_max[1], tz = t_max[2];
  const float dx = t_delta[0], dy = t_delta[1], dz = t_delta[2];
  int rx = remaining[0], ry = remaining[1], rz = remaining[2];
  const std::ptrdiff_t sx_step = index_step[0], sy_step = index_step[1], sz_step = index_step[2];
  int steps = rx + ry + rz;
  // Ray bundling near the sensor (with dedupe_rays): rays converge there, so the same voxels are
  // crossed again and again. At the checkpoint shells 64, 32, 16 and 8 voxels (Manhattan) from the
  // sensor voxel a ray stops when another ray of this cloud already continued from (or started
  // in) the same voxel: from one voxel to the same sensor voxel both cross (nearly) the same
  // voxels, the rule dedupe_rays applies to ray ends. Measured in the bench: -40 % voxel steps,
  // < 0.5 % of the exactly observed voxels left unknown (never wrongly free or occupied).
  std::uint8_t* ray_start = ray_start_.data();
  const std::uint8_t start_stamp = static_cast<std::uint8_t>(frame_);
  const int* shell = kBundleShells;
  if (dedupe_rays_ && ends_at_sensor) {
    while (*shell >= steps) {
      ++shell;  // the first checkpoint lies strictly inside the ray
    }
  } else {
    while (*shell != -1) {
      ++shell;
    }
  }
  int next_check = *shell;
  std::uint8_t* occupied = occupied_.data();
  const float threshold = threshold_;
  const bool unknown_occupied = unknown_occupied_;
  while (true) {
    if (steps == next_check) {
      if (ray_start[i] == start_stamp) {
        ++stats_.rays_bundled;
        break;
      }
      ray_start[i] = start_stamp;
      next_check = *++shell;
    }
    const std::uint8_t s = stamp[i];
    if (s == miss_stamp) {
      if (early_stop > 0 && ++already_cleared >= early_stop) {
        break;
      }
    } else if (s != hit_stamp) {
      already_cleared = 0;
      stamp[i] = miss_stamp;
      const float l = log_odds[i];
      const bool known = l != kUnknown;
      const float updated = std::max((known ? l : 0.0f) + miss, lo_min);
      log_odds[i] = updated;
      // The ESDF byte is written only when it changes (its old value follows from l): most misses
      // keep a free voxel free, and skipping the store saves a cache-line fetch of occupied_.
      const bool was_occupied = known ? l > threshold : unknown_occupied;
      const bool now_occupied = updated > threshold;
      if (now_occupied != was_occupied) {
        occupied[i] = static_cast<std::uint8_t>(now_occupied);
      }
      ++visits;
    }
    if (steps-- == 0) {
      break;
    }
    // Next axis: the earliest boundary crossing among the axes that still have steps left
    // (an exhausted axis has t = inf).
    const int ax = (tx <= ty) & (tx <= tz);
    const int ay = (1 - ax) & (ty <= tz);
    const int az = 1 - ax - ay;
    i += ax * sx_step + ay * sy_step + az * sz_step;
    rx -= ax;
    ry -= ay;
    rz -= az;
    tx = ax ? (rx == 0 ? kInf : tx + dx) : tx;
    ty = ay ? (ry == 0 ? kInf : ty + dy) : ty;
    tz = az ? (rz == 0 ? kInf : tz + dz) : tz;
  }
  stats_.voxel_visits += visits;
}

bool LocalMapper::recenter(const Eigen::Vector3d& vehicle_W) {
  if (!vehicle_W.allFinite()) {
    return false;
  }
  const double res = config_.resolution_m;
  Eigen::Vector3i target = offset_;
  target.x() = static_cast<int>(std::floor(vehicle_W.x() / res)) - size_.x() / 2;
  target.y() = static_cast<int>(std::floor(vehicle_W.y() / res)) - size_.y() / 2;
  if (config_.follow_z) {
    target.z() = static_cast<int>(std::floor(vehicle_W.z() / res)) - size_.z() / 2;
  }
  if (target == offset_) {
    return false;
  }
  const Eigen::Vector3i shift = target - offset_;  // new index + shift = old index
  const int sx = size_.x();
  const int sy = size_.y();
  const int sz = size_.z();

  // Voxels leaving the window hand their last change to the global map first.
  if (config_.global_map.enabled) {
    for (int z = 0; z < sz; ++z) {
      for (int y = 0; y < sy; ++y) {
        const bool row_stays =
            z - shift.z() >= 0 && z - shift.z() < sz && y - shift.y() >= 0 && y - shift.y() < sy;
        // Old x indices that stay are [shift.x(), sx + shift.x()) clipped to the window.
        const int keep_lo = row_stays ? std::clamp(shift.x(), 0, sx) : sx;
        const int keep_hi = row_stays ? std::clamp(sx + shift.x(), 0, sx) : sx;
        for (int x = 0; x < keep_lo; ++x) {
          commitVoxel(index(x, y, z));
        }
        for (int x = keep_hi; x < sx; ++x) {
          commitVoxel(index(x, y, z));
        }
      }
    }
  }

  // Copy the overlap row by row (x contiguous) into the scratch buffers, then swap.
  const std::uint8_t unknown_occ = unknown_occupied_ ? 1u : 0u;
  const int x_lo = std::max(0, -shift.x());
  const int x_hi = std::min(sx, sx - shift.x());  // exclusive, in new indices
  for (int z = 0; z < sz; ++z) {
    const int oz = z + shift.z();
    for (int y = 0; y < sy; ++y) {
      const int oy = y + shift.y();
      float* dst_f = scratch_f_.data() + index(0, y, z);
      std::uint8_t* dst_u = scratch_u8_.data() + index(0, y, z);
      std::uint8_t* dst_o = scratch_occ_.data() + index(0, y, z);
      if (oz < 0 || oz >= sz || oy < 0 || oy >= sy || x_lo >= x_hi) {
        std::fill(dst_f, dst_f + sx, kUnknown);
        std::fill(dst_u, dst_u + sx, kCommittedNone);
        std::fill(dst_o, dst_o + sx, unknown_occ);
        continue;
      }
      const std::size_t src = index(x_lo + shift.x(), oy, oz);
      const std::size_t len = static_cast<std::size_t>(x_hi - x_lo);
      std::fill(dst_f, dst_f + x_lo, kUnknown);
      std::fill(dst_u, dst_u + x_lo, kCommittedNone);
      std::fill(dst_o, dst_o + x_lo, unknown_occ);
      std::copy(log_odds_.data() + src, log_odds_.data() + src + len, dst_f + x_lo);
      std::copy(committed_.data() + src, committed_.data() + src + len, dst_u + x_lo);
      std::copy(occupied_.data() + src, occupied_.data() + src + len, dst_o + x_lo);
      std::fill(dst_f + x_hi, dst_f + sx, kUnknown);
      std::fill(dst_u + x_hi, dst_u + sx, kCommittedNone);
      std::fill(dst_o + x_hi, dst_o + sx, unknown_occ);
    }
  }
  log_odds_.swap(scratch_f_);
  committed_.swap(scratch_u8_);
  occupied_.swap(scratch_occ_);
  offset_ = target;
  for (int z = 0; z < sz; ++z) {
    layer_bound_m_[z] = static_cast<float>((offset_.z() + z + 0.5) * res - config_.ground_z_m);
  }
  ++stats_.window_shifts;
  return true;
}

bool LocalMapper::computeEsdf(float* out_m, std::size_t capacity) {
  if (out_m == nullptr || capacity < n_) {
    return false;
  }
  // occupied_ is kept up to date by integrate() and recenter() (no 0.5 M-voxel conversion here).
  const std::uint8_t* occupied = occupied_.data();
  if (!near_spans_.empty()) {
    stats_.shadow_voxels_last = markUnknownNearObstacles();
    occupied = scratch_occ_.data();
  }
  // With the shadow the obstacles are several voxels thick; their inside (the signed part) would
  // cost ~3.5 ms more per dense-forest ESDF for voxels no plan may enter, so they read 0.
  edt_.compute(occupied, config_.resolution_m, static_cast<float>(config_.max_distance_m),
               config_.ground_as_obstacle ? layer_bound_m_.data() : nullptr, out_m,
               near_spans_.empty());
  ++stats_.esdf_computations;
  return true;
}

std::uint64_t LocalMapper::markUnknownNearObstacles() {
  // scratch_occ_ is free between recenter() calls (recenter rewrites all of it before the swap).
  // The ball is a set of x spans, one per (dy, dz). Each row holding an occupied voxel is dilated
  // along x once per half width (w: the OR of w + 1 ... neighbours, built from w - 1), and the
  // dilation of each span's width is ORed into the span's target row: whole-row byte loops that
  // vectorise, in work per occupied row and span. Then the marks are kept where the voxel is
  // unknown.
  const int sx = size_.x();
  const int sy = size_.y();
  const int sz = size_.z();
  const std::size_t row_bytes = static_cast<std::size_t>(sx);
  std::uint8_t* marks = scratch_occ_.data();
  std::fill(scratch_occ_.begin(), scratch_occ_.end(), std::uint8_t{0});
  for (int z = 0; z < sz; ++z) {
    for (int y = 0; y < sy; ++y) {
      const std::uint8_t* row = occupied_.data() + index(0, y, z);
      std::uint8_t any = 0;
      for (int x = 0; x < sx; ++x) {
        any |= row[x];
      }
      if (any == 0u) {
        continue;
      }
      std::copy(row, row + sx, near_dilated_.begin());
      for (int w = 1; w <= near_max_half_width_; ++w) {
        const std::uint8_t* prev = near_dilated_.data() + (w - 1) * row_bytes;
        std::uint8_t* cur = near_dilated_.data() + w * row_bytes;
        cur[0] = prev[0] | (sx > 1 ? prev[1] : 0u);
        for (int x = 1; x + 1 < sx; ++x) {
          cur[x] = prev[x - 1] | prev[x] | prev[x + 1];
        }
        if (sx > 1) {
          cur[sx - 1] = prev[sx - 2] | prev[sx - 1];
        }
      }
      for (const NearSpan& span : near_spans_) {
        const int ny = y + span.dy;
        const int nz = z + span.dz;
        if (ny < 0 || nz < 0 || ny >= sy || nz >= sz) {
          continue;
        }
        const std::uint8_t* src = near_dilated_.data() + span.half_width * row_bytes;
        std::uint8_t* dst = marks + index(0, ny, nz);
        for (int x = 0; x < sx; ++x) {
          dst[x] |= src[x];
        }
      }
    }
  }
  std::uint64_t added = 0;
  const std::uint8_t* occupied = occupied_.data();
  const float* log_odds = log_odds_.data();
  const std::size_t n = n_;  // a local bound: the byte stores could alias the member
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t shadow = marks[i] & static_cast<std::uint8_t>(log_odds[i] == kUnknown) &
                                static_cast<std::uint8_t>(occupied[i] == 0u);
    added += shadow;
    marks[i] = occupied[i] | shadow;
  }
  return added;
}

void LocalMapper::occupiedVoxels(std::vector<Eigen::Vector3f>* out) const {
  out->clear();
  for (std::size_t i = 0; i < n_; ++i) {
    const float l = log_odds_[i];
    if (l != kUnknown && l > threshold_) {
      out->push_back(voxelCenter(i).cast<float>());
    }
  }
}

int LocalMapper::commitVoxel(std::size_t i) {
  const float l = log_odds_[i];
  if (l == kUnknown) {
    return 0;
  }
  const std::uint8_t want = l > threshold_ ? kCommittedOccupied : kCommittedFree;
  const std::uint8_t have = committed_[i];
  if (want == have) {
    return 0;
  }
  const GlobalMap::Config& g = config_.global_map;
  committed_[i] = want;
  if (want == kCommittedOccupied) {
    global_.setOccupied(voxelCenter(i), static_cast<float>(g.occupied_log_odds));
    ++stats_.octomap_writes;
    return 1;
  }
  if (have == kCommittedOccupied || g.store_free_space) {
    global_.setFree(voxelCenter(i), static_cast<float>(g.free_log_odds));
    ++stats_.octomap_writes;
    return 1;
  }
  // First observation of this voxel free in this window visit: clear it globally only if an
  // earlier visit left it occupied (a search, cheaper than a write).
  if (global_.query(voxelCenter(i)) == 1) {
    global_.setFree(voxelCenter(i), static_cast<float>(g.free_log_odds));
    ++stats_.octomap_writes;
  }
  return 1;
}

void LocalMapper::syncGlobal(int max_writes, int max_voxels) {
  // The test of commitVoxel() inline (no call for the voxels whose state is committed already,
  // i.e. almost all of them); same voxels, same order, same work count.
  int work = 0;
  const float* log_odds = log_odds_.data();
  const std::uint8_t* committed = committed_.data();
  const float threshold = threshold_;
  for (int k = 0; k < max_voxels && work < max_writes; ++k) {
    const std::size_t i = sweep_cursor_;
    const float l = log_odds[i];
    if (l != kUnknown && (l > threshold ? kCommittedOccupied : kCommittedFree) != committed[i]) {
      work += commitVoxel(i);
    }
    if (++sweep_cursor_ >= n_) {
      sweep_cursor_ = 0;
    }
  }
}

bool LocalMapper::saveOctomap(const std::string& path, std::string* error) {
  for (std::size_t i = 0; i < n_; ++i) {
    commitVoxel(i);
  }
  return global_.save(path, error);
}

}  // namespace trustfly::perception
