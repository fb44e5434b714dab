// trustfly-bridge as a child process on its own DDS domain, loopback only. The test plays the
// simulator (writes /trustfly/odom and /clock), the operator (reads /cmd_vel) and a Foxglove
// client (a websocketpp client speaking foxglove.websocket.v1): it checks serverInfo, the
// advertisement with its ros2msg schema, Message Data frames whose CDR payload decodes to the
// values published, Time frames from /clock, clientPublish on /cmd_vel in CDR and JSON reaching
// DDS, that garbage and unknown ids get error statuses while the bridge keeps serving, that a
// late client still gets the latched forest, and that plain HTTP GETs on the same port get the
// pilot station's files and nothing outside their folder.
#include "child_process.hpp"
#include "trustfly/bridge/cdr_messages.hpp"
#include "trustfly/bridge/protocol.hpp"
#include "trustfly/dds/endpoint.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace trustfly::bridge {
namespace {

using nlohmann::json;
using SteadyClock = std::chrono::steady_clock;
using bridge_test::Child;

// Not used by any other test (grep the suite for domain ids; supervisor/domains.py leaves
// 60-64, 92, 110-125 and 150-229 to fixed tests and allocates 30-59 and 126-149).
constexpr int kDomain = 93;

// A minimal Foxglove client: every received message kept in order, text and binary apart.
class FoxgloveClient {
 public:
  using WsClient = websocketpp::client<websocketpp::config::asio_client>;
  struct Message {
    bool binary;
    std::string bytes;
  };

  bool connect(const std::string& url, double timeout_s) {
    client_.clear_access_channels(websocketpp::log::alevel::all);
    client_.clear_error_channels(websocketpp::log::elevel::all);
    client_.init_asio();
    client_.set_open_handler([this](websocketpp::connection_hdl) {
      std::lock_guard<std::mutex> lock(mutex_);
      open_ = true;
      cv_.notify_all();
    });
    client_.set_message_handler([this](websocketpp::connection_hdl, WsClient::message_ptr msg) {
      std::lock_guard<std::mutex> lock(mutex_);
      messages_.push_back({msg->get_opcode() == websocketpp::frame::opcode::binary, msg->get_payload()});
      cv_.notify_all();
    });
    client_.set_close_handler([this](websocketpp::connection_hdl) {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
      cv_.notify_all();
    });
    websocketpp::lib::error_code ec;
    WsClient::connection_ptr con = client_.get_connection(url, ec);
    if (ec) return false;
    con->add_subprotocol(kSubprotocol, ec);
    hdl_ = con->get_handle();
    client_.connect(con);
    thread_ = std::thread([this] { client_.run(); });
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return open_; })) return false;
    subprotocol_ = con->get_response_header("Sec-WebSocket-Protocol");
    return true;
  }
  ~FoxgloveClient() {
    websocketpp::lib::error_code ec;
    client_.close(hdl_, websocketpp::close::status::normal, "", ec);
    client_.stop();
    if (thread_.joinable()) thread_.join();
  }
  void sendText(const std::string& text) {
    websocketpp::lib::error_code ec;
    client_.send(hdl_, text, websocketpp::frame::opcode::text, ec);
    EXPECT_FALSE(ec) << ec.message();
  }
  void sendBinary(const std::string& bytes) {
    websocketpp::lib::error_code ec;
    client_.send(hdl_, bytes, websocketpp::frame::opcode::binary, ec);
    EXPECT_FALSE(ec) << ec.message();
  }
  // Takes (removes) the first message matching pred, waiting up to timeout_s.
  std::optional<Message> take(const std::function<bool(const Message&)>& pred, double timeout_s) {
    std::unique_lock<std::mutex> lock(mutex_);
    std::optional<Message> found;
    cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] {
      for (auto it = messages_.begin(); it != messages_.end(); ++it) {
        if (pred(*it)) {
          found = *it;
          messages_.erase(it);
          return true;
        }
      }
      return false;
    });
    return found;
  }
  std::optional<json> takeOp(const std::string& op, double timeout_s) {
    const auto m = take(
        [&](const Message& msg) {
          if (msg.binary) return false;
          const json j = json::parse(msg.bytes, nullptr, false);
          return j.is_object() && j.value("op", "") == op;
        },
        timeout_s);
    if (!m) return std::nullopt;
    return json::parse(m->bytes);
  }
  const std::string& subprotocol() const { return subprotocol_; }
  bool closed() {
    std::lock_guard<std::mutex> lock(mutex_);
    return closed_;
  }

 private:
  WsClient client_;
  websocketpp::connection_hdl hdl_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Message> messages_;
  bool open_{false}, closed_{false};
  std::string subprotocol_;
};

class BridgeNodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("ROS_LOCALHOST_ONLY", "1", 1);
    unsetenv("TRUSTFLY_DDS_NETWORK");
    unsetenv("TRUSTFLY_DDS_PARTICIPANT_PROFILE");
    status_file_ = ::testing::TempDir() + "bridge_status_" + std::to_string(getpid()) + ".json";
    // A port above the default so a bridge a user runs on 8765 stays untouched; the bridge
    // moves on by itself if this one is taken.
    std::vector<std::string> args = {TRUSTFLY_BRIDGE_EXE, "--domain", std::to_string(kDomain),
                                     "--port", "28765", "--status-file", status_file_,
                                     "--status-period-s", "0.1"};
    args.insert(args.end(), extra_args_.begin(), extra_args_.end());
    child_ = std::make_unique<Child>(args);
    ASSERT_TRUE(child_->waitFor("trustfly-bridge: ready", 30.0)) << child_->out();
    const std::regex re(R"(listening on (ws://127\.0\.0\.1:(\d+)))");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(child_->out(), m, re)) << child_->out();
    url_ = m[1];
    const int port = std::stoi(m[2]);
    EXPECT_GE(port, 28765);
    EXPECT_LE(port, 28785);
    dds::ParticipantOptions po = dds::ParticipantOptions::named("bridge_test");
    po.domain_id = kDomain;
    participant_ = std::make_unique<dds::Participant>(po);
  }
  void TearDown() override {
    participant_.reset();
    std::remove(status_file_.c_str());
  }

  // The bridge's status file (rewritten every 0.1 s), or null while it is being replaced.
  json status() {
    std::ifstream in(status_file_);
    std::stringstream ss;
    ss << in.rdbuf();
    const json j = json::parse(ss.str(), nullptr, false);
    return j.is_object() ? j : json();
  }
  std::uint64_t counter(const std::string& name) {
    const json j = status();
    if (!j.contains("counters")) return 0;
    return j["counters"].value(name, std::uint64_t{0});
  }

  std::uint32_t channelId(const json& advertise, const std::string& topic) {
    for (const json& c : advertise.at("channels")) {
      if (c.at("topic") == topic) return c.at("id").get<std::uint32_t>();
    }
    ADD_FAILURE() << "no channel " << topic;
    return 0;
  }

  // A request answered by a status marks that everything sent before it was handled.
  static void sync(FoxgloveClient& client) {
    client.sendText(R"({"op":"sync-marker"})");
    ASSERT_TRUE(client.takeOp("status", 10.0));
  }

  std::vector<std::string> extra_args_;  // more bridge flags, set by a derived fixture
  std::unique_ptr<Child> child_;
  std::unique_ptr<dds::Participant> participant_;
  std::string url_, status_file_;
};

TEST_F(BridgeNodeTest, ForwardsOdometryAsCdrAndClockAsTimeFrames) {
  FoxgloveClient client;
  ASSERT_TRUE(client.connect(url_, 10.0));
  EXPECT_EQ(client.subprotocol(), kSubprotocol);

  // GIVEN serverInfo and the advertisement with the ros2msg schema
  const auto info = client.takeOp("serverInfo", 10.0);
  ASSERT_TRUE(info);
  EXPECT_EQ(info->at("name"), "trustfly-bridge");
  EXPECT_EQ(info->at("capabilities"), json::array({"clientPublish", "time"}));
  EXPECT_EQ(info->at("supportedEncodings"), json::array({"cdr", "json"}));
  const auto adv = client.takeOp("advertise", 10.0);
  ASSERT_TRUE(adv);
  const std::uint32_t odom = channelId(*adv, "/trustfly/odom");
  const std::uint32_t clock = channelId(*adv, "/clock");
  for (const json& c : adv->at("channels")) {
    if (c.at("id") != odom) continue;
    EXPECT_EQ(c.at("encoding"), "cdr");
    EXPECT_EQ(c.at("schemaName"), "nav_msgs/msg/Odometry");
    EXPECT_EQ(c.at("schemaEncoding"), "ros2msg");
    const std::string schema = c.at("schema");
    EXPECT_EQ(schema.rfind("std_msgs/Header header\n", 0), 0u);
    EXPECT_NE(schema.find(std::string(80, '=') + "\nMSG: geometry_msgs/Quaternion\n"), std::string::npos);
  }
  for (const char* topic : {"/tf", "/trustfly/planned_path", "/trustfly/trust", "/trustfly/cloud"}) {
    channelId(*adv, topic);
  }

  // WHEN the client subscribes and the "simulator" publishes
  client.sendText(json({{"op", "subscribe"},
                        {"subscriptions", {{{"id", 7}, {"channelId", odom}}, {{"id", 8}, {"channelId", clock}}}}})
                      .dump());
  sync(client);
  dds::Writer<nav_msgs::msg::OdometryPubSubType> odom_writer(*participant_, dds::topics::kOdom);
  dds::Writer<rosgraph_msgs::msg::ClockPubSubType> clock_writer(*participant_, dds::topics::kClock);
  ASSERT_TRUE(odom_writer.waitForMatched(1, 20.0));
  ASSERT_TRUE(clock_writer.waitForMatched(1, 20.0));
  rosgraph_msgs::msg::Clock c;
  c.clock().sec(12);
  c.clock().nanosec(500'000'000u);
  ASSERT_TRUE(clock_writer.write(c));
  // the Time frame says 12.5 s
  const auto time = client.take([](const FoxgloveClient::Message& m) { return m.binary && decodeTime(m.bytes); }, 10.0);
  ASSERT_TRUE(time);
  EXPECT_EQ(*decodeTime(time->bytes), 12'500'000'000ull);
  // and the status file reports that sim time
  const auto sim_deadline = SteadyClock::now() + std::chrono::seconds(5);
  double sim_time_s = -1.0;
  while (std::abs(sim_time_s - 12.5) > 1e-9 && SteadyClock::now() < sim_deadline) {
    const json st = status();
    if (st.contains("sim_time_s") && st["sim_time_s"].is_number()) sim_time_s = st["sim_time_s"];
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_NEAR(sim_time_s, 12.5, 1e-9);
  for (int i = 1; i <= 5; ++i) {
    nav_msgs::msg::Odometry o;
    o.header().frame_id("map");
    o.header().stamp().sec(12);
    o.child_frame_id("base_link");
    o.pose().pose().position().x(1.0 * i);
    o.pose().pose().position().y(-0.5 * i);
    o.pose().pose().orientation().w(1.0);
    o.twist().twist().linear().x(0.25 * i);
    ASSERT_TRUE(odom_writer.write(o));
  }

  // THEN five Message Data frames on subscription 7, each a CDR Odometry with those values,
  // stamped with the bridge's /clock time
  nav_msgs::msg::OdometryPubSubType type;
  for (int i = 1; i <= 5; ++i) {
    const auto frame = client.take(
        [](const FoxgloveClient::Message& m) {
          const auto d = m.binary ? decodeMessageData(m.bytes) : std::nullopt;
          return d && d->subscription_id == 7;
        },
        10.0);
    ASSERT_TRUE(frame) << "odometry sample " << i;
    const auto data = decodeMessageData(frame->bytes);
    EXPECT_EQ(data->timestamp_ns, 12'500'000'000ull);
    ASSERT_GE(data->payload.size(), 4u);
    EXPECT_EQ(data->payload.substr(0, 4), std::string("\x00\x01\x00\x00", 4));  // CDR_LE header
    eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(data->payload.size()));
    std::memcpy(payload.data, data->payload.data(), data->payload.size());
    payload.length = static_cast<std::uint32_t>(data->payload.size());
    nav_msgs::msg::Odometry got;
    ASSERT_TRUE(type.deserialize(&payload, &got));
    EXPECT_EQ(got.header().frame_id(), "map");
    EXPECT_EQ(got.child_frame_id(), "base_link");
    EXPECT_EQ(got.pose().pose().position().x(), 1.0 * i);
    EXPECT_EQ(got.pose().pose().position().y(), -0.5 * i);
    EXPECT_EQ(got.twist().twist().linear().x(), 0.25 * i);
  }
  // and the /clock sample itself on subscription 8, decoding to the same time
  const auto clock_frame = client.take(
      [](const FoxgloveClient::Message& m) {
        const auto d = m.binary ? decodeMessageData(m.bytes) : std::nullopt;
        return d && d->subscription_id == 8;
      },
      10.0);
  ASSERT_TRUE(clock_frame);
  EXPECT_EQ(decodeClockCdr(decodeMessageData(clock_frame->bytes)->payload), 12'500'000'000ull);
  EXPECT_EQ(child_->terminate(), 0) << child_->out();
}

TEST_F(BridgeNodeTest, ClientPublishOnCmdVelReachesDdsAndNonFiniteIsRefused) {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<geometry_msgs::msg::Twist> received;
  dds::Reader<geometry_msgs::msg::TwistPubSubType> reader(
      *participant_, dds::topics::kCmdVel, [&](const geometry_msgs::msg::Twist& t) {
        std::lock_guard<std::mutex> lock(mutex);
        received.push_back(t);
        cv.notify_all();
      });
  ASSERT_TRUE(reader.waitForMatched(1, 20.0));
  const auto waitCount = [&](std::size_t n, double timeout_s) {
    std::unique_lock<std::mutex> lock(mutex);
    return cv.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return received.size() >= n; });
  };

  FoxgloveClient client;
  ASSERT_TRUE(client.connect(url_, 10.0));
  ASSERT_TRUE(client.takeOp("advertise", 10.0));
  client.sendText(R"({"op":"advertise","channels":[)"
                  R"({"id":1,"topic":"/cmd_vel","encoding":"cdr","schemaName":"geometry_msgs/msg/Twist","schemaEncoding":"ros2msg"},)"
                  R"({"id":2,"topic":"/cmd_vel","encoding":"json","schemaName":"geometry_msgs/msg/Twist"}]})");
  // CDR, as a ROS 2 client serialises it
  client.sendBinary(encodeClientMessageData(1, encodeTwistCdr({0.75, 0, 0, 0, 0, 0.2})));
  ASSERT_TRUE(waitCount(1, 10.0));
  // JSON
  client.sendBinary(encodeClientMessageData(2, R"({"linear":{"x":-0.5},"angular":{"z":1.0}})"));
  ASSERT_TRUE(waitCount(2, 10.0));
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(received[0].linear().x(), 0.75);
    EXPECT_EQ(received[0].angular().z(), 0.2);
    EXPECT_EQ(received[1].linear().x(), -0.5);
    EXPECT_EQ(received[1].linear().y(), 0.0);
    EXPECT_EQ(received[1].angular().z(), 1.0);
  }
  // non-finite and incomplete commands: refused with an error status, nothing on DDS
  client.sendBinary(encodeClientMessageData(2, R"({"linear":{"x":1e999},"angular":{}})"));
  client.sendBinary(encodeClientMessageData(2, R"({"linear":{"x":1.0}})"));
  client.sendBinary(encodeClientMessageData(1, encodeTwistCdr({0, 0, 0, 0, 0, std::nan("")})));
  for (int i = 0; i < 3; ++i) {
    const auto st = client.takeOp("status", 10.0);
    ASSERT_TRUE(st) << "refusal " << i;
    EXPECT_EQ(st->at("level"), 2);
    EXPECT_EQ(st->at("message").get<std::string>().rfind("bad_payload", 0), 0u) << st->dump();
  }
  // a valid one afterwards still goes through, and only it
  client.sendBinary(encodeClientMessageData(1, encodeTwistCdr({0.1, 0, 0, 0, 0, 0})));
  ASSERT_TRUE(waitCount(3, 10.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  {
    std::lock_guard<std::mutex> lock(mutex);
    ASSERT_EQ(received.size(), 3u);
    EXPECT_EQ(received[2].linear().x(), 0.1);
  }
  EXPECT_EQ(child_->terminate(), 0) << child_->out();
  EXPECT_NE(child_->out().find("client_publishes=3"), std::string::npos) << child_->out();
  EXPECT_NE(child_->out().find("cmd_vel_written=3"), std::string::npos) << child_->out();
  EXPECT_NE(child_->out().find("bad_bad_payload=3"), std::string::npos) << child_->out();
}

TEST_F(BridgeNodeTest, GarbageAndUnknownIdsGetErrorStatusesAndTheBridgeKeepsServing) {
  {
    FoxgloveClient client;
    ASSERT_TRUE(client.connect(url_, 10.0));
    ASSERT_TRUE(client.takeOp("advertise", 10.0));
    client.sendText("this is not json {");
    client.sendBinary(std::string("\xFF\x01\x02", 3));
    client.sendText(R"({"op":"unsubscribe","subscriptionIds":[999]})");
    client.sendText(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":4242}]})");
    client.sendBinary(encodeClientMessageData(55, "x"));
    const std::vector<std::string> reasons = {"malformed_json", "bad_binary", "unknown_subscription",
                                              "unknown_channel", "unknown_client_channel"};
    for (const std::string& reason : reasons) {
      const auto st = client.takeOp("status", 10.0);
      ASSERT_TRUE(st) << reason;
      EXPECT_EQ(st->at("level"), 2);
      EXPECT_EQ(st->at("message").get<std::string>().rfind(reason, 0), 0u) << st->dump();
    }
    EXPECT_TRUE(child_->running());
    EXPECT_FALSE(client.closed());
  }
  // a client connecting without the subprotocol is refused; the bridge serves the next one
  {
    websocketpp::client<websocketpp::config::asio_client> plain;
    plain.clear_access_channels(websocketpp::log::alevel::all);
    plain.clear_error_channels(websocketpp::log::elevel::all);
    plain.init_asio();
    std::atomic<bool> failed{false};
    plain.set_fail_handler([&](websocketpp::connection_hdl) { failed = true; });
    websocketpp::lib::error_code ec;
    auto con = plain.get_connection(url_, ec);
    ASSERT_FALSE(ec);
    plain.connect(con);
    std::thread t([&] { plain.run(); });
    t.join();  // run() returns when the refused handshake ends the only connection
    EXPECT_TRUE(failed.load());
  }
  FoxgloveClient second;
  ASSERT_TRUE(second.connect(url_, 10.0));
  EXPECT_TRUE(second.takeOp("serverInfo", 10.0));
  // the status file counts what was refused, per reason
  const auto deadline = SteadyClock::now() + std::chrono::seconds(5);
  while (counter("bad_input") < 5 && SteadyClock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(counter("bad_input"), 5u);
  EXPECT_EQ(counter("bad_malformed_json"), 1u);
  EXPECT_EQ(counter("bad_unknown_channel"), 1u);
  EXPECT_EQ(counter("handshakes_refused"), 1u);
  EXPECT_EQ(counter("clients_total"), 2u);
  EXPECT_EQ(child_->terminate(), 0) << child_->out();
}

// A client that completes the handshake, subscribes and then never reads: its kernel receive
// buffer is made small, so the bridge's socket buffer and then its queue fill up.
class StalledClient {
 public:
  bool connectAndSubscribe(int port, std::uint32_t channel_id) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    if (fd_ < 0) return false;
    const int small = 4096;
    setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &small, sizeof(small));
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) return false;
    const std::string request =
        "GET / HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
        "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
        "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n";
    if (!sendAll(request)) return false;
    std::string response;
    char c;
    while (response.find("\r\n\r\n") == std::string::npos && ::recv(fd_, &c, 1, 0) == 1) {
      response += c;
    }
    if (response.rfind("HTTP/1.1 101", 0) != 0) return false;
    // one masked text frame (RFC 6455 5.2; client frames must be masked, here with key 0)
    const std::string text = "{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1,\"channelId\":" +
                             std::to_string(channel_id) + "}]}";
    std::string frame = {static_cast<char>(0x81), static_cast<char>(0x80 | text.size())};
    frame.append(4, '\0');
    frame += text;
    return text.size() < 126 && sendAll(frame);
  }
  ~StalledClient() {
    if (fd_ >= 0) close(fd_);
  }

 private:
  bool sendAll(const std::string& s) {
    return ::send(fd_, s.data(), s.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(s.size());
  }
  int fd_{-1};
};

class BridgeSlowClientTest : public BridgeNodeTest {
 protected:
  BridgeSlowClientTest() { extra_args_ = {"--queue-frames", "16"}; }
};

TEST_F(BridgeSlowClientTest, AStalledClientLosesItsOldestFramesAndNeitherDdsNorOthersWait) {
  // GIVEN a client that reads everything and one that stopped reading, both on /trustfly/cloud
  FoxgloveClient fast;
  ASSERT_TRUE(fast.connect(url_, 10.0));
  const auto adv = fast.takeOp("advertise", 10.0);
  ASSERT_TRUE(adv);
  const std::uint32_t cloud = channelId(*adv, "/trustfly/cloud");
  fast.sendText(json({{"op", "subscribe"}, {"subscriptions", {{{"id", 3}, {"channelId", cloud}}}}}).dump());
  sync(fast);
  StalledClient stalled;
  ASSERT_TRUE(stalled.connectAndSubscribe(std::stoi(url_.substr(url_.rfind(':') + 1)), cloud));

  dds::Writer<sensor_msgs::msg::PointCloud2PubSubType> writer(*participant_, dds::topics::kCloud);
  ASSERT_TRUE(writer.waitForMatched(1, 20.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the stalled subscribe lands
  // WHEN 60 clouds of 256 KiB (15 MiB) are written at 30 Hz
  constexpr int kClouds = 60;
  sensor_msgs::msg::PointCloud2 pc;
  pc.header().frame_id("map");
  pc.height(1);
  pc.width(256 * 1024 / 16);
  pc.point_step(16);
  pc.row_step(256 * 1024);
  pc.data().assign(256 * 1024, 0x5A);
  const auto started = SteadyClock::now();
  for (int i = 0; i < kClouds; ++i) {
    pc.header().stamp().sec(i);
    ASSERT_TRUE(writer.write(pc));
    std::this_thread::sleep_for(std::chrono::milliseconds(33));
  }
  // THEN the writer is acknowledged at once (the bridge's reader never waits for a socket) ...
  EXPECT_TRUE(writer.waitForAcknowledgments(10.0));
  const double write_s = std::chrono::duration<double>(SteadyClock::now() - started).count();
  EXPECT_LT(write_s, 15.0);
  // ... the reading client gets every cloud, intact and in order ...
  for (int i = 0; i < kClouds; ++i) {
    const auto m = fast.take(
        [](const FoxgloveClient::Message& msg) {
          const auto d = msg.binary ? decodeMessageData(msg.bytes) : std::nullopt;
          return d && d->subscription_id == 3;
        },
        20.0);
    ASSERT_TRUE(m) << "cloud " << i << " of " << kClouds;
    EXPECT_GT(m->bytes.size(), 256u * 1024u);
  }
  // ... and the stalled one lost frames from its bounded queue, counted in the status file
  const auto deadline = SteadyClock::now() + std::chrono::seconds(5);
  while (counter("frames_dropped") == 0 && SteadyClock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_GT(counter("frames_dropped"), 0u);
  EXPECT_EQ(counter("clients"), 2u);
  sync(fast);  // the bridge still answers
  EXPECT_EQ(child_->terminate(), 0) << child_->out();
}


// One HTTP request on a fresh connection to 127.0.0.1:port; the response up to the bridge's
// close (or 10 s).
std::string httpRequest(int port, const std::string& request) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "";
  timeval tv{10, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string response;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
      ::send(fd, request.data(), request.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(request.size())) {
    char buf[4096];
    ssize_t n;
    while ((n = ::recv(fd, buf, sizeof(buf), 0)) > 0) response.append(buf, static_cast<std::size_t>(n));
  }
  close(fd);
  return response;
}

std::string httpGet(int port, const std::string& target) {
  return httpRequest(port, "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
}

// The pilot station's page served over HTTP on the WebSocket port (--station-dir,
// --station-info): a folder with the page, the bundle and a mapping, and a secret beside it.
class BridgeStationTest : public BridgeNodeTest {
 protected:
  BridgeStationTest() {
    base_ = ::testing::TempDir() + "bridge_station_" + std::to_string(getpid());
    std::filesystem::remove_all(base_);
    std::filesystem::create_directories(base_ + "/station");
    write(base_ + "/station/index.html", kPage);
    write(base_ + "/station/station.js", "window.loaded = true;\n");
    write(base_ + "/station/mapping.json", "{\"send_rate_hz\": 20}\n");
    write(base_ + "/secret.json", "{\"secret\": 42}\n");
    write(base_ + "/info.json", "{\"method\": \"trust-aware\"}\n");
    extra_args_ = {"--station-dir", base_ + "/station", "--station-info", base_ + "/info.json"};
  }
  ~BridgeStationTest() override { std::filesystem::remove_all(base_); }
  static void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
  int port() const { return std::stoi(url_.substr(url_.rfind(':') + 1)); }

  static constexpr const char* kPage = "<!doctype html><title>station</title>\n";
  std::string base_;
};

TEST_F(BridgeStationTest, GetOfThePageReturnsItAndATraversalAttemptIsNotFound) {
  EXPECT_NE(child_->out().find("pilot station on http://127.0.0.1:" + std::to_string(port()) + "/"),
            std::string::npos)
      << child_->out();
  // GET / is the page, with its content type
  const std::string page = httpGet(port(), "/");
  EXPECT_EQ(page.rfind("HTTP/1.1 200", 0), 0u) << page;
  EXPECT_NE(page.find("Content-Type: text/html; charset=utf-8\r\n"), std::string::npos) << page;
  EXPECT_EQ(page.substr(page.find("\r\n\r\n") + 4), kPage);
  // the bundle, the mapping and the mission's station.json likewise
  const std::string bundle = httpGet(port(), "/station.js?v=1");
  EXPECT_EQ(bundle.rfind("HTTP/1.1 200", 0), 0u) << bundle;
  EXPECT_NE(bundle.find("Content-Type: text/javascript; charset=utf-8\r\n"), std::string::npos);
  EXPECT_NE(httpGet(port(), "/mapping.json").find("Content-Type: application/json\r\n"), std::string::npos);
  const std::string info = httpGet(port(), "/station.json");
  EXPECT_NE(info.find("\r\n\r\n{\"method\": \"trust-aware\"}\n"), std::string::npos) << info;

  // WHEN a client tries to leave the folder, or asks for what is not there
  for (const char* target : {"/../secret.json", "/station/../../secret.json", "/%2e%2e/secret.json",
                             "/..%2Fsecret.json", "/.%2e/secret.json", "/missing.html", "/station"}) {
    const std::string r = httpGet(port(), target);
    // THEN 404, and nothing of the secret
    EXPECT_EQ(r.rfind("HTTP/1.1 404", 0), 0u) << target << ": " << r;
    EXPECT_EQ(r.find("42"), std::string::npos) << target;
  }
  // other methods are refused
  const std::string post = httpRequest(
      port(), "POST / HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 0\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(post.rfind("HTTP/1.1 405", 0), 0u) << post;

  // and the WebSocket upgrade on the same port is unchanged
  FoxgloveClient client;
  ASSERT_TRUE(client.connect(url_, 10.0));
  EXPECT_TRUE(client.takeOp("serverInfo", 10.0));
  const auto deadline = SteadyClock::now() + std::chrono::seconds(5);
  while (counter("http_not_found") < 7 && SteadyClock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(counter("http_not_found"), 7u);
  EXPECT_EQ(counter("http_requests"), 12u);
  EXPECT_EQ(counter("station"), 1u);
  EXPECT_EQ(child_->terminate(), 0) << child_->out();
}

TEST_F(BridgeNodeTest, AClientConnectingAfterTheForestWasPublishedStillGetsIt) {
  // GIVEN the latched forest markers written (and received by the bridge) before any client
  dds::Writer<visualization_msgs::msg::MarkerArrayPubSubType> writer(*participant_,
                                                                     dds::topics::kForestMarkers);
  ASSERT_TRUE(writer.waitForMatched(1, 20.0));
  visualization_msgs::msg::MarkerArray markers;
  markers.markers().resize(3);
  for (std::size_t i = 0; i < 3; ++i) markers.markers()[i].id(static_cast<std::int32_t>(i + 1));
  ASSERT_TRUE(writer.write(markers));
  ASSERT_TRUE(writer.waitForAcknowledgments(10.0));
  // WHEN a client connects and subscribes to /trustfly/forest
  FoxgloveClient client;
  ASSERT_TRUE(client.connect(url_, 10.0));
  const auto adv = client.takeOp("advertise", 10.0);
  ASSERT_TRUE(adv);
  const std::uint32_t forest = channelId(*adv, "/trustfly/forest");
  client.sendText(json({{"op", "subscribe"}, {"subscriptions", {{{"id", 4}, {"channelId", forest}}}}}).dump());
  // THEN it gets the markers written before it came
  const auto frame = client.take(
      [](const FoxgloveClient::Message& m) {
        const auto d = m.binary ? decodeMessageData(m.bytes) : std::nullopt;
        return d && d->subscription_id == 4;
      },
      10.0);
  ASSERT_TRUE(frame);
  const auto data = decodeMessageData(frame->bytes);
  visualization_msgs::msg::MarkerArrayPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(data->payload.size()));
  std::memcpy(payload.data, data->payload.data(), data->payload.size());
  payload.length = static_cast<std::uint32_t>(data->payload.size());
  visualization_msgs::msg::MarkerArray got;
  ASSERT_TRUE(type.deserialize(&payload, &got));
  ASSERT_EQ(got.markers().size(), 3u);
  EXPECT_EQ(got.markers()[2].id(), 3);
  EXPECT_EQ(child_->terminate(), 0) << child_->out();
}

}  // namespace
}  // namespace trustfly::bridge
