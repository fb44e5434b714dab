#include "player_node.hpp"

#include "raw_type.hpp"
#include "ros_sources.hpp"
#include "trustfly/bridge/cdr_messages.hpp"
#include "trustfly/mcap/reader.hpp"

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>

#include <algorithm>
#include <cstdio>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace trustfly::bridge {

namespace fdds = eprosima::fastdds::dds;

namespace {

// The largest sample a writer preallocates for; payloads grow past it (the writers allocate
// each sample's exact size, DYNAMIC_REUSABLE), so it only has to be at least the generated
// type's maximum.
constexpr std::uint32_t kMinMaxSerializedBytes = 16u << 20;

bool isIdentifier(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
}

// One DDS writer of raw payloads.
class RawWriter {
 public:
  RawWriter(dds::Participant& participant, const std::string& dds_topic,
            const std::string& dds_type, std::uint32_t max_size, const std::string& profile) {
    fdds::Topic* topic = participant.topic(dds_topic, new RawType(dds_type, max_size));
    fdds::DataWriterQos qos = participant.writerQos(profile);
    qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
    qos.data_sharing().off();  // the raw type is unbounded: no fixed-size shared samples
    publisher_ = participant.publisher();
    writer_ = publisher_->create_datawriter(topic, qos);
    if (writer_ == nullptr) {
      throw dds::DdsError("cannot create raw writer on '" + dds_topic + "' (" + profile + ")");
    }
  }
  ~RawWriter() { publisher_->delete_datawriter(writer_); }
  RawWriter(const RawWriter&) = delete;
  RawWriter& operator=(const RawWriter&) = delete;

  bool write(RawSample& sample) { return writer_->write(&sample); }
  bool matched() const {
    fdds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count > 0;
  }
  bool waitForAcknowledgments(double timeout_s) {
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(timeout_s)) ==
           ReturnCode_t::RETCODE_OK;
  }

 private:
  fdds::Publisher* publisher_{nullptr};
  fdds::DataWriter* writer_{nullptr};
};

// Sleeps until `due` in short steps; false when stop was set first.
bool sleepUntil(std::chrono::steady_clock::time_point due, const std::atomic<bool>& stop) {
  constexpr auto kStep = std::chrono::milliseconds(50);
  while (!stop.load()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= due) return true;
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(due - now, kStep));
  }
  return false;
}

}  // namespace

std::optional<std::string> ddsTypeFromRosType(const std::string& ros_type) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t slash = ros_type.find('/', start);
    parts.push_back(ros_type.substr(start, slash - start));
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  if (parts.size() == 3 && parts[1] != "msg") return std::nullopt;
  if (parts.size() != 2 && parts.size() != 3) return std::nullopt;
  const std::string& package = parts.front();
  const std::string& name = parts.back();
  if (!isIdentifier(package) || !isIdentifier(name)) return std::nullopt;
  return package + "::msg::dds_::" + name + "_";
}

std::chrono::steady_clock::time_point playDueTime(std::chrono::steady_clock::time_point first_wall,
                                                  std::uint64_t first_log_ns,
                                                  std::uint64_t log_time_ns, double rate) {
  if (!(rate > 0.0) || log_time_ns <= first_log_ns) return first_wall;
  const double wall_ns = static_cast<double>(log_time_ns - first_log_ns) / rate;
  return first_wall + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                          std::chrono::duration<double, std::nano>(wall_ns));
}

struct PlayerNode::Impl {
  PlayerOptions options;
  mcap::Reader reader;
  std::unique_ptr<dds::Participant> participant;
  std::vector<std::unique_ptr<RawWriter>> writers;
  std::map<std::uint16_t, RawWriter*> by_channel;  // playable channels only
  std::uint16_t clock_channel{0};                  // 0: /clock not recorded
  std::vector<std::string> warnings;

  std::atomic<std::uint64_t> played{0}, write_failed{0}, skipped{0}, passes{0};
  std::atomic<std::uint64_t> clock_ns{0};
  std::atomic<bool> have_clock{false}, finished{false};
  mutable std::mutex failure_mutex;
  std::string failure;

  void setFailure(const std::string& what) {
    std::lock_guard<std::mutex> lock(failure_mutex);
    if (failure.empty()) failure = what;
  }

  // Before the first message: until every writer has a reader, at most delay_s.
  void waitForReaders(const std::atomic<bool>& stop) {
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(options.delay_s));
    while (!stop.load() && std::chrono::steady_clock::now() < deadline) {
      if (std::all_of(writers.begin(), writers.end(),
                      [](const std::unique_ptr<RawWriter>& w) { return w->matched(); })) {
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  // One pass over the file. false when stopped or the file failed.
  bool playOnce(const std::atomic<bool>& stop) {
    reader.rewind();
    mcap::MessageRecord message;
    RawSample sample;
    bool first = true;
    std::uint64_t first_log_ns = 0;
    std::chrono::steady_clock::time_point first_wall;
    while (!stop.load() && reader.next(message)) {
      if (first) {
        first = false;
        first_log_ns = message.log_time_ns;
        first_wall = std::chrono::steady_clock::now();
      }
      const auto writer = by_channel.find(message.channel_id);
      if (writer == by_channel.end()) {
        skipped.fetch_add(1);
        continue;
      }
      if (options.rate > 0.0 &&
          !sleepUntil(playDueTime(first_wall, first_log_ns, message.log_time_ns, options.rate),
                      stop)) {
        return false;
      }
      sample.bytes.swap(message.data);
      if (writer->second->write(sample)) {
        played.fetch_add(1);
      } else {
        write_failed.fetch_add(1);  // e.g. a payload shorter than its encapsulation header
      }
      if (message.channel_id == clock_channel) {
        const auto ns = decodeClockCdr(std::string_view(
            reinterpret_cast<const char*>(sample.bytes.data()), sample.bytes.size()));
        if (ns) {
          clock_ns.store(*ns);
          have_clock.store(true);
        }
      }
      message.data.swap(sample.bytes);  // keep the buffer
    }
    if (!reader.error().empty()) {
      setFailure(reader.error());
      return false;
    }
    passes.fetch_add(1);
    return !stop.load();
  }
};

PlayerNode::PlayerNode(const PlayerOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  if (!(options.rate >= 0.0)) throw std::invalid_argument("--rate must be >= 0");
  if (const auto error = m.reader.open(options.path)) throw std::invalid_argument(*error);
  if (m.reader.truncated()) {
    m.warnings.push_back("'" + options.path +
                         "' was not closed by its writer: " + m.reader.truncation());
  }

  std::map<std::string, RosSource> registry;
  for (RosSource& s : rosFacingSources()) registry.emplace(s.ros_name, std::move(s));

  struct Planned {
    std::string dds_type;
    std::vector<std::uint16_t> channels;
  };
  std::map<std::string, Planned> topics;  // ROS topic -> its writer
  for (const auto& [id, channel] : m.reader.channels()) {
    const std::string name = "channel " + std::to_string(id) + " (" + channel.topic + ")";
    if (channel.message_encoding != mcap::kMessageEncodingCdr) {
      m.warnings.push_back(name + ": message encoding '" + channel.message_encoding +
                           "' is not cdr; not played");
      continue;
    }
    const auto schema = m.reader.schemas().find(channel.schema_id);
    const std::string ros_type = schema == m.reader.schemas().end() ? "" : schema->second.name;
    const auto dds_type = ddsTypeFromRosType(ros_type);
    if (!dds_type) {
      m.warnings.push_back(name + ": schema '" + ros_type +
                           "' is not a ROS 2 message type; not "
                           "played");
      continue;
    }
    if (channel.topic.empty()) {
      m.warnings.push_back(name + ": empty topic; not played");
      continue;
    }
    Planned& planned = topics[channel.topic];
    if (planned.dds_type.empty()) planned.dds_type = *dds_type;
    if (planned.dds_type != *dds_type) {
      m.warnings.push_back(name + ": type " + ros_type +
                           " differs from the topic's first channel (" + planned.dds_type +
                           "); not played");
      continue;
    }
    planned.channels.push_back(id);
  }
  if (topics.empty()) {
    throw std::invalid_argument("'" + options.path +
                                "' has no channel to play (cdr messages of "
                                "a ROS 2 message type)");
  }

  dds::ParticipantOptions po = dds::ParticipantOptions::named("trustfly-play");
  po.domain_id = options.domain_id;
  m.participant = std::make_unique<dds::Participant>(po);
  for (const auto& [topic, planned] : topics) {
    std::string intent = "ros2_default";
    std::uint32_t max_size = kMinMaxSerializedBytes;
    if (const auto it = registry.find(topic); it != registry.end()) {
      intent = it->second.intent;
      max_size = std::max(max_size, it->second.max_size);
    }
    const std::string dds_topic = "rt" + (topic.front() == '/' ? topic : "/" + topic);
    m.writers.push_back(std::make_unique<RawWriter>(*m.participant, dds_topic, planned.dds_type,
                                                    max_size, intent + "_writer"));
    for (const std::uint16_t id : planned.channels) {
      m.by_channel[id] = m.writers.back().get();
      if (topic == "/clock") m.clock_channel = id;
    }
  }
}

PlayerNode::~PlayerNode() {
  impl_->writers.clear();
  impl_->participant.reset();
}

int PlayerNode::run(const std::atomic<bool>& stop) {
  Impl& m = *impl_;
  try {
    m.waitForReaders(stop);
    // A loop over a recording without playable messages would only spin: it ends after a pass.
    std::uint64_t before = 0;
    do {
      before = m.played.load() + m.write_failed.load();
    } while (m.playOnce(stop) && m.options.loop &&
             m.played.load() + m.write_failed.load() > before);
    // At the end (not when stopped) the last samples must reach the reliable readers before
    // the process and its writers go.
    if (!stop.load()) {
      for (const auto& w : m.writers) w->waitForAcknowledgments(5.0);
    }
  } catch (const std::exception& e) {
    m.setFailure(e.what());
    return 1;
  }
  m.finished.store(!stop.load());
  std::lock_guard<std::mutex> lock(m.failure_mutex);
  return m.failure.empty() ? 0 : 2;
}

std::string PlayerNode::failure() const {
  std::lock_guard<std::mutex> lock(impl_->failure_mutex);
  return impl_->failure;
}

std::vector<std::string> PlayerNode::warnings() const { return impl_->warnings; }

std::string PlayerNode::summary() const {
  const std::string n = std::to_string(impl_->played.load());
  if (impl_->finished.load() && failure().empty()) return "trustfly-play: done " + n + " messages";
  return "trustfly-play: stopped after " + n + " messages";
}

std::string PlayerNode::counters() const {
  const Impl& m = *impl_;
  return "played=" + std::to_string(m.played.load()) +
         " write_failed=" + std::to_string(m.write_failed.load()) +
         " skipped=" + std::to_string(m.skipped.load()) +
         " passes=" + std::to_string(m.passes.load());
}

std::uint64_t PlayerNode::played() const { return impl_->played.load(); }
std::size_t PlayerNode::topicCount() const { return impl_->writers.size(); }
std::optional<std::uint64_t> PlayerNode::recordedMessages() const {
  return impl_->reader.messageCount();
}
dds::Participant& PlayerNode::participant() { return *impl_->participant; }

double PlayerNode::simTimeS() const {
  return impl_->have_clock.load() ? static_cast<double>(impl_->clock_ns.load()) / 1e9 : -1.0;
}

}  // namespace trustfly::bridge
