// BridgeCore: what a client sees after connecting, subscribing and publishing, and how bad
// input is answered (status, level error, counted) without disturbing the other clients.
#include "trustfly/bridge/bridge_core.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace trustfly::bridge {
namespace {

using nlohmann::json;

std::vector<Channel> twoChannels() {
  return {{1, "/trustfly/odom", "cdr", "nav_msgs/msg/Odometry", "ros2msg", "odom schema"},
          {2, "/clock", "cdr", "rosgraph_msgs/msg/Clock", "ros2msg", "clock schema"}};
}

std::vector<OutgoingFrame> drain(BridgeCore& core, ClientId c) {
  std::vector<OutgoingFrame> out;
  while (auto f = core.pop(c)) out.push_back(std::move(*f));
  return out;
}

json onlyStatus(BridgeCore& core, ClientId c) {
  const auto frames = drain(core, c);
  EXPECT_EQ(frames.size(), 1u);
  if (frames.size() != 1 || frames[0].binary) return json();
  return json::parse(frames[0].bytes);
}

std::uint64_t bad(const BridgeCore& core, BadInput reason) {
  return core.counters().bad_input[static_cast<std::size_t>(reason)];
}

TEST(BridgeCore, NewClientGetsServerInfoThenTheAdvertisement) {
  BridgeCore core(BridgeConfig{}, twoChannels());
  const ClientId c = core.connect();
  const auto frames = drain(core, c);
  ASSERT_EQ(frames.size(), 2u);
  const json info = json::parse(frames[0].bytes);
  EXPECT_EQ(info.at("op"), "serverInfo");
  EXPECT_EQ(info.at("capabilities"), json::array({"clientPublish", "time"}));
  EXPECT_EQ(info.at("supportedEncodings"), json::array({"cdr", "json"}));
  const json adv = json::parse(frames[1].bytes);
  EXPECT_EQ(adv.at("op"), "advertise");
  ASSERT_EQ(adv.at("channels").size(), 2u);
  EXPECT_EQ(adv.at("channels")[0].at("schemaName"), "nav_msgs/msg/Odometry");
  EXPECT_FALSE(frames[0].binary);
  EXPECT_FALSE(frames[1].binary);
}

TEST(BridgeCore, SubscribedClientsGetMessageDataWithTheirOwnSubscriptionId) {
  BridgeCore core(BridgeConfig{}, twoChannels());
  const ClientId a = core.connect(), b = core.connect();
  drain(core, a);
  drain(core, b);
  core.onText(a, R"({"op":"subscribe","subscriptions":[{"id":10,"channelId":1}]})");
  core.onText(b, R"({"op":"subscribe","subscriptions":[{"id":77,"channelId":1},{"id":78,"channelId":2}]})");
  EXPECT_TRUE(drain(core, a).empty());  // a valid subscribe has no answer
  const unsigned char payload[] = {0x00, 0x01, 0x00, 0x00, 0x2A};
  EXPECT_EQ(core.publish(1, 123, payload, sizeof(payload)), 2u);
  EXPECT_EQ(core.publish(2, 124, payload, sizeof(payload)), 1u);
  const auto fa = drain(core, a);
  ASSERT_EQ(fa.size(), 1u);
  const auto da = decodeMessageData(fa[0].bytes);
  ASSERT_TRUE(da);
  EXPECT_TRUE(fa[0].binary);
  EXPECT_EQ(da->subscription_id, 10u);
  EXPECT_EQ(da->timestamp_ns, 123u);
  EXPECT_EQ(da->payload, std::string(reinterpret_cast<const char*>(payload), sizeof(payload)));
  const auto fb = drain(core, b);
  ASSERT_EQ(fb.size(), 2u);
  EXPECT_EQ(decodeMessageData(fb[0].bytes)->subscription_id, 77u);
  EXPECT_EQ(decodeMessageData(fb[1].bytes)->subscription_id, 78u);
  EXPECT_EQ(core.subscribers(1), 2u);

  // after unsubscribe, nothing more for a
  core.onText(a, R"({"op":"unsubscribe","subscriptionIds":[10]})");
  EXPECT_EQ(core.publish(1, 125, payload, sizeof(payload)), 1u);
  EXPECT_TRUE(drain(core, a).empty());
  EXPECT_EQ(core.counters().frames_queued, 4u);
  EXPECT_EQ(core.counters().badInputTotal(), 0u);
}

TEST(BridgeCore, ALateSubscriberGetsTheLatestSampleOfALatchedChannelOnly) {
  BridgeConfig config;
  config.latched_channels = {2};
  BridgeCore core(config, twoChannels());
  const unsigned char first[] = {0x00, 0x01, 0x00, 0x00, 0x01};
  const unsigned char second[] = {0x00, 0x01, 0x00, 0x00, 0x02};
  core.publish(1, 100, first, sizeof(first));
  core.publish(2, 100, first, sizeof(first));
  core.publish(2, 200, second, sizeof(second));  // no client yet: only the latest is kept
  const ClientId c = core.connect();
  drain(core, c);
  core.onText(c, R"({"op":"subscribe","subscriptions":[{"id":5,"channelId":1},{"id":6,"channelId":2}]})");
  const auto frames = drain(core, c);
  ASSERT_EQ(frames.size(), 1u);  // the latched channel's sample, nothing of the volatile one
  const auto d = decodeMessageData(frames[0].bytes);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->subscription_id, 6u);
  EXPECT_EQ(d->timestamp_ns, 200u);
  EXPECT_EQ(d->payload, std::string(reinterpret_cast<const char*>(second), sizeof(second)));
}

TEST(BridgeCore, TimeFramesGoToEveryClient) {
  BridgeCore core(BridgeConfig{}, twoChannels());
  const ClientId a = core.connect();
  drain(core, a);
  EXPECT_EQ(core.publishTime(2'000'000'000ull), 1u);
  const auto f = drain(core, a);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(decodeTime(f[0].bytes), 2'000'000'000ull);
}

TEST(BridgeCore, BadInputIsAnsweredWithAnErrorStatusAndCountedByReason) {
  BridgeCore core(BridgeConfig{}, twoChannels());
  const ClientId c = core.connect();
  drain(core, c);
  struct Case {
    std::string text;
    BadInput reason;
  };
  const std::vector<Case> cases = {
      {"garbage{", BadInput::kMalformedJson},
      {R"({"op":"teleport"})", BadInput::kUnknownOp},
      {R"({"op":"subscribe"})", BadInput::kMissingField},
      {R"({"op":"subscribe","subscriptions":"all"})", BadInput::kWrongType},
      {R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":99}]})", BadInput::kUnknownChannel},
      {R"({"op":"unsubscribe","subscriptionIds":[5]})", BadInput::kUnknownSubscription},
      {R"({"op":"unadvertise","channelIds":[5]})", BadInput::kUnknownClientChannel},
      {R"({"op":"advertise","channels":[{"id":1,"topic":"/tf","encoding":"cdr","schemaName":"x"}]})",
       BadInput::kPublishRefused},
      {R"({"op":"advertise","channels":[{"id":1,"topic":"/cmd_vel","encoding":"protobuf","schemaName":"geometry_msgs/msg/Twist"}]})",
       BadInput::kPublishRefused},
      {R"({"op":"advertise","channels":[{"id":1,"topic":"/cmd_vel","encoding":"cdr","schemaName":"std_msgs/msg/Float64"}]})",
       BadInput::kPublishRefused},
  };
  for (const Case& k : cases) {
    const std::uint64_t before = bad(core, k.reason);
    core.onText(c, k.text);
    const json st = onlyStatus(core, c);
    EXPECT_EQ(st.value("op", ""), "status") << k.text;
    EXPECT_EQ(st.value("level", -1), 2) << k.text;
    EXPECT_EQ(st.value("message", "").rfind(badInputName(k.reason), 0), 0u) << st.dump();
    EXPECT_EQ(bad(core, k.reason), before + 1) << k.text;
  }
  EXPECT_EQ(core.counters().badInputTotal(), cases.size());

  // duplicate subscription id and a second subscription of the same channel
  core.onText(c, R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})");
  core.onText(c, R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":2},{"id":2,"channelId":1},{"id":3,"channelId":2}]})");
  const auto frames = drain(core, c);
  EXPECT_EQ(frames.size(), 2u);
  EXPECT_EQ(bad(core, BadInput::kDuplicateSubscription), 2u);
  EXPECT_EQ(core.subscribers(2), 1u);  // the valid one of the mixed request took effect

  // binary: unknown opcode, too short, unknown client channel
  EXPECT_FALSE(core.onBinary(c, std::string("\x09\x00\x00\x00\x00", 5)));
  EXPECT_FALSE(core.onBinary(c, std::string("\x01\x00", 2)));
  EXPECT_FALSE(core.onBinary(c, encodeClientMessageData(4, encodeTwistCdr({}))));
  EXPECT_EQ(bad(core, BadInput::kBadBinary), 2u);
  EXPECT_EQ(bad(core, BadInput::kUnknownClientChannel), 2u);
  EXPECT_EQ(drain(core, c).size(), 3u);

  // deeply nested JSON (the WebSocket message limit is 1 MiB) is refused, not a stack overflow
  core.onText(c, std::string(200000, '[') + std::string(200000, ']'));
  core.onText(c, R"({"op":"subscribe","subscriptions":)" + std::string(200000, '[') +
                     std::string(200000, ']') + "}");
  EXPECT_EQ(drain(core, c).size(), 2u);

  // input of an unknown client is ignored, not a crash
  core.onText(999, "garbage");
  EXPECT_FALSE(core.onBinary(999, "x"));
}

TEST(BridgeCore, ClientPublishOnCmdVelDecodesCdrAndJsonAndRefusesNonFinite) {
  BridgeCore core(BridgeConfig{}, twoChannels());
  const ClientId c = core.connect();
  drain(core, c);
  core.onText(c, R"({"op":"advertise","channels":[)"
                 R"({"id":1,"topic":"/cmd_vel","encoding":"cdr","schemaName":"geometry_msgs/msg/Twist"},)"
                 R"({"id":2,"topic":"/cmd_vel","encoding":"json","schemaName":"geometry_msgs/msg/Twist"}]})");
  EXPECT_TRUE(drain(core, c).empty());
  const auto cdr = core.onBinary(c, encodeClientMessageData(1, encodeTwistCdr({0.5, 0, 0, 0, 0, 0.1})));
  ASSERT_TRUE(cdr);
  EXPECT_EQ(cdr->topic, "/cmd_vel");
  EXPECT_EQ(cdr->twist.linear_x, 0.5);
  EXPECT_EQ(cdr->twist.angular_z, 0.1);
  const auto js = core.onBinary(c, encodeClientMessageData(2, R"({"linear":{"x":2},"angular":{"z":-1}})"));
  ASSERT_TRUE(js);
  EXPECT_EQ(js->twist.linear_x, 2.0);
  EXPECT_EQ(js->twist.angular_z, -1.0);
  EXPECT_EQ(core.counters().client_publishes, 2u);

  EXPECT_FALSE(core.onBinary(c, encodeClientMessageData(2, R"({"linear":{"x":1e400},"angular":{}})")));
  EXPECT_FALSE(core.onBinary(c, encodeClientMessageData(2, R"({"linear":{"x":1}})")));
  EXPECT_FALSE(core.onBinary(c, encodeClientMessageData(1, "short")));
  EXPECT_EQ(bad(core, BadInput::kBadPayload), 3u);
  const auto frames = drain(core, c);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(json::parse(frames[1].bytes).at("level"), 2);

  // after unadvertise the channel is gone
  core.onText(c, R"({"op":"unadvertise","channelIds":[1]})");
  EXPECT_FALSE(core.onBinary(c, encodeClientMessageData(1, encodeTwistCdr({}))));
  EXPECT_EQ(bad(core, BadInput::kUnknownClientChannel), 1u);
}

TEST(BridgeCore, ASlowClientLosesItsOldestDataOnlyAndTheOthersNothing) {
  BridgeConfig config;
  config.queue = OutgoingQueueConfig{8, 1u << 20};
  BridgeCore core(config, twoChannels());
  const ClientId slow = core.connect(), fast = core.connect();
  core.onText(slow, R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})");
  core.onText(fast, R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})");
  drain(core, fast);
  const unsigned char p[] = {1, 2, 3};
  for (std::uint64_t i = 0; i < 100; ++i) {
    core.publish(1, i, p, sizeof(p));
    EXPECT_EQ(drain(core, fast).size(), 1u);
  }
  // slow: serverInfo + advertise kept, then the 6 newest samples
  const auto frames = drain(core, slow);
  ASSERT_EQ(frames.size(), 8u);
  EXPECT_EQ(json::parse(frames[0].bytes).at("op"), "serverInfo");
  EXPECT_EQ(json::parse(frames[1].bytes).at("op"), "advertise");
  EXPECT_EQ(decodeMessageData(frames[2].bytes)->timestamp_ns, 94u);
  EXPECT_EQ(decodeMessageData(frames[7].bytes)->timestamp_ns, 99u);
  EXPECT_EQ(core.counters().frames_dropped, 94u);
  EXPECT_EQ(core.counters().frames_queued, 200u);
  const std::string summary = core.summary();
  EXPECT_NE(summary.find("frames_dropped=94"), std::string::npos) << summary;
  EXPECT_NE(summary.find("bad_malformed_json=0"), std::string::npos) << summary;
}

}  // namespace
}  // namespace trustfly::bridge
