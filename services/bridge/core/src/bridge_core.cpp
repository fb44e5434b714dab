#include "trustfly/bridge/bridge_core.hpp"

#include "trustfly/bridge/ros2_schemas.hpp"

#include <algorithm>
#include <cstdio>
#include <type_traits>

namespace trustfly::bridge {

std::uint64_t BridgeCounters::badInputTotal() const {
  std::uint64_t total = 0;
  for (std::uint64_t n : bad_input) total += n;
  return total;
}

BridgeCore::BridgeCore(BridgeConfig config, std::vector<Channel> channels)
    : config_(std::move(config)), channels_(std::move(channels)) {
  for (std::uint32_t id : config_.latched_channels) latched_[id];
}

ClientId BridgeCore::connect() {
  std::lock_guard<std::mutex> lock(mutex_);
  const ClientId id = next_client_++;
  Client& client = clients_.emplace(id, Client(config_.queue)).first->second;
  ServerInfo info;
  info.name = config_.server_name;
  info.session_id = config_.session_id;
  if (!config_.publishable.empty()) {
    info.capabilities.push_back("clientPublish");
    info.supported_encodings = config_.publish_encodings;
  }
  if (config_.time_capability) info.capabilities.push_back("time");
  queueText(client, serverInfoJson(info));
  queueText(client, advertiseJson(channels_));
  ++counters_.clients_total;
  counters_.clients_connected = clients_.size();
  return id;
}

void BridgeCore::disconnect(ClientId client) {
  std::lock_guard<std::mutex> lock(mutex_);
  clients_.erase(client);
  counters_.clients_connected = clients_.size();
}

void BridgeCore::queueText(Client& client, std::string text) {
  counters_.frames_dropped += client.queue.push(OutgoingFrame{false, false, std::move(text)});
}

void BridgeCore::refuse(Client& client, BadInput reason, const std::string& message) {
  ++counters_.bad_input[static_cast<std::size_t>(reason)];
  queueText(client, statusJson(StatusLevel::kError, std::string(badInputName(reason)) + ": " + message));
}

const Channel* BridgeCore::findChannel(std::uint32_t id) const {
  for (const Channel& c : channels_) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

const PublishableTopic* BridgeCore::findPublishable(const std::string& topic) const {
  for (const PublishableTopic& p : config_.publishable) {
    if (p.topic == topic) return &p;
  }
  return nullptr;
}

void BridgeCore::onText(ClientId id, std::string_view text) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = clients_.find(id);
  if (it == clients_.end()) return;
  Client& client = it->second;
  auto parsed = parseClientMessage(text);
  if (const auto* error = std::get_if<ParseError>(&parsed)) {
    refuse(client, error->reason, error->message);
    return;
  }
  std::visit([&](const auto& op) { handle(client, op); }, std::get<ClientOp>(parsed));
}

void BridgeCore::handle(Client& client, const SubscribeOp& op) {
  // Each subscription is checked on its own: the valid ones of a mixed request take effect.
  for (const Subscription& s : op.subscriptions) {
    if (findChannel(s.channel_id) == nullptr) {
      refuse(client, BadInput::kUnknownChannel,
             "subscribe: channel " + std::to_string(s.channel_id) + " was not advertised");
      continue;
    }
    if (client.subscription_channel.count(s.id) != 0) {
      refuse(client, BadInput::kDuplicateSubscription,
             "subscribe: subscription id " + std::to_string(s.id) + " is already in use");
      continue;
    }
    if (client.channel_subscription.count(s.channel_id) != 0) {
      refuse(client, BadInput::kDuplicateSubscription,
             "subscribe: channel " + std::to_string(s.channel_id) +
                 " is already subscribed (subscription " +
                 std::to_string(client.channel_subscription.at(s.channel_id)) + ")");
      continue;
    }
    if (client.subscription_channel.size() >= config_.max_subscriptions) {
      refuse(client, BadInput::kWrongType,
             "subscribe: more than " + std::to_string(config_.max_subscriptions) + " subscriptions");
      continue;
    }
    client.subscription_channel[s.id] = s.channel_id;
    client.channel_subscription[s.channel_id] = s.id;
    const auto latched = latched_.find(s.channel_id);
    if (latched != latched_.end() && latched->second.present) {
      const LatchedSample& last = latched->second;
      counters_.frames_dropped += client.queue.push(OutgoingFrame{
          true, true,
          encodeMessageData(s.id, last.timestamp_ns, last.payload.data(), last.payload.size())});
      ++counters_.frames_queued;
    }
  }
}

void BridgeCore::handle(Client& client, const UnsubscribeOp& op) {
  for (std::uint32_t sub : op.subscription_ids) {
    const auto it = client.subscription_channel.find(sub);
    if (it == client.subscription_channel.end()) {
      refuse(client, BadInput::kUnknownSubscription,
             "unsubscribe: subscription " + std::to_string(sub) + " does not exist");
      continue;
    }
    client.channel_subscription.erase(it->second);
    client.subscription_channel.erase(it);
  }
}

void BridgeCore::handle(Client& client, const ClientAdvertiseOp& op) {
  for (const ClientChannel& c : op.channels) {
    const PublishableTopic* topic = findPublishable(c.topic);
    if (topic == nullptr) {
      std::string accepted;
      for (const PublishableTopic& p : config_.publishable) {
        accepted += (accepted.empty() ? "" : ", ") + p.topic;
      }
      refuse(client, BadInput::kPublishRefused,
             "advertise: topic '" + c.topic + "' does not accept client messages (accepted: " +
                 (accepted.empty() ? "none" : accepted) + ")");
      continue;
    }
    if (std::find(config_.publish_encodings.begin(), config_.publish_encodings.end(),
                  c.encoding) == config_.publish_encodings.end()) {
      refuse(client, BadInput::kPublishRefused,
             "advertise: encoding '" + c.encoding + "' of channel " + std::to_string(c.id) +
                 " is not one of the supportedEncodings");
      continue;
    }
    // The schema must be the topic's type; a JSON channel may leave schemaName empty.
    if (shortTypeName(c.schema_name) != shortTypeName(topic->schema_name) &&
        !(c.encoding == "json" && c.schema_name.empty())) {
      refuse(client, BadInput::kPublishRefused,
             "advertise: topic '" + c.topic + "' carries " + topic->schema_name + ", not '" +
                 c.schema_name + "'");
      continue;
    }
    if (client.client_channels.count(c.id) == 0 &&
        client.client_channels.size() >= config_.max_client_channels) {
      refuse(client, BadInput::kPublishRefused,
             "advertise: more than " + std::to_string(config_.max_client_channels) +
                 " client channels");
      continue;
    }
    client.client_channels[c.id] = c;
  }
}

void BridgeCore::handle(Client& client, const ClientUnadvertiseOp& op) {
  for (std::uint32_t id : op.channel_ids) {
    if (client.client_channels.erase(id) == 0) {
      refuse(client, BadInput::kUnknownClientChannel,
             "unadvertise: client channel " + std::to_string(id) + " was not advertised");
    }
  }
}

std::optional<ClientPublish> BridgeCore::onBinary(ClientId id, std::string_view frame) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = clients_.find(id);
  if (it == clients_.end()) return std::nullopt;
  Client& client = it->second;
  const auto data = decodeClientMessageData(frame);
  if (!data) {
    char text[96];
    std::snprintf(text, sizeof(text),
                  "binary message of %zu bytes is not Client Message Data (opcode 0x01, u32 "
                  "channel id, payload)",
                  frame.size());
    refuse(client, BadInput::kBadBinary, text);
    return std::nullopt;
  }
  const auto channel = client.client_channels.find(data->channel_id);
  if (channel == client.client_channels.end()) {
    refuse(client, BadInput::kUnknownClientChannel,
           "message data on client channel " + std::to_string(data->channel_id) +
               ", which was not advertised");
    return std::nullopt;
  }
  const auto decoded = channel->second.encoding == "cdr" ? decodeTwistCdr(data->payload)
                                                         : decodeTwistJson(data->payload);
  if (const auto* error = std::get_if<std::string>(&decoded)) {
    refuse(client, BadInput::kBadPayload,
           "client channel " + std::to_string(data->channel_id) + " (" + channel->second.topic +
               "): " + *error);
    return std::nullopt;
  }
  ++counters_.client_publishes;
  return ClientPublish{channel->second.topic, std::get<TwistInput>(decoded)};
}

std::size_t BridgeCore::publish(std::uint32_t channel_id, std::uint64_t timestamp_ns,
                                const std::uint8_t* payload, std::size_t size) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counters_.messages_in;
  if (const auto latched = latched_.find(channel_id); latched != latched_.end()) {
    latched->second.timestamp_ns = timestamp_ns;
    latched->second.payload.assign(payload, payload + size);
    latched->second.present = true;
  }
  std::size_t n = 0;
  for (auto& [id, client] : clients_) {
    const auto sub = client.channel_subscription.find(channel_id);
    if (sub == client.channel_subscription.end()) continue;
    counters_.frames_dropped += client.queue.push(
        OutgoingFrame{true, true, encodeMessageData(sub->second, timestamp_ns, payload, size)});
    ++counters_.frames_queued;
    ++n;
  }
  return n;
}

std::size_t BridgeCore::publishTime(std::uint64_t timestamp_ns) {
  if (!config_.time_capability) return 0;
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string frame = encodeTime(timestamp_ns);
  for (auto& [id, client] : clients_) {
    counters_.frames_dropped += client.queue.push(OutgoingFrame{true, true, frame});
    ++counters_.time_frames_queued;
  }
  return clients_.size();
}

std::optional<OutgoingFrame> BridgeCore::pop(ClientId id) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = clients_.find(id);
  if (it == clients_.end()) return std::nullopt;
  return it->second.queue.pop();
}

std::size_t BridgeCore::queued(ClientId id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = clients_.find(id);
  return it == clients_.end() ? 0 : it->second.queue.size();
}

std::size_t BridgeCore::subscribers(std::uint32_t channel_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::size_t n = 0;
  for (const auto& [id, client] : clients_) n += client.channel_subscription.count(channel_id);
  return n;
}

BridgeCounters BridgeCore::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

std::string BridgeCore::summary() const {
  const BridgeCounters c = counters();
  std::string out = "clients=" + std::to_string(c.clients_connected) +
                    " clients_total=" + std::to_string(c.clients_total) +
                    " messages_in=" + std::to_string(c.messages_in) +
                    " frames_queued=" + std::to_string(c.frames_queued) +
                    " time_frames_queued=" + std::to_string(c.time_frames_queued) +
                    " frames_dropped=" + std::to_string(c.frames_dropped) +
                    " client_publishes=" + std::to_string(c.client_publishes) +
                    " bad_input=" + std::to_string(c.badInputTotal());
  for (std::size_t i = 0; i < c.bad_input.size(); ++i) {
    out += std::string(" bad_") + badInputName(static_cast<BadInput>(i)) + "=" +
           std::to_string(c.bad_input[i]);
  }
  return out;
}

}  // namespace trustfly::bridge
