#include "trustfly/simulator/depth_sensor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace trustfly::simulator {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

double wrapPi(double a) {
  while (a > kPi) a -= 2.0 * kPi;
  while (a < -kPi) a += 2.0 * kPi;
  return a;
}
}  // namespace

bool intersectTree(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Tree& tree,
                   double max_t, double* t) {
  const double ox = o.x() - tree.x_m;
  const double oy = o.y() - tree.y_m;
  const double c = ox * ox + oy * oy - tree.radius_m * tree.radius_m;
  const bool origin_in_disc = c <= 0.0;
  if (origin_in_disc && o.z() >= 0.0 && o.z() <= tree.height_m) {
    return false;  // inside the trunk: the collision checker reports that
  }
  double best = max_t;
  bool found = false;
  // Side: |o_xy + t d_xy|^2 = r^2, entry root only (the origin is outside the disc).
  const double a = d.x() * d.x() + d.y() * d.y();
  if (!origin_in_disc && a > 1e-15) {
    const double b = ox * d.x() + oy * d.y();  // half of the linear coefficient
    const double disc = b * b - a * c;
    if (disc >= 0.0 && b < 0.0) {
      // Numerically stable entry root: t = c / (-b + sqrt(disc)) = (-b - sqrt(disc)) / a.
      const double t_side = c / (-b + std::sqrt(disc));
      const double z = o.z() + t_side * d.z();
      if (t_side > 0.0 && t_side <= best && z >= 0.0 && z <= tree.height_m) {
        best = t_side;
        found = true;
      }
    }
  }
  // Top cap, reached from above.
  if (o.z() > tree.height_m && d.z() < 0.0) {
    const double t_cap = (tree.height_m - o.z()) / d.z();
    const double px = ox + t_cap * d.x();
    const double py = oy + t_cap * d.y();
    if (t_cap > 0.0 && t_cap <= best && px * px + py * py <= tree.radius_m * tree.radius_m) {
      best = t_cap;
      found = true;
    }
  }
  if (found) *t = best;
  return found;
}

bool intersectGround(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_t, double* t) {
  if (d.z() >= 0.0 || o.z() <= 0.0) return false;
  const double t_ground = -o.z() / d.z();
  if (t_ground > max_t) return false;
  *t = t_ground;
  return true;
}

DepthSensor::DepthSensor(const DepthSensorConfig& config)
    : config_(config), noise_(config.noise_seed) {
  if (config.width_px <= 0 || config.height_px <= 0) {
    throw std::invalid_argument("DepthSensor: resolution must be positive");
  }
  if (!(config.horizontal_fov_deg > 0.0 && config.horizontal_fov_deg < 180.0) ||
      !(config.vertical_fov_deg > 0.0 && config.vertical_fov_deg < 180.0)) {
    throw std::invalid_argument("DepthSensor: field of view must lie in (0, 180) deg");
  }
  if (!(config.max_range_m > 0.0)) {
    throw std::invalid_argument("DepthSensor: max_range_m must be positive");
  }
  const double half_w = 0.5 * config.width_px;
  const double half_h = 0.5 * config.height_px;
  fx_ = half_w / std::tan(0.5 * config.horizontal_fov_deg * kDegToRad);
  fy_ = half_h / std::tan(0.5 * config.vertical_fov_deg * kDegToRad);
  directions_C_.reserve(static_cast<size_t>(rayCount()));
  for (int v = 0; v < config.height_px; ++v) {
    for (int u = 0; u < config.width_px; ++u) {
      directions_C_.push_back(
          Eigen::Vector3d(1.0, -(u + 0.5 - half_w) / fx_, -(v + 0.5 - half_h) / fy_).normalized());
    }
  }
  column_begin_.resize(static_cast<size_t>(config.width_px) + 1);
  column_fill_.resize(static_cast<size_t>(config.width_px));
}

void DepthSensor::cameraPose(const Eigen::Vector3d& position_W,
                             const Eigen::Quaterniond& attitude_WB,
                             Eigen::Vector3d* camera_position_W,
                             Eigen::Quaterniond* orientation_WC) const {
  Eigen::Quaterniond q = attitude_WB.normalized();
  if (!config_.follow_body_tilt) {
    const Eigen::Matrix3d R = q.toRotationMatrix();
    const double yaw = std::atan2(R(1, 0), R(0, 0));
    q = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  }
  *orientation_WC = q;
  *camera_position_W = position_W + q * config_.offset_B;
}

bool DepthSensor::castBruteForce(const ForestWorld& world, const Eigen::Vector3d& origin_W,
                                 const Eigen::Vector3d& direction_W, double max_range_m,
                                 RayHit* hit) {
  double best = max_range_m;
  int index = -2;
  double t = 0.0;
  if (intersectGround(origin_W, direction_W, best, &t)) {
    best = t;
    index = -1;
  }
  for (size_t i = 0; i < world.trees.size(); ++i) {
    if (intersectTree(origin_W, direction_W, world.trees[i], best, &t)) {
      best = t;
      index = static_cast<int>(i);
    }
  }
  if (index == -2) return false;
  hit->range_m = best;
  hit->tree_index = index;
  return true;
}

void DepthSensor::capture(const ForestWorld& world, const Eigen::Vector3d& position_W,
                          const Eigen::Quaterniond& attitude_WB, double time_s, DepthFrame* frame) {
  Eigen::Vector3d origin;
  Eigen::Quaterniond q_WC;
  cameraPose(position_W, attitude_WB, &origin, &q_WC);
  frame->time_s = time_s;
  frame->position_W = origin;
  frame->orientation_WC = q_WC;
  frame->points_W.clear();
  frame->rays_cast = rayCount();
  if (!origin.allFinite() || !q_WC.coeffs().allFinite()) {
    return;
  }
  const Eigen::Matrix3d R_WC = q_WC.toRotationMatrix();
  const double range = config_.max_range_m;
  const int width = config_.width_px;
  const int height = config_.height_px;

  // Range cull (horizontal distance to the trunk axis minus its radius).
  candidates_.clear();
  for (size_t i = 0; i < world.trees.size(); ++i) {
    const Tree& tree = world.trees[i];
    const double dx = tree.x_m - origin.x();
    const double dy = tree.y_m - origin.y();
    const double reach = range + tree.radius_m;
    if (dx * dx + dy * dy <= reach * reach) {
      candidates_.push_back(static_cast<int>(i));
    }
  }

  if (!config_.follow_body_tilt) {
    // Columns whose azimuth can meet each tree's angular interval [beta - delta, beta + delta].
    const double yaw = std::atan2(R_WC(1, 0), R_WC(0, 0));
    const double half_w = 0.5 * width;
    const double half_fov = 0.5 * config_.horizontal_fov_deg * kDegToRad;
    tree_columns_.clear();
    std::fill(column_fill_.begin(), column_fill_.end(), 0);
    for (const int i : candidates_) {
      const Tree& tree = world.trees[static_cast<size_t>(i)];
      const double dx = tree.x_m - origin.x();
      const double dy = tree.y_m - origin.y();
      const double dist = std::sqrt(dx * dx + dy * dy);
      int first = 0;
      int last = width - 1;
      if (dist > tree.radius_m) {
        const double beta = wrapPi(std::atan2(dy, dx) - yaw);
        const double delta = std::asin(tree.radius_m / dist);
        const double lo = beta - delta;
        const double hi = beta + delta;
        if (lo > half_fov || hi < -half_fov) {
          tree_columns_.emplace_back(1, 0);  // outside the view: empty range
          continue;
        }
        const double limit = 0.5 * kPi - 1e-9;
        // u = W/2 - 0.5 - f_x tan(alpha): decreasing in alpha; one column of margin.
        first =
            static_cast<int>(std::floor(half_w - 0.5 - fx_ * std::tan(std::min(hi, limit)))) - 1;
        last = static_cast<int>(std::ceil(half_w - 0.5 - fx_ * std::tan(std::max(lo, -limit)))) + 1;
        first = std::max(first, 0);
        last = std::min(last, width - 1);
      }
      tree_columns_.emplace_back(first, last);
      for (int u = first; u <= last; ++u) {
        ++column_fill_[static_cast<size_t>(u)];
      }
    }
    column_begin_[0] = 0;
    for (int u = 0; u < width; ++u) {
      column_begin_[static_cast<size_t>(u) + 1] =
          column_begin_[static_cast<size_t>(u)] + column_fill_[static_cast<size_t>(u)];
      column_fill_[static_cast<size_t>(u)] = column_begin_[static_cast<size_t>(u)];
    }
    column_trees_.resize(static_cast<size_t>(column_begin_[static_cast<size_t>(width)]));
    for (size_t k = 0; k < candidates_.size(); ++k) {
      for (int u = tree_columns_[k].first; u <= tree_columns_[k].second; ++u) {
        column_trees_[static_cast<size_t>(column_fill_[static_cast<size_t>(u)]++)] = candidates_[k];
      }
    }
  } else {
    // Column u's rays lie in the plane through the origin spanned by R_WC (1, y_u, 0) and the
    // camera's z axis, normal n_u = R_WC (y_u, -1, 0) / |.|. A trunk lies inside the capsule of
    // radius r around its axis segment, so it can meet the column's rays only if that plane
    // passes within r of the segment; and only if it is not wholly behind the camera (every ray
    // has x_C > 0).
    const Eigen::Vector3d forward = R_WC.col(0);
    size_t kept = 0;
    for (const int i : candidates_) {
      const Tree& tree = world.trees[static_cast<size_t>(i)];
      const Eigen::Vector3d a0(tree.x_m - origin.x(), tree.y_m - origin.y(), -origin.z());
      const double f0 = forward.dot(a0);
      const double f1 = f0 + forward.z() * tree.height_m;
      if (std::max(f0, f1) + tree.radius_m >= 0.0) candidates_[kept++] = i;
    }
    candidates_.resize(kept);
    const double half_w = 0.5 * width;
    column_trees_.clear();
    column_begin_[0] = 0;
    for (int u = 0; u < width; ++u) {
      const double y_u = -(u + 0.5 - half_w) / fx_;
      const Eigen::Vector3d n =
          R_WC * (Eigen::Vector3d(y_u, -1.0, 0.0) / std::sqrt(1.0 + y_u * y_u));
      for (const int i : candidates_) {
        const Tree& tree = world.trees[static_cast<size_t>(i)];
        const double s0 =
            n.x() * (tree.x_m - origin.x()) + n.y() * (tree.y_m - origin.y()) - n.z() * origin.z();
        const double s1 = s0 + n.z() * tree.height_m;
        const double gap = s0 * s1 <= 0.0 ? 0.0 : std::min(std::abs(s0), std::abs(s1));
        if (gap <= tree.radius_m + 1e-9) column_trees_.push_back(i);
      }
      column_begin_[static_cast<size_t>(u) + 1] = static_cast<int>(column_trees_.size());
    }
  }

  const double sigma = config_.noise_stddev_m;
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Eigen::Vector3d d = R_WC * directions_C_[static_cast<size_t>(v * width + u)];
      double best = range;
      bool found = false;
      double t = 0.0;
      if (intersectGround(origin, d, best, &t)) {
        best = t;
        found = true;
      }
      const int* begin = column_trees_.data() + column_begin_[static_cast<size_t>(u)];
      const int* end = column_trees_.data() + column_begin_[static_cast<size_t>(u) + 1];
      for (const int* it = begin; it != end; ++it) {
        if (intersectTree(origin, d, world.trees[static_cast<size_t>(*it)], best, &t)) {
          best = t;
          found = true;
        }
      }
      if (!found) continue;
      if (sigma > 0.0) {
        best += sigma * noise_.normal();
        if (best > range || best <= 0.0) continue;
      }
      frame->points_W.emplace_back((origin + best * d).cast<float>());
    }
  }
}

}  // namespace trustfly::simulator
