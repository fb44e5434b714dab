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
      cloud_reader_(participant, dds::topics::kDepthCloud) {
  occupancy_msg_.header().frame_id("map");
  occupancy_msg_.height(1);
  occupancy_msg_.fields({floatField("x", 0), floatField("y", 4), floatField("z", 8)});
  occupancy_msg_.is_bigendian(false);
  occupancy_msg_.point_step(12);
  occupancy_msg_.is_dense(true);
  occupied_.reserve(4096);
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
  if (num_points > kCloudCapacity) {
    // Never passed on: the points would be read past the end of the sample.
    reject(&counters_.clouds_oversize, "point_count " + std::to_string(num_points) +
                                           " exceeds the capacity " +
                                           std::to_string(kCloudCapacity),
           sequence);
  } else if (cloud.stamp().nanosec() >= 1000000000u) {
    reject(&counters_.clouds_bad_stamp, "stamp nanosec out of range", sequence);
  } else if (have_sequence_ && sequence <= last_cloud_sequence_) {
    reject(&counters_.clouds_out_of_sequence,
           "sequence not after the last integrated " + std::to_string(last_cloud_sequence_),
           sequence);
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
      LocalEsdf* sample = esdf_writer_.loan();
      if (sample == nullptr) {
        ++counters_.esdf_loan_failures;
      } else if (!stage_.computeEsdf(stamp_s, sequence, sample->distance_m().data(),
                                     kEsdfCapacity, &meta_)) {
        esdf_writer_.discard(sample);
        ++counters_.esdf_failures;
      } else {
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
        sample->flags(meta_.unknown_as_occupied ? LocalEsdfConstants::FLAG_UNKNOWN_AS_OCCUPIED
                                                : 0u);
        if (esdf_writer_.publish(sample)) {
          ++counters_.esdf_published;
          counters_.last_sequence = sequence;
        } else {
          ++counters_.esdf_failures;
        }
      }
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
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  counters_snapshot_ = counters_;
  mapper_stats_snapshot_ = stage_.mapper().stats();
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
  char line[768];
  std::snprintf(
      line, sizeof(line),
      "clouds_received=%llu integrated=%llu oversize=%llu bad_stamp=%llu "
      "out_of_sequence=%llu rejected_by_mapper=%llu (malformed=%llu oversize=%llu "
      "out_of_order=%llu) points_non_finite_skipped=%llu esdf_published=%llu "
      "last_sequence=%llu esdf_loan_failures=%llu esdf_failures=%llu occupancy_published=%llu "
      "update_ms_mean=%.2f update_ms_max=%.2f",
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
      integrated > 0 ? c.update_ms_sum / static_cast<double>(integrated) : 0.0, c.update_ms_max);
  return line;
}

}  // namespace trustfly::perception
