// The Foxglove WebSocket protocol, subprotocol "foxglove.websocket.v1" (public spec:
// docs/spec.md of foxglove/ws-protocol): the JSON text operations and the binary frames the
// bridge sends and accepts. Pure functions, no sockets, no DDS.
//
// Binary frames (every integer little-endian):
//   server Message Data   0x01 | u32 subscription id | u64 receive timestamp (ns) | payload
//   server Time           0x02 | u64 timestamp (ns)
//   client Message Data   0x01 | u32 client channel id | payload
// JSON ops built here: serverInfo, status, advertise, unadvertise. Parsed here (client):
// subscribe, unsubscribe, advertise (client channels), unadvertise (client channels).
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace trustfly::bridge {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

inline constexpr std::uint8_t kOpMessageData = 0x01;        // server -> client
inline constexpr std::uint8_t kOpTime = 0x02;               // server -> client
inline constexpr std::uint8_t kOpClientMessageData = 0x01;  // client -> server
inline constexpr std::size_t kMessageDataHeaderBytes = 1 + 4 + 8;
inline constexpr std::size_t kTimeFrameBytes = 1 + 8;
inline constexpr std::size_t kClientMessageDataHeaderBytes = 1 + 4;

enum class StatusLevel : int { kInfo = 0, kWarning = 1, kError = 2 };

// A server channel, as announced in "advertise".
struct Channel {
  std::uint32_t id{0};
  std::string topic;            // ROS 2 name, e.g. "/trustfly/odom"
  std::string encoding;         // "cdr"
  std::string schema_name;      // "nav_msgs/msg/Odometry"
  std::string schema_encoding;  // "ros2msg"
  std::string schema;           // the ros2msg text with its dependencies
};

// A channel a client announced with its own "advertise" (capability clientPublish).
struct ClientChannel {
  std::uint32_t id{0};
  std::string topic;
  std::string encoding;     // one of serverInfo.supportedEncodings
  std::string schema_name;  // e.g. "geometry_msgs/msg/Twist"
};

struct ServerInfo {
  std::string name;
  std::vector<std::string> capabilities;         // "clientPublish", "time"
  std::vector<std::string> supported_encodings;  // only sent when non-empty
  std::string session_id;                        // only sent when non-empty
};

// ---- JSON the server sends (each returns the serialized text message) ----------------------
std::string serverInfoJson(const ServerInfo& info);
std::string statusJson(StatusLevel level, const std::string& message);
std::string advertiseJson(const std::vector<Channel>& channels);
std::string unadvertiseJson(const std::vector<std::uint32_t>& channel_ids);

// ---- Binary frames -------------------------------------------------------------------------
// Message Data: header (13 bytes) followed by the payload, as one string of bytes.
std::string encodeMessageData(std::uint32_t subscription_id, std::uint64_t timestamp_ns,
                              const std::uint8_t* payload, std::size_t payload_size);
std::string encodeTime(std::uint64_t timestamp_ns);

struct MessageDataFrame {
  std::uint32_t subscription_id{0};
  std::uint64_t timestamp_ns{0};
  std::string_view payload;  // points into the decoded buffer
};
// Decoders return nullopt on a wrong opcode or a frame too short (never throw).
std::optional<MessageDataFrame> decodeMessageData(std::string_view frame);
std::optional<std::uint64_t> decodeTime(std::string_view frame);

struct ClientMessageData {
  std::uint32_t channel_id{0};
  std::string_view payload;
};
std::optional<ClientMessageData> decodeClientMessageData(std::string_view frame);
std::string encodeClientMessageData(std::uint32_t channel_id, std::string_view payload);

// ---- JSON the client sends -----------------------------------------------------------------
// Why a client message was refused; each reason has its own counter in the bridge.
enum class BadInput : int {
  kMalformedJson = 0,       // not JSON, or not an object
  kUnknownOp,               // "op" names no operation the server supports
  kMissingField,            // a required field is absent
  kWrongType,               // a field has the wrong JSON type or is out of range
  kUnknownChannel,          // subscribe to a channel the server never advertised
  kUnknownSubscription,     // unsubscribe of an id the client does not hold
  kDuplicateSubscription,   // subscription id already in use, or channel already subscribed
  kBadBinary,               // binary frame with an unknown opcode or too short
  kUnknownClientChannel,    // client data or unadvertise on a channel it did not advertise
  kPublishRefused,          // client advertise of a topic / encoding / schema not accepted
  kBadPayload,              // client data that does not decode, or holds non-finite values
  kCount
};
const char* badInputName(BadInput reason);  // snake_case, for the status file's counters

struct Subscription {
  std::uint32_t id{0};
  std::uint32_t channel_id{0};
};
struct SubscribeOp {
  std::vector<Subscription> subscriptions;
};
struct UnsubscribeOp {
  std::vector<std::uint32_t> subscription_ids;
};
struct ClientAdvertiseOp {
  std::vector<ClientChannel> channels;
};
struct ClientUnadvertiseOp {
  std::vector<std::uint32_t> channel_ids;
};
using ClientOp = std::variant<SubscribeOp, UnsubscribeOp, ClientAdvertiseOp, ClientUnadvertiseOp>;

struct ParseError {
  BadInput reason{BadInput::kMalformedJson};
  std::string message;  // names the op and field
};

// Parses one text message of a client. Unknown ops, missing fields and wrong types give a
// ParseError (never an exception). Ids must be integers in [0, 2^32).
std::variant<ClientOp, ParseError> parseClientMessage(std::string_view text);

}  // namespace trustfly::bridge
