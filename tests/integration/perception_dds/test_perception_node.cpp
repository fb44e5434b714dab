// trustfly-perception as a child process: the test plays the simulator (PointCloud, loaned) and
// the consumers (LocalEsdf, zero-copy reader; the ROS 2 display topics /trustfly/occupancy,
// /trustfly/cloud and /trustfly/esdf_slice, all sensor_msgs/PointCloud2) over loopback DDS.
// The world: a flat wall of points at x = 2.05 m (centre of voxel column 20) in front of a sensor
// at (0, 0, 1.5) looking along +x; the exact distance from a point at x in front of it is
// 2.05 - x.
#include "trustfly/dds/convert.hpp"
#include "trustfly/dds/endpoint.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace trustfly::perception {
namespace {

using trustfly_msgs::msg::LocalEsdf;
using trustfly_msgs::msg::PointCloud;
using Clock = std::chrono::steady_clock;

constexpr double kWallX_m = 2.05;
constexpr double kSensorZ_m = 1.5;

std::string makeTempDir() {
  char pattern[] = "/tmp/trustfly_perception_dds_XXXXXX";
  const char* dir = mkdtemp(pattern);
  return dir != nullptr ? dir : "/tmp";
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The node under test, its stdout and stderr in files.
class NodeProcess {
 public:
  NodeProcess(const std::string& dir, std::vector<std::string> args)
      : out_path_(dir + "/stdout.txt"), err_path_(dir + "/stderr.txt") {
    args.insert(args.begin(), TRUSTFLY_PERCEPTION_EXE);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    spawned_ = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) == 0;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~NodeProcess() {
    if (spawned_ && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  bool spawned() const { return spawned_; }

  bool waitForOutput(const std::string& text, double timeout_s) const {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (Clock::now() < end) {
      if (stdoutText().find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  // Exit code after the process ends by itself (-1 on timeout or a signal).
  int waitExit(double timeout_s) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (Clock::now() < end) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        reaped_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }
  int stop(int signal_number, double timeout_s = 15.0) {
    kill(pid_, signal_number);
    return waitExit(timeout_s);
  }
  std::string stdoutText() const { return readFile(out_path_); }
  std::string stderrText() const { return readFile(err_path_); }

 private:
  std::string out_path_, err_path_;
  pid_t pid_{0};
  bool spawned_{false};
  bool reaped_{false};
};

// What the test keeps of one received LocalEsdf (read in place).
struct EsdfSeen {
  std::uint64_t sequence{0};
  double stamp_s{0.0};
  std::uint32_t size_x{0}, size_y{0}, size_z{0}, flags{0};
  double resolution_m{0.0};
  double origin_x_m{0.0}, origin_y_m{0.0}, origin_z_m{0.0};
  float front_m{std::numeric_limits<float>::quiet_NaN()};  // at (1.55, 0.05, 1.45)
  float wall_m{std::numeric_limits<float>::quiet_NaN()};   // at (2.05, 0.05, 1.45)
  int non_finite{0};
  std::vector<float> distance_m;  // the whole grid, when the test asks for it (keep_grids_)
};

// Every sample of a copied (non-loaned) topic, in arrival order.
struct Collected {
  std::mutex mutex;
  std::vector<sensor_msgs::msg::PointCloud2> samples;
  std::size_t size() {
    std::lock_guard<std::mutex> lock(mutex);
    return samples.size();
  }
};

float distanceAt(const LocalEsdf& m, double x, double y, double z) {
  const long ix = std::lround((x - m.origin_x_m()) / m.resolution_m());
  const long iy = std::lround((y - m.origin_y_m()) / m.resolution_m());
  const long iz = std::lround((z - m.origin_z_m()) / m.resolution_m());
  if (ix < 0 || iy < 0 || iz < 0 || ix >= static_cast<long>(m.size_x()) ||
      iy >= static_cast<long>(m.size_y()) || iz >= static_cast<long>(m.size_z())) {
    return std::numeric_limits<float>::quiet_NaN();
  }
  return m.distance_m()[static_cast<std::size_t>(ix + m.size_x() * (iy + m.size_y() * iz))];
}

class PerceptionNodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = makeTempDir();
    participant_ = std::make_unique<dds::Participant>(
        dds::ParticipantOptions::named("test_perception_dds"));
    clouds_ = std::make_unique<dds::Writer<trustfly_msgs::msg::PointCloudPubSubType>>(
        *participant_, dds::topics::kDepthCloud);
    esdf_ = std::make_unique<dds::Reader<trustfly_msgs::msg::LocalEsdfPubSubType>>(
        *participant_, dds::topics::kLocalEsdf);
    occupancy_ = std::make_unique<dds::Reader<sensor_msgs::msg::PointCloud2PubSubType>>(
        *participant_, dds::topics::kOccupancy);
    const auto collect = [](Collected* into) {
      return [into](const sensor_msgs::msg::PointCloud2& m) {
        std::lock_guard<std::mutex> lock(into->mutex);
        into->samples.push_back(m);
      };
    };
    cloud_ = std::make_unique<dds::Reader<sensor_msgs::msg::PointCloud2PubSubType>>(
        *participant_, dds::topics::kCloud, collect(&clouds_seen_));
    slice_ = std::make_unique<dds::Reader<sensor_msgs::msg::PointCloud2PubSubType>>(
        *participant_, dds::topics::kEsdfSlice, collect(&slices_seen_));
  }

  void TearDown() override {
    node_.reset();
    if (HasFailure()) {
      std::fprintf(stderr, "node output kept in %s\n", dir_.c_str());
    } else if (dir_ != "/tmp") {
      std::error_code ignored;
      std::filesystem::remove_all(dir_, ignored);
    }
  }

  // Starts the node and waits until it is ready and matched on every topic.
  void startNode(std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"--octomap", dir_ + "/map.bt"};
    args.insert(args.end(), extra.begin(), extra.end());
    node_ = std::make_unique<NodeProcess>(dir_, args);
    ASSERT_TRUE(node_->spawned());
    ASSERT_TRUE(node_->waitForOutput("trustfly-perception: ready", 15.0)) << node_->stderrText();
    ASSERT_TRUE(clouds_->waitForMatched(1, 10.0));
    ASSERT_TRUE(esdf_->waitForMatched(1, 10.0));
    ASSERT_TRUE(occupancy_->waitForMatched(1, 10.0));
    ASSERT_TRUE(cloud_->waitForMatched(1, 10.0));
    ASSERT_TRUE(slice_->waitForMatched(1, 10.0));
    // Both directions of each match (the node's writer sees our reader a moment later).
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }

  // Publishes a wall cloud (loaned). point_count may exceed the capacity (malformed on purpose).
  bool publishWall(std::uint64_t sequence, double stamp_s,
                   std::uint32_t point_count_override = 0, bool with_nan = false) {
    PointCloud* m = nullptr;
    for (int attempt = 0; attempt < 100 && m == nullptr; ++attempt) {
      m = clouds_->loan();
      if (m == nullptr) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (m == nullptr) return false;
    m->sensor_position_m({0.0, 0.0, kSensorZ_m});
    m->sensor_orientation_xyzw({0.0, 0.0, 0.0, 1.0});
    m->stamp(dds::timeToMsg(stamp_s));
    m->sequence_number(sequence);
    m->reserved(0);
    std::uint32_t n = 0;
    float* p = m->points_m().data();
    for (int j = 0; j < 60; ++j) {      // y in [-1.475, 1.475]
      for (int k = 0; k < 40; ++k) {    // z in [0.525, 2.475]
        p[3 * n + 0] = static_cast<float>(kWallX_m);
        p[3 * n + 1] = static_cast<float>(-1.475 + 0.05 * j);
        p[3 * n + 2] = static_cast<float>(0.525 + 0.05 * k);
        ++n;
      }
    }
    if (with_nan) p[3 * 7 + 1] = std::numeric_limits<float>::quiet_NaN();
    m->point_count(point_count_override != 0 ? point_count_override : n);
    return clouds_->publish(m);
  }

  // Takes every ESDF that arrives until one with `sequence` is seen or the timeout passes.
  bool waitForEsdf(std::uint64_t sequence, double timeout_s) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (true) {
      seen_count_ = esdf_->received();
      esdf_->takeLoaned([&](const LocalEsdf& m) {
        EsdfSeen s;
        s.sequence = m.sequence_number();
        s.stamp_s = dds::timeFromMsg(m.stamp());
        s.size_x = m.size_x();
        s.size_y = m.size_y();
        s.size_z = m.size_z();
        s.flags = m.flags();
        s.resolution_m = m.resolution_m();
        s.origin_x_m = m.origin_x_m();
        s.origin_y_m = m.origin_y_m();
        s.origin_z_m = m.origin_z_m();
        s.front_m = distanceAt(m, 1.55, 0.05, 1.45);
        s.wall_m = distanceAt(m, kWallX_m, 0.05, 1.45);
        const std::size_t used = static_cast<std::size_t>(m.size_x()) * m.size_y() * m.size_z();
        for (std::size_t i = 0; i < used && i < m.distance_m().size(); ++i) {
          s.non_finite += std::isfinite(m.distance_m()[i]) ? 0 : 1;
        }
        if (keep_grids_) {
          s.distance_m.assign(m.distance_m().begin(),
                              m.distance_m().begin() + static_cast<std::ptrdiff_t>(std::min(
                                                           used, m.distance_m().size())));
        }
        got_.push_back(s);
      });
      for (const EsdfSeen& s : got_) {
        if (s.sequence == sequence) return true;
      }
      const double left = std::chrono::duration<double>(end - Clock::now()).count();
      if (left <= 0.0) return false;
      esdf_->waitForData(seen_count_, left);
    }
  }
  const EsdfSeen* find(std::uint64_t sequence) const {
    for (const EsdfSeen& s : got_) {
      if (s.sequence == sequence) return &s;
    }
    return nullptr;
  }

  std::string dir_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<trustfly_msgs::msg::PointCloudPubSubType>> clouds_;
  std::unique_ptr<dds::Reader<trustfly_msgs::msg::LocalEsdfPubSubType>> esdf_;
  std::unique_ptr<dds::Reader<sensor_msgs::msg::PointCloud2PubSubType>> occupancy_;
  std::unique_ptr<dds::Reader<sensor_msgs::msg::PointCloud2PubSubType>> cloud_;
  std::unique_ptr<dds::Reader<sensor_msgs::msg::PointCloud2PubSubType>> slice_;
  Collected clouds_seen_, slices_seen_;
  bool keep_grids_{false};
  std::unique_ptr<NodeProcess> node_;
  std::vector<EsdfSeen> got_;
  std::uint64_t seen_count_{0};
};

void expectWallEsdf(const EsdfSeen& s, std::uint64_t sequence, double stamp_s) {
  EXPECT_EQ(s.sequence, sequence);
  EXPECT_NEAR(s.stamp_s, stamp_s, 1e-9);
  EXPECT_EQ(s.size_x, 128u);
  EXPECT_EQ(s.size_y, 128u);
  EXPECT_EQ(s.size_z, 32u);
  EXPECT_DOUBLE_EQ(s.resolution_m, 0.1);
  EXPECT_EQ(s.flags, 0u) << "unknown_as: free by default";
  // Window centred on the sensor (0, 0): voxel 64 holds x = 0; z from the config's z_min -0.1.
  EXPECT_NEAR(s.origin_x_m, -6.35, 1e-9);
  EXPECT_NEAR(s.origin_y_m, -6.35, 1e-9);
  EXPECT_NEAR(s.origin_z_m, -0.05, 1e-9);
  EXPECT_EQ(s.non_finite, 0);
  // Analytic: 2.05 - 1.55 = 0.5 m in front of the wall (the ground is 1.45 m away), 0 on it.
  EXPECT_NEAR(s.front_m, kWallX_m - 1.55, 0.1);
  EXPECT_NEAR(s.wall_m, 0.0, 0.1);
}

TEST_F(PerceptionNodeTest, WallCloudsOfTicks0And5GiveTheirEsdfAndOccupancy) {
  // GIVEN the node, matched
  startNode({"--lockstep"});
  // WHEN the simulator publishes the clouds of cycle ticks 0 and 5
  ASSERT_TRUE(publishWall(0, 0.00));
  ASSERT_TRUE(waitForEsdf(0, 10.0)) << node_->stderrText();
  ASSERT_TRUE(publishWall(5, 0.05));
  ASSERT_TRUE(waitForEsdf(5, 10.0)) << node_->stderrText();
  // THEN each ESDF carries its cloud's sequence and stamp and the wall's distance field
  expectWallEsdf(*find(0), 0, 0.00);
  expectWallEsdf(*find(5), 5, 0.05);
  EXPECT_EQ(got_.size(), 2u);

  // AND the occupied voxels went out once (display period 0.5 s of sim time) as x y z floats
  ASSERT_TRUE(occupancy_->waitForData(0, 5.0));
  const auto cloud = occupancy_->latest();
  ASSERT_TRUE(cloud.has_value());
  EXPECT_EQ(cloud->header().frame_id(), "map");
  ASSERT_EQ(cloud->fields().size(), 3u);
  EXPECT_EQ(cloud->fields()[0].name(), "x");
  EXPECT_EQ(cloud->fields()[2].name(), "z");
  EXPECT_EQ(cloud->fields()[1].offset(), 4u);
  EXPECT_EQ(cloud->fields()[0].datatype(), sensor_msgs::msg::PointField_Constants::FLOAT32);
  EXPECT_EQ(cloud->point_step(), 12u);
  EXPECT_EQ(cloud->width(), 600u);  // 30 x 20 wall voxels
  ASSERT_EQ(cloud->data().size(), 12u * cloud->width());
  for (std::uint32_t i = 0; i < cloud->width(); ++i) {
    float xyz[3];
    std::memcpy(xyz, cloud->data().data() + 12 * i, sizeof(xyz));
    ASSERT_NEAR(xyz[0], kWallX_m, 1e-4) << "only wall voxels are occupied";
  }

  // WHEN stopped with SIGINT THEN it exits 0, saves the OctoMap and prints its counters
  EXPECT_EQ(node_->stop(SIGINT), 0) << node_->stderrText();
  const std::string out = node_->stdoutText();
  EXPECT_NE(out.find("esdf_published=2 last_sequence=5"), std::string::npos) << out;
  EXPECT_NE(out.find("occupancy_published=1"), std::string::npos) << out;
  struct stat st {};
  ASSERT_EQ(stat((dir_ + "/map.bt").c_str(), &st), 0) << out;
  EXPECT_GT(st.st_size, 100);
}

// The common layout of a display cloud: an unorganised (height 1), little-endian, dense cloud of
// FLOAT32 fields at the given offsets, width * height points in data, every value finite.
void expectDenseFloatCloud(const sensor_msgs::msg::PointCloud2& c,
                           const std::vector<std::string>& names) {
  EXPECT_EQ(c.header().frame_id(), "map");
  ASSERT_EQ(c.fields().size(), names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(c.fields()[i].name(), names[i]);
    EXPECT_EQ(c.fields()[i].offset(), 4u * i);
    EXPECT_EQ(c.fields()[i].datatype(), sensor_msgs::msg::PointField_Constants::FLOAT32);
    EXPECT_EQ(c.fields()[i].count(), 1u);
  }
  EXPECT_EQ(c.point_step(), 4u * names.size());
  EXPECT_EQ(c.height(), 1u);
  EXPECT_EQ(c.row_step(), c.point_step() * c.width());
  EXPECT_FALSE(c.is_bigendian());
  EXPECT_TRUE(c.is_dense());
  ASSERT_EQ(c.data().size(), static_cast<std::size_t>(c.row_step()) * c.height());
  std::size_t non_finite = 0;
  for (std::size_t i = 0; i < c.data().size() / 4; ++i) {
    float v;
    std::memcpy(&v, c.data().data() + 4 * i, sizeof(v));
    non_finite += std::isfinite(v) ? 0 : 1;
  }
  EXPECT_EQ(non_finite, 0u);
}

std::vector<float> pointAt(const sensor_msgs::msg::PointCloud2& c, std::size_t i) {
  std::vector<float> p(c.point_step() / 4);
  std::memcpy(p.data(), c.data().data() + static_cast<std::size_t>(c.point_step()) * i,
              c.point_step());
  return p;
}

TEST_F(PerceptionNodeTest, DisplayCloudAndEsdfSliceCarryTheWallAtFiveHertzOfSimTime) {
  // GIVEN the node (display periods 0.2 s of sim time by default) and the ESDF grids kept, with
  // the unseen space round the wall left free (the analytic check below measures the wall; the
  // default takes unknown voxels within 0.3 m of it as occupied, and a few voxels in front of it
  // that no deduplicated ray crossed would count)
  keep_grids_ = true;
  const std::string config = dir_ + "/no_shadow.yaml";
  std::ofstream(config) << "perception:\n  local_map:\n    unknown_near_obstacle_m: 0.0\n";
  startNode({"--lockstep", "--config", config});
  // WHEN five wall clouds arrive at 20 Hz of sim time (stamps 0.00 .. 0.20)
  for (int k = 0; k <= 4; ++k) {
    ASSERT_TRUE(publishWall(5u * k, 0.05 * k));
    ASSERT_TRUE(waitForEsdf(5u * k, 10.0)) << node_->stderrText();
  }
  const auto end = Clock::now() + std::chrono::seconds(5);
  while ((clouds_seen_.size() < 2 || slices_seen_.size() < 2) && Clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // and nothing more comes
  std::lock_guard<std::mutex> lock_clouds(clouds_seen_.mutex);
  std::lock_guard<std::mutex> lock_slices(slices_seen_.mutex);

  // THEN /trustfly/cloud went out for the clouds stamped 0.0 and 0.2 (every 4th), each with the
  // 60 x 40 wall points as x y z, in frame map (the cloud is in world coordinates)
  ASSERT_EQ(clouds_seen_.samples.size(), 2u);
  ASSERT_EQ(slices_seen_.samples.size(), 2u);
  const double want_stamps[2] = {0.0, 0.2};
  for (int k = 0; k < 2; ++k) {
    const sensor_msgs::msg::PointCloud2& c = clouds_seen_.samples[k];
    SCOPED_TRACE("cloud " + std::to_string(k));
    EXPECT_NEAR(dds::timeFromMsg(c.header().stamp()), want_stamps[k], 1e-9);
    expectDenseFloatCloud(c, {"x", "y", "z"});
    ASSERT_EQ(static_cast<std::size_t>(c.width()) * c.height(), 2400u);
    for (std::size_t i = 0; i < c.width(); ++i) {
      const std::vector<float> p = pointAt(c, i);
      ASSERT_EQ(p[0], static_cast<float>(kWallX_m)) << i;
      ASSERT_LE(std::fabs(p[1]), 1.4751f) << i;
      ASSERT_TRUE(p[2] >= 0.5249f && p[2] <= 2.4751f) << i;
    }
  }

  // AND /trustfly/esdf_slice is the whole 128 x 128 layer at the sensor's altitude, x y z
  // intensity, intensity = that ESDF's distance at the point, and in front of the wall the
  // analytic distance 2.05 - x within a voxel
  for (int k = 0; k < 2; ++k) {
    const sensor_msgs::msg::PointCloud2& c = slices_seen_.samples[k];
    SCOPED_TRACE("slice " + std::to_string(k));
    const double stamp_s = dds::timeFromMsg(c.header().stamp());
    EXPECT_NEAR(stamp_s, want_stamps[k], 1e-9);
    expectDenseFloatCloud(c, {"x", "y", "z", "intensity"});
    ASSERT_EQ(static_cast<std::size_t>(c.width()) * c.height(), 128u * 128u);
    const EsdfSeen* esdf = find(k == 0 ? 0u : 20u);
    ASSERT_NE(esdf, nullptr);
    ASSERT_EQ(esdf->distance_m.size(), 128u * 128u * 32u);
    const float z0 = pointAt(c, 0)[2];
    EXPECT_LE(std::fabs(z0 - kSensorZ_m), 0.05 + 1e-5) << "the layer holding the sensor";
    int compared_analytic = 0;
    double max_error_m = 0.0;
    for (std::size_t i = 0; i < c.width(); ++i) {
      const std::vector<float> p = pointAt(c, i);
      ASSERT_EQ(p[2], z0) << "one horizontal layer";
      const long ix = std::lround((p[0] - esdf->origin_x_m) / esdf->resolution_m);
      const long iy = std::lround((p[1] - esdf->origin_y_m) / esdf->resolution_m);
      const long iz = std::lround((p[2] - esdf->origin_z_m) / esdf->resolution_m);
      ASSERT_TRUE(ix >= 0 && ix < 128 && iy >= 0 && iy < 128 && iz >= 0 && iz < 32) << i;
      ASSERT_EQ(p[3], esdf->distance_m[static_cast<std::size_t>(ix + 128 * (iy + 128 * iz))])
          << "intensity is the ESDF at (" << p[0] << ", " << p[1] << ", " << p[2] << ")";
      // In front of the wall, within 1 m of it and away from its edges: the nearest obstacle is
      // the wall straight ahead (the ground is 1.45 m below).
      // Voxel centres: x = 1.05 .. 2.05 (the wall's column), y = -0.95 .. 0.95.
      if (p[0] >= 1.0f && p[0] <= 2.1f && std::fabs(p[1]) <= 1.0f) {
        const double exact_m = kWallX_m - p[0];
        max_error_m = std::max(max_error_m, std::fabs(p[3] - exact_m));
        ++compared_analytic;
      }
    }
    EXPECT_EQ(compared_analytic, 11 * 20);
    EXPECT_LE(max_error_m, 0.1) << "analytic distance to the wall, within a voxel";
  }

  EXPECT_EQ(node_->stop(SIGINT), 0) << node_->stderrText();
  const std::string out = node_->stdoutText();
  EXPECT_NE(out.find("esdf_published=5 last_sequence=20"), std::string::npos) << out;
  EXPECT_NE(out.find("cloud_published=2 esdf_slice_published=2"), std::string::npos) << out;
}

TEST_F(PerceptionNodeTest, MalformedAndLateCloudsAreDroppedAndCountedAndTheNextValidOneWorks) {
  startNode();
  ASSERT_TRUE(publishWall(5, 0.05));
  ASSERT_TRUE(waitForEsdf(5, 10.0)) << node_->stderrText();

  // WHEN malformed and late clouds arrive (each given time to be taken on its own)
  const auto settle = [] { std::this_thread::sleep_for(std::chrono::milliseconds(300)); };
  ASSERT_TRUE(publishWall(10, 0.10, trustfly_msgs::msg::PointCloud_Constants::CAPACITY + 1));
  settle();
  ASSERT_TRUE(publishWall(15, 0.15, 0, /*with_nan=*/true));
  settle();
  ASSERT_TRUE(publishWall(20, 0.02));  // stamp older than the last integrated (0.05): late
  settle();
  ASSERT_TRUE(publishWall(5, 0.20));   // sequence already integrated: out of sequence
  settle();
  // THEN none of them produced an ESDF, the node is alive, and the next valid cloud still works
  ASSERT_TRUE(publishWall(25, 0.25));
  ASSERT_TRUE(waitForEsdf(25, 10.0)) << node_->stderrText();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  waitForEsdf(std::numeric_limits<std::uint64_t>::max(), 0.0);  // take any stragglers
  ASSERT_EQ(got_.size(), 2u);
  EXPECT_EQ(got_[0].sequence, 5u);
  EXPECT_EQ(got_[1].sequence, 25u);
  expectWallEsdf(got_[1], 25, 0.25);

  EXPECT_EQ(node_->stop(SIGTERM), 0) << node_->stderrText();
  const std::string out = node_->stdoutText();
  EXPECT_NE(out.find("clouds_received=6 integrated=2 oversize=1 bad_stamp=0 out_of_sequence=1 "
                     "rejected_by_mapper=2 (malformed=1 oversize=0 out_of_order=1)"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("esdf_published=2 last_sequence=25"), std::string::npos) << out;
}

// A restarted sim resends the tick it had not committed (docs/loop.md "Restarts in lockstep"):
// the same cloud again gets its ESDF again, bit for bit, and is not integrated a second time.
TEST_F(PerceptionNodeTest, RepeatedCloudGetsItsEsdfAgainWithoutIntegratingItTwice) {
  keep_grids_ = true;
  startNode({"--lockstep"});
  ASSERT_TRUE(publishWall(0, 0.00));
  ASSERT_TRUE(waitForEsdf(0, 10.0)) << node_->stderrText();
  ASSERT_TRUE(publishWall(5, 0.05));
  ASSERT_TRUE(waitForEsdf(5, 10.0)) << node_->stderrText();
  const std::vector<float> first = find(5)->distance_m;
  ASSERT_FALSE(first.empty());

  // WHEN cloud 5 arrives again, unchanged
  ASSERT_TRUE(publishWall(5, 0.05));
  const auto count5 = [&] {
    return std::count_if(got_.begin(), got_.end(), [](const EsdfSeen& e) { return e.sequence == 5; });
  };
  const auto end = Clock::now() + std::chrono::seconds(10);
  while (count5() < 2 && Clock::now() < end) {
    waitForEsdf(std::numeric_limits<std::uint64_t>::max(), 0.1);
  }
  // THEN LocalEsdf(5) is published again with the same stamp, window and distances
  ASSERT_EQ(count5(), 2) << node_->stderrText();
  const EsdfSeen& again = got_.back();
  EXPECT_EQ(again.sequence, 5u);
  expectWallEsdf(again, 5, 0.05);
  EXPECT_TRUE(again.distance_m == first) << "the ESDF of the unchanged map is LocalEsdf(5) again";

  // AND a cloud 5 with another stamp is still out of sequence (no ESDF), the next tick works
  ASSERT_TRUE(publishWall(5, 0.07));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(publishWall(10, 0.10));
  ASSERT_TRUE(waitForEsdf(10, 10.0)) << node_->stderrText();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  waitForEsdf(std::numeric_limits<std::uint64_t>::max(), 0.0);
  EXPECT_EQ(got_.size(), 4u);
  EXPECT_EQ(count5(), 2);

  EXPECT_EQ(node_->stop(SIGINT), 0) << node_->stderrText();
  const std::string out = node_->stdoutText();
  // Four clouds integrated would mean the repeat was counted twice in the log-odds.
  EXPECT_NE(out.find("clouds_received=5 integrated=3 oversize=0 bad_stamp=0 out_of_sequence=1 "),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("esdf_published=4 last_sequence=10"), std::string::npos) << out;
  EXPECT_NE(out.find("clouds_repeated=1 esdf_republished=1"), std::string::npos) << out;
  EXPECT_NE(node_->stderrText().find("cloud 5 repeated"), std::string::npos);
}

TEST_F(PerceptionNodeTest, BadConfigExitsWithCode2NamingTheKey) {
  const std::string config = dir_ + "/bad.yaml";
  std::ofstream(config) << "perception:\n  local_map:\n    resolution_m: -1.0\n";
  NodeProcess node(dir_, {"--config", config});
  ASSERT_TRUE(node.spawned());
  EXPECT_EQ(node.waitExit(15.0), 2);
  EXPECT_NE(node.stderrText().find("perception.local_map.resolution_m"), std::string::npos)
      << node.stderrText();
}

}  // namespace
}  // namespace trustfly::perception
