// foxglove.websocket.v1 messages against the spec (docs/spec.md of foxglove/ws-protocol):
// byte layouts of the binary frames, field names of the JSON ops, and refusal of bad input.
#include "trustfly/bridge/protocol.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace trustfly::bridge {
namespace {

using nlohmann::json;

std::vector<unsigned char> bytes(const std::string& s) { return {s.begin(), s.end()}; }

TEST(Protocol, MessageDataIsOpcodeSubscriptionIdTimestampPayloadLittleEndian) {
  // GIVEN subscription 0x04030201, timestamp 0x0807060504030201 ns, payload AA BB
  const unsigned char payload[] = {0xAA, 0xBB};
  const std::string frame = encodeMessageData(0x04030201u, 0x0807060504030201ull, payload, 2);
  // THEN 1 + 4 + 8 header bytes, little-endian, then the payload unchanged
  const std::vector<unsigned char> want = {0x01, 0x01, 0x02, 0x03, 0x04, 0x01, 0x02, 0x03,
                                           0x04, 0x05, 0x06, 0x07, 0x08, 0xAA, 0xBB};
  EXPECT_EQ(bytes(frame), want);
  const auto decoded = decodeMessageData(frame);
  ASSERT_TRUE(decoded);
  EXPECT_EQ(decoded->subscription_id, 0x04030201u);
  EXPECT_EQ(decoded->timestamp_ns, 0x0807060504030201ull);
  EXPECT_EQ(decoded->payload, std::string("\xAA\xBB"));
}

TEST(Protocol, TimeFrameIsOpcodeTwoAndU64Nanoseconds) {
  const std::string frame = encodeTime(1'500'000'000ull);  // 1.5 s = 0x59682F00
  const std::vector<unsigned char> want = {0x02, 0x00, 0x2F, 0x68, 0x59, 0, 0, 0, 0};
  EXPECT_EQ(bytes(frame), want);
  EXPECT_EQ(decodeTime(frame), 1'500'000'000ull);
}

TEST(Protocol, ClientMessageDataIsOpcodeChannelIdPayload) {
  const std::string frame = std::string("\x01\x07\x00\x00\x00", 5) + "xyz";
  const auto decoded = decodeClientMessageData(frame);
  ASSERT_TRUE(decoded);
  EXPECT_EQ(decoded->channel_id, 7u);
  EXPECT_EQ(decoded->payload, "xyz");
  EXPECT_EQ(encodeClientMessageData(7, "xyz"), frame);
}

TEST(Protocol, DecodersRefuseShortFramesAndWrongOpcodes) {
  EXPECT_FALSE(decodeMessageData(std::string("\x01\x00\x00\x00\x00\x00\x00", 7)));
  EXPECT_FALSE(decodeMessageData(std::string(13, '\x02')));
  EXPECT_FALSE(decodeTime(std::string("\x02\x00", 2)));
  EXPECT_FALSE(decodeTime(std::string(9, '\x01')));
  EXPECT_FALSE(decodeClientMessageData(std::string("\x01\x00\x00", 3)));
  EXPECT_FALSE(decodeClientMessageData(std::string("\x02\x00\x00\x00\x00", 5)));
  EXPECT_FALSE(decodeClientMessageData(""));
  // an empty payload is a valid frame
  const auto empty = decodeClientMessageData(std::string("\x01\x05\x00\x00\x00", 5));
  ASSERT_TRUE(empty);
  EXPECT_TRUE(empty->payload.empty());
}

TEST(Protocol, ServerInfoCarriesTheSpecFieldNames) {
  ServerInfo info{"trustfly-bridge", {"clientPublish", "time"}, {"cdr", "json"}, "42"};
  const json j = json::parse(serverInfoJson(info));
  EXPECT_EQ(j.at("op"), "serverInfo");
  EXPECT_EQ(j.at("name"), "trustfly-bridge");
  EXPECT_EQ(j.at("capabilities"), json::array({"clientPublish", "time"}));
  EXPECT_EQ(j.at("supportedEncodings"), json::array({"cdr", "json"}));
  EXPECT_EQ(j.at("sessionId"), "42");
  // without client publishing, supportedEncodings is left out (spec: "only set if ...")
  const json bare = json::parse(serverInfoJson(ServerInfo{"s", {}, {}, ""}));
  EXPECT_FALSE(bare.contains("supportedEncodings"));
  EXPECT_FALSE(bare.contains("sessionId"));
}

TEST(Protocol, AdvertiseStatusAndUnadvertiseCarryTheSpecFieldNames) {
  const Channel c{3, "/trustfly/odom", "cdr", "nav_msgs/msg/Odometry", "ros2msg", "text"};
  const json adv = json::parse(advertiseJson({c}));
  EXPECT_EQ(adv.at("op"), "advertise");
  ASSERT_EQ(adv.at("channels").size(), 1u);
  const json& ch = adv.at("channels")[0];
  EXPECT_EQ(ch.at("id"), 3);
  EXPECT_EQ(ch.at("topic"), "/trustfly/odom");
  EXPECT_EQ(ch.at("encoding"), "cdr");
  EXPECT_EQ(ch.at("schemaName"), "nav_msgs/msg/Odometry");
  EXPECT_EQ(ch.at("schemaEncoding"), "ros2msg");
  EXPECT_EQ(ch.at("schema"), "text");
  EXPECT_EQ(ch.size(), 6u);

  const json st = json::parse(statusJson(StatusLevel::kError, "bad"));
  EXPECT_EQ(st, json({{"op", "status"}, {"level", 2}, {"message", "bad"}}));
  // invalid UTF-8 quoted from a client is replaced, not thrown
  EXPECT_NO_THROW(json::parse(statusJson(StatusLevel::kError, std::string("op '\xff'"))));

  const json un = json::parse(unadvertiseJson({1, 2}));
  EXPECT_EQ(un, json({{"op", "unadvertise"}, {"channelIds", {1, 2}}}));
}

TEST(Protocol, ParsesTheClientOpsOfTheSpec) {
  const auto sub = parseClientMessage(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":1,"channelId":5}]})");
  const auto& s = std::get<SubscribeOp>(std::get<ClientOp>(sub));
  ASSERT_EQ(s.subscriptions.size(), 2u);
  EXPECT_EQ(s.subscriptions[1].id, 1u);
  EXPECT_EQ(s.subscriptions[1].channel_id, 5u);

  const auto unsub = parseClientMessage(R"({"op":"unsubscribe","subscriptionIds":[0,4294967295]})");
  EXPECT_EQ(std::get<UnsubscribeOp>(std::get<ClientOp>(unsub)).subscription_ids,
            (std::vector<std::uint32_t>{0, 4294967295u}));

  const auto adv = parseClientMessage(
      R"({"op":"advertise","channels":[{"id":1,"topic":"/cmd_vel","encoding":"cdr",)"
      R"("schemaName":"geometry_msgs/msg/Twist","schemaEncoding":"ros2msg"}]})");
  const auto& a = std::get<ClientAdvertiseOp>(std::get<ClientOp>(adv));
  ASSERT_EQ(a.channels.size(), 1u);
  EXPECT_EQ(a.channels[0].topic, "/cmd_vel");
  EXPECT_EQ(a.channels[0].encoding, "cdr");
  EXPECT_EQ(a.channels[0].schema_name, "geometry_msgs/msg/Twist");

  const auto unadv = parseClientMessage(R"({"op":"unadvertise","channelIds":[1]})");
  EXPECT_EQ(std::get<ClientUnadvertiseOp>(std::get<ClientOp>(unadv)).channel_ids,
            std::vector<std::uint32_t>{1});
}

BadInput reasonOf(const std::string& text) {
  const auto r = parseClientMessage(text);
  if (!std::holds_alternative<ParseError>(r)) return BadInput::kCount;
  return std::get<ParseError>(r).reason;
}

TEST(Protocol, BadClientMessagesGiveTheirReasonNeverAnException) {
  EXPECT_EQ(reasonOf("not json"), BadInput::kMalformedJson);
  EXPECT_EQ(reasonOf(""), BadInput::kMalformedJson);
  EXPECT_EQ(reasonOf("[1,2]"), BadInput::kMalformedJson);
  EXPECT_EQ(reasonOf(std::string("{\"op\":\"\xff\xfe\"}")), BadInput::kMalformedJson);
  EXPECT_EQ(reasonOf(R"({"subscriptions":[]})"), BadInput::kMissingField);
  EXPECT_EQ(reasonOf(R"({"op":7})"), BadInput::kWrongType);
  EXPECT_EQ(reasonOf(R"({"op":"fly"})"), BadInput::kUnknownOp);
  EXPECT_EQ(reasonOf(R"({"op":"subscribe"})"), BadInput::kMissingField);
  EXPECT_EQ(reasonOf(R"({"op":"subscribe","subscriptions":{}})"), BadInput::kWrongType);
  EXPECT_EQ(reasonOf(R"({"op":"subscribe","subscriptions":[3]})"), BadInput::kWrongType);
  EXPECT_EQ(reasonOf(R"({"op":"subscribe","subscriptions":[{"id":1}]})"), BadInput::kMissingField);
  EXPECT_EQ(reasonOf(R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})"),
            BadInput::kWrongType);
  EXPECT_EQ(reasonOf(R"({"op":"subscribe","subscriptions":[{"id":1.5,"channelId":1}]})"),
            BadInput::kWrongType);
  EXPECT_EQ(reasonOf(R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})"),
            BadInput::kWrongType);
  EXPECT_EQ(reasonOf(R"({"op":"subscribe","subscriptions":[{"id":"1","channelId":1}]})"),
            BadInput::kWrongType);
  EXPECT_EQ(reasonOf(R"({"op":"unsubscribe","subscriptionIds":["a"]})"), BadInput::kWrongType);
  EXPECT_EQ(reasonOf(R"({"op":"advertise","channels":[{"id":1,"topic":"/cmd_vel"}]})"),
            BadInput::kMissingField);
  EXPECT_EQ(reasonOf(R"({"op":"advertise","channels":[{"id":1,"topic":"/cmd_vel","encoding":"cdr",)"
                     R"("schemaName":"x","schema":5}]})"),
            BadInput::kWrongType);
  // the message names the field
  const auto r = parseClientMessage(R"({"op":"subscribe","subscriptions":[{"id":1}]})");
  EXPECT_NE(std::get<ParseError>(r).message.find("channelId"), std::string::npos);
}

}  // namespace
}  // namespace trustfly::bridge
