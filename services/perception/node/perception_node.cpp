#include "perception_node.hpp"

#include "trustfly/dds/convert.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>

namespace trustfly::perception {

namespace {
using trustfly_msgs::msg::LocalEsdf;
using trustfly_msgs::msg::PointCloud;
namespace LocalEsdfConstants = trustfly_msgs::msg::LocalEsdf_Constants;
namespace PointCloudConstants = trustfly_msgs::msg::PointCloud_Constants;

constexpr std::size_t kEsdfCapacity = LocalEsdfConstants::CAPACITY;
constexpr std::size_t kCloudCapacity = PointCloudConstants::CAPACITY;
static_assert(kEsdfCapacity == kLocalEsdfCapacityFloats,
              "the core's ESDF capacity must match the LocalEsdf message");
// Rejection messages after this many are counted only (a broken producer must not flood stderr).
constexpr std::uint64_t kMaxRejectLogs = 20;

sensor_msgs::msg::PointField floatField(const char* name, std::uint32_t offset) {
  sensor_msgs::msg::PointField f;
  f.name(name);
  f.offset(offset);
  f.datatype(sensor_msgs::msg::PointField_Constants::FLOAT32);
  f.count(1);
  return f;
}
}  // namespace

PerceptionNode::PerceptionNode(dds::Participant& participant,
                               const PerceptionNodeOptions& options)
    : options_(options),
      stage_(options.config.local_map),
      esdf_writer_(participant, dds::topics::kLocalEsdf),
      occupancy_writer_(participant, dds::topics::kOccupancy),
      cloud_writer_(participant, dds::topics::kCloud),
      esdf_slice_writer_(participant, dds::topics::kEsdfSlice),
      cloud_reader_(participant, dds::topics::kDepthCloud) {
  occupancy_msg_.header().frame_id("map");
  occupancy_msg_.height(1);
  occupancy_msg_.fields({floatField("x", 0), floatField("y", 4), floatField("z", 8)});
  occupancy_msg_.is_bigendian(false);
  occupancy_msg_.point_step(12);
  occupancy_msg_.is_dense(true);
  occupied_.reserve(4096);
  // The depth cloud is already in the world frame (the simulator's PointCloud.points_m).
  cloud_msg_ = occupancy_msg_;
  // ESDF slice: voxel centres (x, y, z) and intensity = signed distance [m].
  slice_msg_.header().frame_id("map");
  slice_msg_.height(1);
  slice_msg_.fields({floatField("x", 0), floatField("y", 4), floatField("z", 8),
                     floatField("intensity", 12)});
  slice_msg_.is_bigendian(false);
  slice_msg_.point_step(16);
  slice_msg_.is_dense(true);
}

bool PerceptionNode::displayDue(bool have, double last_s, double now_s, double period_s) {
  // 1 us of slack: 20 Hz stamps (multiples of 0.05 s in binary) must make a 0.2 s period every
  // 4th cloud, not every 5th.
  return !have || now_s - last_s >= period_s - 1e-6;
}

PerceptionNode::~PerceptionNode() { stop(); }

void PerceptionNode::start() {
  stop_.store(false);
  thread_ = std::thread([this] {
    try {
      loop();
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      failure_ = e.what();
      failed_.store(true);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      failure_ = "unknown exception";
      failed_.store(true);
    }
  });
}

void PerceptionNode::stop() {
  stop_.store(true);
  if (thread_.joinable()) {
    thread_.join();
  }
}

std::string PerceptionNode::failure() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return failure_;
}

void PerceptionNode::loop() {
  // received() counts data_available events; taking everything after reading it never loses a
  // wake-up (a later arrival makes the next wait return at once).
  std::uint64_t seen = 0;
  while (!stop_.load()) {
    cloud_reader_.waitForData(seen, 0.1);
    seen = cloud_reader_.received();
    cloud_reader_.takeLoaned([this](const CloudMsg& cloud) { processCloud(cloud); });
  }
}

void PerceptionNode::processCloud(const CloudMsg& cloud) {
  ++counters_.clouds_received;
  auto reject = [this](std::uint64_t* counter, const std::string& why, std::uint64_t sequence) {
    ++*counter;
    if (reject_logs_++ < kMaxRejectLogs) {
      std::fprintf(stderr, "trustfly-perception: cloud %llu dropped: %s\n",
                   static_cast<unsigned long long>(sequence), why.c_str());
    }
  };
  const std::uint64_t sequence = cloud.sequence_number();
  const std::size_t num_points = cloud.point_count();
  std::string invalid;
  if (!dds::validatePointCloud(cloud, &invalid)) {
    // Never passed on: an oversize cloud's points would be read past the end of the sample.
    reject(num_points > kCloudCapacity ? &counters_.clouds_oversize : &counters_.clouds_bad_stamp,
           invalid, sequence);
  } else if (have_sequence_ && sequence <= last_cloud_sequence_) {
    if (isRepeatOfLast(cloud)) {
      // The last integrated cloud again (a restarted sim resending the tick it had not
      // committed, docs/loop.md "Restarts in lockstep"): integrating it twice would count its
      // hits twice in the log-odds. The map is still the one after that cloud, so its ESDF is
      // LocalEsdf(n) again, bit for bit: re-publish it and leave the map alone.
      if (++counters_.clouds_repeated <= kMaxRejectLogs) {
        std::fprintf(stderr,
                     "trustfly-perception: cloud %llu repeated (a restarted sim): its ESDF "
                     "re-published, the map unchanged\n",
                     static_cast<unsigned long long>(sequence));
      }
      const auto t0 = std::chrono::steady_clock::now();
      if (publishEsdf(cloud, dds::timeFromMsg(cloud.stamp()), false)) {
        ++counters_.esdf_republished;
      }
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
              .count();
      counters_.update_ms_max = std::max(counters_.update_ms_max, ms);
    } else {
      reject(&counters_.clouds_out_of_sequence,
             "sequence not after the last integrated " + std::to_string(last_cloud_sequence_),
             sequence);
    }
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    const double stamp_s = dds::timeFromMsg(cloud.stamp());
    const auto& p = cloud.sensor_position_m();
    const Eigen::Vector3d sensor_W(p[0], p[1], p[2]);
    std::string error;
    // As the batch loop: the window is centred on the sensor position, points read in place.
    if (!stage_.integrate(stamp_s, sensor_W, cloud.points_m().data(), num_points, sensor_W,
                          &error)) {
      reject(&counters_.clouds_rejected_by_mapper, error, sequence);
    } else {
      have_sequence_ = true;
      last_cloud_sequence_ = sequence;
      last_cloud_stamp_ = cloud.stamp();
      last_sensor_position_ = cloud.sensor_position_m();
      last_point_count_ = cloud.point_count();
      const bool slice_due = displayDue(have_slice_display_, last_slice_display_s_, stamp_s,
                                        options_.esdf_slice_period_s);
      const bool slice_ready = publishEsdf(cloud, stamp_s, slice_due) && slice_due;
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
              .count();
      counters_.update_ms_max = std::max(counters_.update_ms_max, ms);
      counters_.update_ms_sum += ms;
      if (!have_display_ ||
          stamp_s - last_display_s_ >= options_.config.occupancy_display_period_s) {
        publishOccupancy(cloud);
        have_display_ = true;
        last_display_s_ = stamp_s;
      }
      if (slice_ready) {
        slice_msg_.header().stamp(cloud.stamp());
        if (esdf_slice_writer_.write(slice_msg_)) {
          ++counters_.esdf_slice_published;
        }
        have_slice_display_ = true;
        last_slice_display_s_ = stamp_s;
      }
      if (displayDue(have_cloud_display_, last_cloud_display_s_, stamp_s,
                     options_.cloud_display_period_s)) {
        fillCloud(cloud);  // still inside the loan window: the points are read in place
        cloud_msg_.header().stamp(cloud.stamp());
        if (cloud_writer_.write(cloud_msg_)) {
          ++counters_.cloud_published;
        }
        have_cloud_display_ = true;
        last_cloud_display_s_ = stamp_s;
      }
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  counters_snapshot_ = counters_;
  mapper_stats_snapshot_ = stage_.mapper().stats();
}

bool PerceptionNode::isRepeatOfLast(const CloudMsg& cloud) const {
  // The same tick, stamp, sensor position and size as the last integrated cloud: the same
  // capture (the simulator is deterministic, and its checkpoint replays it bit for bit).
  return have_sequence_ && cloud.sequence_number() == last_cloud_sequence_ &&
         cloud.stamp().sec() == last_cloud_stamp_.sec() &&
         cloud.stamp().nanosec() == last_cloud_stamp_.nanosec() &&
         cloud.sensor_position_m() == last_sensor_position_ &&
         cloud.point_count() == last_point_count_;
}

bool PerceptionNode::publishEsdf(const CloudMsg& cloud, double stamp_s, bool fill_slice) {
  const std::uint64_t sequence = cloud.sequence_number();
  LocalEsdf* sample = esdf_writer_.loan();
  if (sample == nullptr) {
    ++counters_.esdf_loan_failures;
    return false;
  }
  if (!stage_.computeEsdf(stamp_s, sequence, sample->distance_m().data(), kEsdfCapacity,
                          &meta_)) {
    esdf_writer_.discard(sample);
    ++counters_.esdf_failures;
    return false;
  }
  const std::size_t used = static_cast<std::size_t>(meta_.size.prod());
  // Loaned memory is not zeroed: the unused tail of a smaller window is cleared.
  std::fill(sample->distance_m().begin() + static_cast<std::ptrdiff_t>(used),
            sample->distance_m().end(), 0.0f);
  sample->origin_x_m(meta_.origin_W.x());
  sample->origin_y_m(meta_.origin_W.y());
  sample->origin_z_m(meta_.origin_W.z());
  sample->resolution_m(meta_.resolution_m);
  sample->stamp(cloud.stamp());
  sample->sequence_number(sequence);
  sample->size_x(static_cast<std::uint32_t>(meta_.size.x()));
  sample->size_y(static_cast<std::uint32_t>(meta_.size.y()));
  sample->size_z(static_cast<std::uint32_t>(meta_.size.z()));
  sample->flags(meta_.unknown_as_occupied ? LocalEsdfConstants::FLAG_UNKNOWN_AS_OCCUPIED : 0u);
  if (fill_slice) {
    // The sample is the writer's again after publish(): copy the slice out first.
    fillEsdfSlice(*sample, cloud.sensor_position_m()[2]);
  }
  if (!esdf_writer_.publish(sample)) {
    ++counters_.esdf_failures;
    return false;
  }
  ++counters_.esdf_published;
  counters_.last_sequence = sequence;
  return true;
}

void PerceptionNode::publishOccupancy(const CloudMsg& cloud) {
  stage_.mapper().occupiedVoxels(&occupied_);
  occupancy_msg_.header().stamp(cloud.stamp());
  occupancy_msg_.width(static_cast<std::uint32_t>(occupied_.size()));
  occupancy_msg_.row_step(static_cast<std::uint32_t>(occupied_.size() * 12));
  std::vector<std::uint8_t>& data = occupancy_msg_.data();
  data.resize(occupied_.size() * 12);
  for (std::size_t i = 0; i < occupied_.size(); ++i) {
    std::memcpy(data.data() + 12 * i, occupied_[i].data(), 12);
  }
  if (occupancy_writer_.write(occupancy_msg_)) {
    ++counters_.occupancy_published;
  }
}

void PerceptionNode::fillCloud(const CloudMsg& cloud) {
  const std::size_t n = cloud.point_count();  // <= capacity: checked before integration
  const float* p = cloud.points_m().data();
  std::vector<std::uint8_t>& data = cloud_msg_.data();
  data.resize(n * 12);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float* xyz = p + 3 * i;
    if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2])) {
      continue;  // is_dense = true: RViz2 and PCL may rely on it
    }
    std::memcpy(data.data() + 12 * kept, xyz, 12);
    ++kept;
  }
  data.resize(kept * 12);
  cloud_msg_.width(static_cast<std::uint32_t>(kept));
  cloud_msg_.row_step(static_cast<std::uint32_t>(kept * 12));
}

void PerceptionNode::fillEsdfSlice(const LocalEsdf& esdf, double z_m) {
  const long sx = static_cast<long>(esdf.size_x());
  const long sy = static_cast<long>(esdf.size_y());
  const long sz = static_cast<long>(esdf.size_z());
  const double res = esdf.resolution_m();
  // The voxel layer holding the sensor (origin = centre of voxel 0, x fastest), clamped into
  // the window; the points carry that layer's centre z, so intensity is the ESDF there exactly.
  const long iz = std::clamp(std::lround((z_m - esdf.origin_z_m()) / res), 0L, sz - 1);
  const float z = static_cast<float>(esdf.origin_z_m() + res * static_cast<double>(iz));
  std::vector<std::uint8_t>& data = slice_msg_.data();
  data.resize(static_cast<std::size_t>(sx * sy) * 16);
  std::size_t kept = 0;
  const float* layer = esdf.distance_m().data() + sx * sy * iz;
  for (long iy = 0; iy < sy; ++iy) {
    const float y = static_cast<float>(esdf.origin_y_m() + res * static_cast<double>(iy));
    for (long ix = 0; ix < sx; ++ix) {
      const float d = layer[ix + sx * iy];
      if (!std::isfinite(d)) {
        continue;
      }
      const float x = static_cast<float>(esdf.origin_x_m() + res * static_cast<double>(ix));
      const float point[4] = {x, y, z, d};
      std::memcpy(data.data() + 16 * kept, point, 16);
      ++kept;
    }
  }
  data.resize(kept * 16);
  slice_msg_.width(static_cast<std::uint32_t>(kept));
  slice_msg_.row_step(static_cast<std::uint32_t>(kept * 16));
}

bool PerceptionNode::saveOctomap(const std::string& path, std::string* error) {
  return stage_.mapper().saveOctomap(path, error);
}

PerceptionNodeCounters PerceptionNode::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_snapshot_;
}

perception::MapperStats PerceptionNode::mapperStats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return mapper_stats_snapshot_;
}

std::string PerceptionNode::summary() const {
  const PerceptionNodeCounters c = counters();
  const perception::MapperStats m = mapperStats();
  const std::uint64_t integrated = m.clouds_integrated;
  char line[1024];
  std::snprintf(
      line, sizeof(line),
      "clouds_received=%llu integrated=%llu oversize=%llu bad_stamp=%llu "
      "out_of_sequence=%llu rejected_by_mapper=%llu (malformed=%llu oversize=%llu "
      "out_of_order=%llu) points_non_finite_skipped=%llu esdf_published=%llu "
      "last_sequence=%llu esdf_loan_failures=%llu esdf_failures=%llu occupancy_published=%llu "
      "update_ms_mean=%.2f update_ms_max=%.2f cloud_published=%llu esdf_slice_published=%llu "
      "clouds_repeated=%llu esdf_republished=%llu shadow_voxels_last=%llu",
      static_cast<unsigned long long>(c.clouds_received),
      static_cast<unsigned long long>(integrated),
      static_cast<unsigned long long>(c.clouds_oversize),
      static_cast<unsigned long long>(c.clouds_bad_stamp),
      static_cast<unsigned long long>(c.clouds_out_of_sequence),
      static_cast<unsigned long long>(c.clouds_rejected_by_mapper),
      static_cast<unsigned long long>(m.clouds_rejected_malformed),
      static_cast<unsigned long long>(m.clouds_rejected_oversize),
      static_cast<unsigned long long>(m.clouds_dropped_out_of_order),
      static_cast<unsigned long long>(m.points_non_finite_skipped),
      static_cast<unsigned long long>(c.esdf_published),
      static_cast<unsigned long long>(c.last_sequence),
      static_cast<unsigned long long>(c.esdf_loan_failures),
      static_cast<unsigned long long>(c.esdf_failures),
      static_cast<unsigned long long>(c.occupancy_published),
      integrated > 0 ? c.update_ms_sum / static_cast<double>(integrated) : 0.0, c.update_ms_max,
      static_cast<unsigned long long>(c.cloud_published),
      static_cast<unsigned long long>(c.esdf_slice_published),
      static_cast<unsigned long long>(c.clouds_repeated),
      static_cast<unsigned long long>(c.esdf_republished),
      static_cast<unsigned long long>(m.shadow_voxels_last));
  return line;
}

}  // namespace trustfly::perception
