// The bridge's protocol state, independent of sockets and DDS: the advertised channels, every
// connected client's subscriptions, client channels and bounded outgoing queue, and the
// counters of what was forwarded, dropped and refused.
//
// Threads: every method locks one mutex, so the DDS side (publish, publishTime) and the socket
// side (connect, onText, onBinary, pop) may call from different threads. publish() only
// encodes and queues: a slow client never blocks it, it loses its oldest data frames instead
// (OutgoingQueue). Bad client input never throws: it is answered with a status message of level
// error on that client's queue and counted by reason (protocol.hpp BadInput).
#pragma once

#include "trustfly/bridge/outgoing_queue.hpp"
#include "trustfly/bridge/protocol.hpp"
#include "trustfly/bridge/cdr_messages.hpp"

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace trustfly::bridge {

// A topic clients may publish on (clientPublish), with the schema it must carry.
struct PublishableTopic {
  std::string topic;        // "/cmd_vel"
  std::string schema_name;  // "geometry_msgs/msg/Twist" ("geometry_msgs/Twist" accepted too)
};

struct BridgeConfig {
  std::string server_name{"trustfly-bridge"};
  std::string session_id;                   // serverInfo.sessionId (e.g. the start time)
  std::vector<PublishableTopic> publishable{{"/cmd_vel", "geometry_msgs/msg/Twist"}};
  std::vector<std::string> publish_encodings{"cdr", "json"};
  bool time_capability{true};               // Time frames are sent (from /clock)
  OutgoingQueueConfig queue;
  std::size_t max_client_channels{64};      // per client
  std::size_t max_subscriptions{256};       // per client
  // Channels whose DDS topic is latched (transient local): their latest sample is kept and
  // queued to every client that subscribes later, as a late DDS reader would get it.
  std::vector<std::uint32_t> latched_channels;
};

using ClientId = std::uint64_t;

// A decoded client publish the node hands to DDS.
struct ClientPublish {
  std::string topic;
  TwistInput twist;
};

struct BridgeCounters {
  std::uint64_t clients_connected{0};  // now
  std::uint64_t clients_total{0};      // since start
  std::uint64_t messages_in{0};        // samples handed to publish()
  std::uint64_t frames_queued{0};      // Message Data frames queued (one per subscribed client)
  std::uint64_t time_frames_queued{0};
  std::uint64_t frames_dropped{0};     // dropped from full client queues (data and control)
  std::uint64_t client_publishes{0};   // decoded client messages handed to DDS
  std::array<std::uint64_t, static_cast<std::size_t>(BadInput::kCount)> bad_input{};
  std::uint64_t badInputTotal() const;
};

class BridgeCore {
 public:
  BridgeCore(BridgeConfig config, std::vector<Channel> channels);

  // A new client: queues serverInfo and the advertisement of every channel.
  ClientId connect();
  void disconnect(ClientId client);

  // One text / binary WebSocket message of the client. A valid client Message Data on an
  // advertised publishable channel returns the decoded publish; everything refused queues a
  // status message (level error) and is counted.
  void onText(ClientId client, std::string_view text);
  std::optional<ClientPublish> onBinary(ClientId client, std::string_view frame);

  // One sample of a channel (its serialized bytes, e.g. CDR with the encapsulation header):
  // queues a Message Data frame for every client subscribed to it (and keeps it when the
  // channel is latched). Returns how many.
  std::size_t publish(std::uint32_t channel_id, std::uint64_t timestamp_ns,
                      const std::uint8_t* payload, std::size_t size);
  // Queues a Time frame for every client (when the time capability is on).
  std::size_t publishTime(std::uint64_t timestamp_ns);

  // The client's next outgoing frame, if any.
  std::optional<OutgoingFrame> pop(ClientId client);
  std::size_t queued(ClientId client) const;
  // Subscribers of a channel, over all clients (the node subscribes DDS lazily if it wants).
  std::size_t subscribers(std::uint32_t channel_id) const;

  const std::vector<Channel>& channels() const { return channels_; }
  BridgeCounters counters() const;
  // "clients=1 clients_total=3 messages_in=... bad_malformed_json=..." (status file counters).
  std::string summary() const;

 private:
  struct Client {
    explicit Client(OutgoingQueueConfig q) : queue(q) {}
    std::map<std::uint32_t, std::uint32_t> subscription_channel;  // sub id -> channel id
    std::map<std::uint32_t, std::uint32_t> channel_subscription;  // channel id -> sub id
    std::map<std::uint32_t, ClientChannel> client_channels;
    OutgoingQueue queue;
  };

  void queueText(Client& client, std::string text);
  void refuse(Client& client, BadInput reason, const std::string& message);
  const Channel* findChannel(std::uint32_t id) const;
  const PublishableTopic* findPublishable(const std::string& topic) const;
  void handle(Client& client, const SubscribeOp& op);
  void handle(Client& client, const UnsubscribeOp& op);
  void handle(Client& client, const ClientAdvertiseOp& op);
  void handle(Client& client, const ClientUnadvertiseOp& op);

  struct LatchedSample {
    std::uint64_t timestamp_ns{0};
    std::vector<std::uint8_t> payload;
    bool present{false};
  };

  const BridgeConfig config_;
  const std::vector<Channel> channels_;
  mutable std::mutex mutex_;
  std::map<std::uint32_t, LatchedSample> latched_;  // channel id -> latest sample
  std::map<ClientId, Client> clients_;
  ClientId next_client_{1};
  BridgeCounters counters_;
};

}  // namespace trustfly::bridge
