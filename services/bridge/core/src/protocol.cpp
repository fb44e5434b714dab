#include "trustfly/bridge/protocol.hpp"

#include <limits>

namespace trustfly::bridge {

using nlohmann::json;

namespace {

void putU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}
void putU64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}
std::uint32_t getU32(std::string_view s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}
std::uint64_t getU64(std::string_view s, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}

// A JSON value as an id: an integer in [0, 2^32), else nullopt (floats, negatives, strings).
std::optional<std::uint32_t> asId(const json& v) {
  if (v.is_number_unsigned()) {
    const std::uint64_t u = v.get<std::uint64_t>();
    if (u <= std::numeric_limits<std::uint32_t>::max()) return static_cast<std::uint32_t>(u);
    return std::nullopt;
  }
  if (v.is_number_integer()) {
    const std::int64_t i = v.get<std::int64_t>();
    if (i >= 0 && i <= std::numeric_limits<std::uint32_t>::max()) {
      return static_cast<std::uint32_t>(i);
    }
  }
  return std::nullopt;
}

// A field lookup that reports what is wrong instead of throwing.
class Fields {
 public:
  Fields(const json& object, std::string where) : object_(object), where_(std::move(where)) {}

  // The member, or a ParseError(kMissingField).
  const json* require(const char* name, std::optional<ParseError>& error) const {
    const auto it = object_.find(name);
    if (it == object_.end()) {
      error = ParseError{BadInput::kMissingField, where_ + ": missing field '" + name + "'"};
      return nullptr;
    }
    return &*it;
  }
  std::optional<std::uint32_t> id(const char* name, std::optional<ParseError>& error) const {
    const json* v = require(name, error);
    if (v == nullptr) return std::nullopt;
    const std::optional<std::uint32_t> out = asId(*v);
    if (!out) {
      error = ParseError{BadInput::kWrongType,
                         where_ + ": field '" + name + "' must be an integer in [0, 4294967295]"};
    }
    return out;
  }
  std::optional<std::string> text(const char* name, std::optional<ParseError>& error,
                                  bool optional = false) const {
    const auto it = object_.find(name);
    if (it == object_.end()) {
      if (optional) return std::string();
      error = ParseError{BadInput::kMissingField, where_ + ": missing field '" + name + "'"};
      return std::nullopt;
    }
    if (!it->is_string()) {
      error = ParseError{BadInput::kWrongType, where_ + ": field '" + name + "' must be a string"};
      return std::nullopt;
    }
    return it->get<std::string>();
  }
  const json* array(const char* name, std::optional<ParseError>& error) const {
    const json* v = require(name, error);
    if (v == nullptr) return nullptr;
    if (!v->is_array()) {
      error = ParseError{BadInput::kWrongType, where_ + ": field '" + name + "' must be an array"};
      return nullptr;
    }
    return v;
  }

 private:
  const json& object_;
  std::string where_;
};

ParseError notObject(const std::string& where) {
  return ParseError{BadInput::kWrongType, where + " must be an object"};
}

// ids: an array of integers in [0, 2^32).
std::optional<std::vector<std::uint32_t>> idArray(const Fields& fields, const char* op,
                                                  const char* name,
                                                  std::optional<ParseError>& error) {
  const json* arr = fields.array(name, error);
  if (arr == nullptr) return std::nullopt;
  std::vector<std::uint32_t> ids;
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const json& v = (*arr)[i];
    const std::optional<std::uint32_t> id = asId(v);
    if (!id) {
      error = ParseError{BadInput::kWrongType, std::string(op) + ": " + name + "[" +
                                                   std::to_string(i) +
                                                   "] must be an integer in [0, 4294967295]"};
      return std::nullopt;
    }
    ids.push_back(*id);
  }
  return ids;
}

}  // namespace

const char* badInputName(BadInput reason) {
  switch (reason) {
    case BadInput::kMalformedJson: return "malformed_json";
    case BadInput::kUnknownOp: return "unknown_op";
    case BadInput::kMissingField: return "missing_field";
    case BadInput::kWrongType: return "wrong_type";
    case BadInput::kUnknownChannel: return "unknown_channel";
    case BadInput::kUnknownSubscription: return "unknown_subscription";
    case BadInput::kDuplicateSubscription: return "duplicate_subscription";
    case BadInput::kBadBinary: return "bad_binary";
    case BadInput::kUnknownClientChannel: return "unknown_client_channel";
    case BadInput::kPublishRefused: return "publish_refused";
    case BadInput::kBadPayload: return "bad_payload";
    case BadInput::kCount: break;
  }
  return "unknown";
}

std::string serverInfoJson(const ServerInfo& info) {
  json j = {{"op", "serverInfo"}, {"name", info.name}, {"capabilities", info.capabilities}};
  if (!info.supported_encodings.empty()) j["supportedEncodings"] = info.supported_encodings;
  if (!info.session_id.empty()) j["sessionId"] = info.session_id;
  return j.dump();
}

std::string statusJson(StatusLevel level, const std::string& message) {
  // dump with replacement: a client's bytes quoted in a message may be invalid UTF-8.
  return json{{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}}.dump(
      -1, ' ', false, json::error_handler_t::replace);
}

std::string advertiseJson(const std::vector<Channel>& channels) {
  json list = json::array();
  for (const Channel& c : channels) {
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", c.schema_encoding}});
  }
  return json{{"op", "advertise"}, {"channels", list}}.dump();
}

std::string unadvertiseJson(const std::vector<std::uint32_t>& channel_ids) {
  return json{{"op", "unadvertise"}, {"channelIds", channel_ids}}.dump();
}

std::string encodeMessageData(std::uint32_t subscription_id, std::uint64_t timestamp_ns,
                              const std::uint8_t* payload, std::size_t payload_size) {
  std::string out;
  out.reserve(kMessageDataHeaderBytes + payload_size);
  out.push_back(static_cast<char>(kOpMessageData));
  putU32(out, subscription_id);
  putU64(out, timestamp_ns);
  if (payload_size > 0) out.append(reinterpret_cast<const char*>(payload), payload_size);
  return out;
}

std::string encodeTime(std::uint64_t timestamp_ns) {
  std::string out;
  out.reserve(kTimeFrameBytes);
  out.push_back(static_cast<char>(kOpTime));
  putU64(out, timestamp_ns);
  return out;
}

std::optional<MessageDataFrame> decodeMessageData(std::string_view frame) {
  if (frame.size() < kMessageDataHeaderBytes ||
      static_cast<std::uint8_t>(frame[0]) != kOpMessageData) {
    return std::nullopt;
  }
  return MessageDataFrame{getU32(frame, 1), getU64(frame, 5),
                          frame.substr(kMessageDataHeaderBytes)};
}

std::optional<std::uint64_t> decodeTime(std::string_view frame) {
  if (frame.size() != kTimeFrameBytes || static_cast<std::uint8_t>(frame[0]) != kOpTime) {
    return std::nullopt;
  }
  return getU64(frame, 1);
}

std::optional<ClientMessageData> decodeClientMessageData(std::string_view frame) {
  if (frame.size() < kClientMessageDataHeaderBytes ||
      static_cast<std::uint8_t>(frame[0]) != kOpClientMessageData) {
    return std::nullopt;
  }
  return ClientMessageData{getU32(frame, 1), frame.substr(kClientMessageDataHeaderBytes)};
}

std::string encodeClientMessageData(std::uint32_t channel_id, std::string_view payload) {
  std::string out;
  out.push_back(static_cast<char>(kOpClientMessageData));
  putU32(out, channel_id);
  out.append(payload);
  return out;
}

std::variant<ClientOp, ParseError> parseClientMessage(std::string_view text) {
  const json j = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    return ParseError{BadInput::kMalformedJson, "text message is not valid JSON"};
  }
  if (!j.is_object()) {
    return ParseError{BadInput::kMalformedJson, "text message must be a JSON object with 'op'"};
  }
  std::optional<ParseError> error;
  const Fields top(j, "message");
  const std::optional<std::string> op = top.text("op", error);
  if (!op) return *error;

  const Fields fields(j, *op);
  if (*op == "subscribe") {
    const json* arr = fields.array("subscriptions", error);
    if (arr == nullptr) return *error;
    SubscribeOp out;
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::string where = "subscribe: subscriptions[" + std::to_string(i) + "]";
      if (!(*arr)[i].is_object()) return notObject(where);
      const Fields item((*arr)[i], where);
      const auto id = item.id("id", error);
      if (!id) return *error;
      const auto channel = item.id("channelId", error);
      if (!channel) return *error;
      out.subscriptions.push_back({*id, *channel});
    }
    return ClientOp{out};
  }
  if (*op == "unsubscribe") {
    auto ids = idArray(fields, "unsubscribe", "subscriptionIds", error);
    if (!ids) return *error;
    return ClientOp{UnsubscribeOp{std::move(*ids)}};
  }
  if (*op == "advertise") {
    const json* arr = fields.array("channels", error);
    if (arr == nullptr) return *error;
    ClientAdvertiseOp out;
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::string where = "advertise: channels[" + std::to_string(i) + "]";
      if (!(*arr)[i].is_object()) return notObject(where);
      const Fields item((*arr)[i], where);
      ClientChannel c;
      const auto id = item.id("id", error);
      if (!id) return *error;
      c.id = *id;
      const auto topic = item.text("topic", error);
      if (!topic) return *error;
      const auto encoding = item.text("encoding", error);
      if (!encoding) return *error;
      const auto schema_name = item.text("schemaName", error);
      if (!schema_name) return *error;
      // schema and schemaEncoding are optional; when present they must be strings.
      if (!item.text("schema", error, true) || !item.text("schemaEncoding", error, true)) {
        return *error;
      }
      c.topic = *topic;
      c.encoding = *encoding;
      c.schema_name = *schema_name;
      out.channels.push_back(std::move(c));
    }
    return ClientOp{out};
  }
  if (*op == "unadvertise") {
    auto ids = idArray(fields, "unadvertise", "channelIds", error);
    if (!ids) return *error;
    return ClientOp{ClientUnadvertiseOp{std::move(*ids)}};
  }
  return ParseError{BadInput::kUnknownOp, "unknown op '" + *op + "'"};
}

}  // namespace trustfly::bridge
