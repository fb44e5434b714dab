// trustfly::mcap::Writer against Foxglove's own MCAP reader: this program writes a recording
// (ROS 2 Twist and String messages in CDR, several chunks) with each chunk compression, and
// read_mcap.cjs (Node.js with @mcap/core, the wasm zstd/lz4 decompressors, @foxglove/rosmsg and
// @foxglove/rosmsg2-serialization from the build tree) reads it through the summary and the
// chunk and message indexes, and front to back. Every count, index and payload must agree with
// what was written. Skipped when Node.js or the npm packages are missing (npm_install.sh found
// no registry).
#include "trustfly/mcap/writer.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

namespace trustfly::mcap {

// Readable parameter names in test output ("zstd", not a byte dump).
void PrintTo(Compression c, std::ostream* os) {
  const std::string n = compressionName(c);
  *os << (n.empty() ? "none" : n);
}

namespace {

using nlohmann::json;

const std::string kTwistDefinition =
    "geometry_msgs/Vector3 linear\n"
    "geometry_msgs/Vector3 angular\n"
    "================================================================================\n"
    "MSG: geometry_msgs/Vector3\n"
    "float64 x\n"
    "float64 y\n"
    "float64 z\n";
const std::string kQos =
    "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: "
    "2147483647\n    nsec: 4294967295\n  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n"
    "  liveliness: 1\n  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n"
    "  avoid_ros_namespace_conventions: false\n";

// CDR (little-endian encapsulation 0x0001) of geometry_msgs/Twist: six float64.
std::vector<std::uint8_t> twistCdr(double linear_x, double angular_z) {
  std::vector<std::uint8_t> b = {0x00, 0x01, 0x00, 0x00};
  const double v[6] = {linear_x, 0.0, 0.0, 0.0, 0.0, angular_z};
  const auto* p = reinterpret_cast<const std::uint8_t*>(v);
  b.insert(b.end(), p, p + sizeof v);
  return b;
}

// CDR of std_msgs/String: uint32 length including the terminating NUL, the bytes, NUL.
std::vector<std::uint8_t> stringCdr(const std::string& s) {
  std::vector<std::uint8_t> b = {0x00, 0x01, 0x00, 0x00};
  const std::uint32_t n = static_cast<std::uint32_t>(s.size() + 1);
  const auto* p = reinterpret_cast<const std::uint8_t*>(&n);
  b.insert(b.end(), p, p + 4);
  b.insert(b.end(), s.begin(), s.end());
  b.push_back(0);
  return b;
}

std::string hex(const std::vector<std::uint8_t>& b) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (std::uint8_t x : b) {
    s += digits[x >> 4];
    s += digits[x & 15];
  }
  return s;
}

// Runs the reader on path; returns its JSON line (stderr appended to why on failure).
json runReader(const std::string& path, std::string& why) {
  const std::string err = path + ".stderr";
  const std::string cmd = std::string("timeout 40 '") + TRUSTFLY_NODE_EXE + "' '" +
                          TRUSTFLY_MCAP_JS_READER + "' '" + path + "' 2>'" + err + "'";
  std::FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) {
    why = "popen failed";
    return json();
  }
  std::string out;
  char buf[65536];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
  const int status = ::pclose(pipe);
  std::ifstream e(err);
  std::stringstream es;
  es << e.rdbuf();
  why = "exit status " + std::to_string(status) + ", stdout: " + out.substr(0, 2000) +
        "\nstderr: " + es.str();
  return json::parse(out.substr(0, out.find('\n')), nullptr, false);
}

class McapJsReader : public ::testing::TestWithParam<Compression> {};

TEST_P(McapJsReader, IndexedAndStreamReadsSeeEveryMessage) {
  const std::string modules = std::string(TRUSTFLY_MCAP_NPM_DIR) + "/node_modules";
  if (!std::filesystem::exists(modules + "/@mcap/core") ||
      !std::filesystem::exists(modules + "/@foxglove/wasm-lz4")) {
    GTEST_SKIP() << "npm packages not installed in " << modules
                 << " (test mcap.npm_install; needs the npm registry)";
  }
  setenv("NODE_PATH", modules.c_str(), 1);

  // GIVEN 300 Twists on /cmd_vel and 200 Strings on /chatter, interleaved, in 8 KiB chunks
  const Compression compression = GetParam();
  const auto dir =
      std::filesystem::temp_directory_path() / ("trustfly_mcap_js_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string name = compressionName(compression);
  const std::string path =
      (dir / ("recording_" + (name.empty() ? "none" : name) + ".mcap")).string();
  WriterOptions options;
  options.compression = compression;
  options.chunk_size_bytes = 8 * 1024;
  Writer writer;
  ASSERT_EQ(writer.open(path, options), std::nullopt);
  const std::uint16_t twist =
      writer.addSchema("geometry_msgs/msg/Twist", kSchemaEncodingRos2Msg, kTwistDefinition);
  const std::uint16_t string =
      writer.addSchema("std_msgs/msg/String", kSchemaEncodingRos2Msg, "string data\n");
  const std::map<std::string, std::string> metadata = {{kOfferedQosProfilesKey, kQos}};
  const std::uint16_t cmd_vel = writer.addChannel(twist, "/cmd_vel", kMessageEncodingCdr, metadata);
  const std::uint16_t chatter =
      writer.addChannel(string, "/chatter", kMessageEncodingCdr, metadata);
  ASSERT_NE(cmd_vel, 0) << writer.error();
  ASSERT_NE(chatter, 0) << writer.error();
  const std::uint64_t t0_ns = 1'700'000'000'000'000'000ull;
  std::map<std::pair<int, std::uint32_t>, std::string> expected;  // (channel, seq) -> hex
  std::uint32_t twist_seq = 0, string_seq = 0;
  for (int i = 0; i < 500; ++i) {
    const std::uint64_t t = t0_ns + 10'000'000ull * i;  // 100 Hz
    if (i % 5 < 3) {
      const auto b = twistCdr(0.5 * twist_seq, -0.25 * twist_seq);
      ASSERT_TRUE(writer.write(cmd_vel, ++twist_seq, t, t - 1000, b.data(), b.size()));
      expected[{cmd_vel, twist_seq}] = hex(b);
    } else {
      const auto b = stringCdr("hello " + std::to_string(string_seq));
      ASSERT_TRUE(writer.write(chatter, ++string_seq, t, t - 1000, b.data(), b.size()));
      expected[{chatter, string_seq}] = hex(b);
    }
  }
  ASSERT_EQ(writer.close(), std::nullopt);
  const WriterStats stats = writer.stats();
  ASSERT_GT(stats.chunk_count, 2u);

  // WHEN Foxglove's reader reads it
  std::string why;
  const json r = runReader(path, why);
  ASSERT_TRUE(r.is_object()) << why;
  ASSERT_FALSE(r.contains("error")) << r.dump(1).substr(0, 3000);

  // THEN the summary says what was written
  EXPECT_EQ(r["header"]["profile"], "ros2");
  EXPECT_EQ(r["header"]["library"], "trustfly");
  const json& s = r["statistics"];
  ASSERT_TRUE(s.is_object()) << "no Statistics record";
  EXPECT_EQ(s["messageCount"], "500");
  EXPECT_EQ(s["schemaCount"], 2);
  EXPECT_EQ(s["channelCount"], 2);
  EXPECT_EQ(s["attachmentCount"], 0);
  EXPECT_EQ(s["metadataCount"], 0);
  EXPECT_EQ(s["chunkCount"], stats.chunk_count);
  EXPECT_EQ(s["messageStartTime"], std::to_string(t0_ns));
  EXPECT_EQ(s["messageEndTime"], std::to_string(t0_ns + 10'000'000ull * 499));
  EXPECT_EQ(s["channelMessageCounts"][std::to_string(cmd_vel)], "300");
  EXPECT_EQ(s["channelMessageCounts"][std::to_string(chatter)], "200");
  EXPECT_EQ(r["summaryOffsetOpcodes"], json::array({3, 4, 8, 11}));
  EXPECT_NE(r["dataSectionCrc"], 0);
  ASSERT_EQ(r["channels"].size(), 2u);
  for (const json& c : r["channels"]) {
    EXPECT_EQ(c["messageEncoding"], "cdr");
    EXPECT_EQ(c["metadata"][kOfferedQosProfilesKey], kQos);
  }
  ASSERT_EQ(r["schemas"].size(), 2u);
  EXPECT_EQ(r["schemas"][0]["encoding"], "ros2msg");
  ASSERT_EQ(r["chunkIndexes"].size(), stats.chunk_count);
  for (const json& ci : r["chunkIndexes"]) {
    EXPECT_EQ(ci["compression"], name);
    if (compression != Compression::kNone) {
      EXPECT_LT(std::stoull(ci["compressedSize"].get<std::string>()),
                std::stoull(ci["uncompressedSize"].get<std::string>()));
    }
  }
  // AND every message came back through the indexes, in log-time order, byte for byte
  const json& messages = r["messages"];
  ASSERT_EQ(messages.size(), 500u);
  std::uint64_t previous = 0;
  for (const json& m : messages) {
    const std::uint64_t log_time = std::stoull(m["logTime"].get<std::string>());
    EXPECT_GE(log_time, previous);
    previous = log_time;
    EXPECT_EQ(std::stoull(m["publishTime"].get<std::string>()), log_time - 1000);
    const auto key = std::make_pair(m["channelId"].get<int>(), m["sequence"].get<std::uint32_t>());
    ASSERT_EQ(expected.count(key), 1u) << m.dump();
    EXPECT_EQ(m["data"], expected[key]) << m.dump();
    expected.erase(key);
  }
  EXPECT_TRUE(expected.empty()) << "messages not read back: " << expected.size();
  EXPECT_EQ(r["topicCounts"]["/cmd_vel"], 300);
  EXPECT_EQ(r["topicCounts"]["/chatter"], 200);
  EXPECT_EQ(r["reverseCount"], 500);
  EXPECT_EQ(r["reverseOrdered"], true);
  // AND the schemas parse and the first payloads decode to what was written
  EXPECT_TRUE(r["decode_errors"].empty()) << r["decode_errors"].dump();
  EXPECT_EQ(r["decoded"]["/cmd_vel"]["linear"]["x"], 0.0);
  EXPECT_EQ(r["decoded"]["/chatter"]["data"], "hello 0");
  // AND the stream reader walked the file front to back to the closing magic
  EXPECT_EQ(r["streamDone"], true);
  EXPECT_EQ(r["streamCounts"]["Message"], 500);
  EXPECT_EQ(r["streamCounts"]["Schema"], 4) << "2 in the chunks + 2 in the summary";
  EXPECT_EQ(r["streamCounts"]["Channel"], 4);
  EXPECT_EQ(r["streamCounts"]["ChunkIndex"], stats.chunk_count);
  EXPECT_EQ(r["streamCounts"]["Footer"], 1);
  if (!HasFailure()) {
    std::filesystem::remove_all(dir);  // kept on failure, to look at
  } else {
    std::printf("recording kept: %s\n", path.c_str());
  }
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapJsReader,
                         ::testing::Values(Compression::kNone, Compression::kZstd,
                                           Compression::kLz4),
                         [](const ::testing::TestParamInfo<Compression>& param_info) {
                           const std::string n = compressionName(param_info.param);
                           return n.empty() ? std::string("none") : n;
                         });

}  // namespace
}  // namespace trustfly::mcap
