// trustfly-perception's DDS node (docs/loop.md step 2): for every PointCloud(n)
// it integrates the cloud in place (zero-copy, window centred on the sensor) with
// mission::PerceptionStage, exactly as the batch loop does, and computes the ESDF straight into a
// loaned LocalEsdf sample published with sequence_number = n and stamp = the cloud's stamp.
// For ROS 2 displays (RViz2), all sensor_msgs/PointCloud2 in frame `map`, rate-limited on the
// clouds' sim-time stamps: occupied voxels (/trustfly/occupancy, the config's display period), the
// depth cloud itself (/trustfly/cloud: x y z, copied out inside the cloud's loan window) and a
// horizontal slice of the local ESDF at the sensor's altitude (/trustfly/esdf_slice: x y z
// intensity, intensity = signed distance [m]; copied from the loaned ESDF sample before it is
// written).
//
// Threading: the DDS listener only counts arrivals (Reader in loaned mode); the work runs on the
// node's own thread, which takes the loaned clouds and processes them in arrival order.
// Hot path: never throws; malformed, out-of-order and duplicate clouds are dropped and counted.
// Restarts (docs/loop.md "Restarts in lockstep"): the last integrated cloud arriving again (same
// sequence, stamp, sensor position and size) is not integrated a second time; its LocalEsdf is
// re-published from the unchanged map, so a consumer waiting for LocalEsdf(n) gets it again.
#pragma once

#include "trustfly/dds/endpoint.hpp"
#include "trustfly/mission/stages.hpp"
#include "trustfly/perception/perception_config.hpp"

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace trustfly::perception {

struct PerceptionNodeOptions {
  PerceptionConfig config;
  bool lockstep{false};  // accepted; the node is purely reactive (one ESDF per cloud)
  // Display periods [s, sim time] of /trustfly/cloud and /trustfly/esdf_slice (0: every cloud;
  // the clouds arrive at 20 Hz, so 0.2 s is every 4th one).
  double cloud_display_period_s{0.2};
  double esdf_slice_period_s{0.2};
};

// Counters of the node itself; the mapper's own (MapperStats) count what the core rejected.
struct PerceptionNodeCounters {
  std::uint64_t clouds_received{0};        // valid samples taken from the reader
  std::uint64_t clouds_oversize{0};        // point_count > PointCloud CAPACITY (never read)
  std::uint64_t clouds_bad_stamp{0};       // nanosec >= 1e9
  std::uint64_t clouds_out_of_sequence{0}; // sequence_number <= the last one integrated
  std::uint64_t clouds_repeated{0};        // the last integrated cloud again (restarted sim)
  std::uint64_t esdf_republished{0};       // LocalEsdf(n) published again for such a repeat
  std::uint64_t clouds_rejected_by_mapper{0};  // integrate() false: see MapperStats for why
  std::uint64_t esdf_published{0};
  std::uint64_t esdf_loan_failures{0};     // writer pool exhausted: ESDF of that cloud skipped
  std::uint64_t esdf_failures{0};          // computeEsdf() false or write failed
  std::uint64_t occupancy_published{0};
  std::uint64_t cloud_published{0};        // /trustfly/cloud
  std::uint64_t esdf_slice_published{0};   // /trustfly/esdf_slice
  std::uint64_t last_sequence{0};          // of the last ESDF published
  double update_ms_max{0.0};               // integrate + ESDF, wall time
  double update_ms_sum{0.0};
};

class PerceptionNode {
 public:
  // Creates the stage, the readers and writers (throws ConfigError / DdsError at start-up).
  PerceptionNode(dds::Participant& participant, const PerceptionNodeOptions& options);
  ~PerceptionNode();
  PerceptionNode(const PerceptionNode&) = delete;
  PerceptionNode& operator=(const PerceptionNode&) = delete;

  // Starts the node's thread; stop() joins it. failed() is true after a runtime failure
  // (an exception escaped the loop; its message in failure()).
  void start();
  void stop();
  bool failed() const { return failed_.load(); }
  std::string failure() const;

  // After stop(): commits the local window to the global OctoMap and writes it as .bt.
  bool saveOctomap(const std::string& path, std::string* error);

  PerceptionNodeCounters counters() const;
  perception::MapperStats mapperStats() const;
  // One line: node counters + the mapper's rejection counters.
  std::string summary() const;

 private:
  using CloudMsg = trustfly_msgs::msg::PointCloud;
  void loop();
  void processCloud(const CloudMsg& cloud);
  // True when `cloud` is the last integrated one again: same sequence, stamp, sensor position
  // and point count (a restarted sim resending its uncommitted tick, docs/loop.md).
  bool isRepeatOfLast(const CloudMsg& cloud) const;
  // Computes the ESDF of the current map into a loaned LocalEsdf (sequence and stamp of
  // `cloud`) and publishes it; with fill_slice also copies the display slice out. False (counted)
  // when the loan, the ESDF or the write failed.
  bool publishEsdf(const CloudMsg& cloud, double stamp_s, bool fill_slice);
  void publishOccupancy(const CloudMsg& cloud);
  // Copies the cloud's finite points into cloud_msg_ (inside the loan window).
  void fillCloud(const CloudMsg& cloud);
  // Copies the ESDF row at the sensor's altitude (z) into slice_msg_ (before the sample is written).
  void fillEsdfSlice(const trustfly_msgs::msg::LocalEsdf& esdf, double z_m);
  static bool displayDue(bool have, double last_s, double now_s, double period_s);

  PerceptionNodeOptions options_;
  mission::PerceptionStage stage_;
  mission::EsdfMeta meta_;
  dds::Writer<trustfly_msgs::msg::LocalEsdfPubSubType> esdf_writer_;
  dds::Writer<sensor_msgs::msg::PointCloud2PubSubType> occupancy_writer_;
  dds::Writer<sensor_msgs::msg::PointCloud2PubSubType> cloud_writer_;
  dds::Writer<sensor_msgs::msg::PointCloud2PubSubType> esdf_slice_writer_;
  dds::Reader<trustfly_msgs::msg::PointCloudPubSubType> cloud_reader_;

  std::vector<Eigen::Vector3f> occupied_;
  sensor_msgs::msg::PointCloud2 occupancy_msg_;
  bool have_sequence_{false};
  std::uint64_t last_cloud_sequence_{0};
  builtin_interfaces::msg::Time last_cloud_stamp_;  // of the last integrated cloud
  std::array<double, 3> last_sensor_position_{};
  std::uint32_t last_point_count_{0};
  bool have_display_{false};
  double last_display_s_{0.0};
  sensor_msgs::msg::PointCloud2 cloud_msg_;
  sensor_msgs::msg::PointCloud2 slice_msg_;
  bool have_cloud_display_{false};
  double last_cloud_display_s_{0.0};
  bool have_slice_display_{false};
  double last_slice_display_s_{0.0};
  std::uint64_t reject_logs_{0};

  PerceptionNodeCounters counters_;  // node thread only
  mutable std::mutex mutex_;         // guards the snapshots below (read from other threads)
  PerceptionNodeCounters counters_snapshot_;
  perception::MapperStats mapper_stats_snapshot_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};
  std::string failure_;
  std::thread thread_;
};

}  // namespace trustfly::perception
