#include "recorder_node.hpp"

#include "raw_reader.hpp"
#include "ros_sources.hpp"
#include "trustfly/bridge/cdr_messages.hpp"
#include "trustfly/mcap/bag_metadata.hpp"

#include <atomic>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace trustfly::bridge {

namespace fs = std::filesystem;

std::string offeredQosProfiles(const std::string& intent) {
  // rmw enums as rosbag2 writes them: history 1 keep last, reliability 1 reliable, durability
  // 1 transient local / 2 volatile, liveliness 1 automatic; {2147483647, 4294967295} = infinite.
  const bool latched = intent == "latched";
  const int depth = latched ? 1 : intent == "bulk_zero_copy" ? 2 : 10;
  const std::string infinite = "\n    sec: 2147483647\n    nsec: 4294967295";
  return "- history: 1\n  depth: " + std::to_string(depth) +
         "\n  reliability: 1\n  durability: " + std::string(latched ? "1" : "2") +
         "\n  deadline:" + infinite + "\n  lifespan:" + infinite +
         "\n  liveliness: 1\n  liveliness_lease_duration:" + infinite +
         "\n  avoid_ros_namespace_conventions: false\n";
}

struct RecorderNode::Impl {
  struct Item {
    std::uint16_t channel;
    std::uint64_t log_ns;
    std::vector<std::uint8_t> bytes;
  };

  RecorderOptions options;
  std::string path;
  mcap::Writer writer;
  std::vector<RosSource> sources;
  std::vector<std::uint16_t> channel_ids;  // per source
  std::size_t clock_index{0};
  std::unique_ptr<dds::Participant> participant;
  std::vector<std::unique_ptr<RawReader>> readers;

  std::mutex queue_mutex;
  std::condition_variable queue_cv;
  std::deque<Item> queue;
  std::size_t queue_bytes{0};
  bool closing{false};
  std::thread thread;
  std::atomic<bool> running{false}, stopped{false};

  std::atomic<std::uint64_t> clock_ns{0};
  std::atomic<bool> have_clock{false};
  std::atomic<std::uint64_t> received{0}, written{0}, dropped{0}, write_failed{0},
      clock_malformed{0}, lost{0};
  mutable std::mutex failure_mutex;
  std::string failure;

  void setFailure(const std::string& what) {
    std::lock_guard<std::mutex> lock(failure_mutex);
    if (failure.empty()) failure = what;
  }

  // DDS listener threads.
  void onSample(std::size_t index, const std::vector<std::uint8_t>& bytes) {
    received.fetch_add(1);
    if (index == clock_index) {
      const auto ns = decodeClockCdr(
          std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
      if (ns) {
        clock_ns.store(*ns);
        have_clock.store(true);
      } else {
        clock_malformed.fetch_add(1);
      }
    }
    Item item{channel_ids[index], have_clock.load() ? clock_ns.load() : 0, bytes};
    std::lock_guard<std::mutex> lock(queue_mutex);
    if (closing) return;
    queue_bytes += item.bytes.size();
    queue.push_back(std::move(item));
    while (queue_bytes > options.queue_max_bytes && queue.size() > 1) {
      queue_bytes -= queue.front().bytes.size();
      queue.pop_front();
      dropped.fetch_add(1);
    }
    queue_cv.notify_one();
  }

  // The writer thread: until closing and the queue is empty.
  void drain() {
    std::unique_lock<std::mutex> lock(queue_mutex);
    for (;;) {
      queue_cv.wait(lock, [this] { return closing || !queue.empty(); });
      if (queue.empty()) return;  // closing
      Item item = std::move(queue.front());
      queue.pop_front();
      queue_bytes -= item.bytes.size();
      lock.unlock();
      if (writer.writeNext(item.channel, item.log_ns, item.log_ns, item.bytes.data(),
                           item.bytes.size())) {
        written.fetch_add(1);
      } else {
        write_failed.fetch_add(1);
        setFailure("writing " + path + ": " + writer.error());
      }
      lock.lock();
    }
  }
};

RecorderNode::RecorderNode(const RecorderOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  if (options.out_dir.empty()) throw std::invalid_argument("--out: a folder is required");
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec) {
    throw std::invalid_argument("cannot create the folder '" + options.out_dir + "': " +
                                ec.message());
  }
  m.path = (fs::path(options.out_dir) / options.file_name).string();
  mcap::WriterOptions wo;
  wo.compression = options.compression;
  if (const auto error = m.writer.open(m.path, wo)) throw std::invalid_argument(*error);

  m.sources = rosFacingSources();
  for (std::size_t i = 0; i < m.sources.size(); ++i) {
    const RosSource& s = m.sources[i];
    const std::uint16_t schema = m.writer.addSchema(s.ros_type, mcap::kSchemaEncodingRos2Msg,
                                                    s.schema);
    const std::uint16_t channel = m.writer.addChannel(
        schema, s.ros_name, mcap::kMessageEncodingCdr,
        {{mcap::kOfferedQosProfilesKey, offeredQosProfiles(s.intent)}});
    if (schema == 0 || channel == 0) {
      throw std::runtime_error("cannot register " + s.ros_name + " in " + m.path + ": " +
                               m.writer.error());
    }
    m.channel_ids.push_back(channel);
    if (s.ros_name == "/clock") m.clock_index = i;
  }

  dds::ParticipantOptions po = dds::ParticipantOptions::named("trustfly-record");
  po.domain_id = options.domain_id;
  m.participant = std::make_unique<dds::Participant>(po);
  for (std::size_t i = 0; i < m.sources.size(); ++i) {
    const RosSource& s = m.sources[i];
    m.readers.push_back(std::make_unique<RawReader>(
        *m.participant, s.dds_name, s.dds_type, s.max_size, s.intent + "_reader",
        [this, i](const std::vector<std::uint8_t>& bytes) { impl_->onSample(i, bytes); },
        [this](std::int32_t n) { impl_->lost.fetch_add(static_cast<std::uint64_t>(n)); }));
  }
}

RecorderNode::~RecorderNode() { stop(); }

void RecorderNode::start() {
  Impl& m = *impl_;
  if (m.running.exchange(true)) return;
  m.thread = std::thread([&m] { m.drain(); });
}

void RecorderNode::stop() {
  Impl& m = *impl_;
  if (m.stopped.exchange(true)) return;
  m.readers.clear();  // no DDS callback after this
  {
    std::lock_guard<std::mutex> lock(m.queue_mutex);
    m.closing = true;
  }
  m.queue_cv.notify_all();
  if (m.thread.joinable()) {
    m.thread.join();
  } else {
    m.drain();  // never started: write what was queued
  }
  if (const auto error = m.writer.close()) m.setFailure(*error);
  const std::string metadata = (fs::path(m.options.out_dir) / "metadata.yaml").string();
  if (const auto error = mcap::writeBagMetadata(
          metadata, mcap::bagMetadataFor(m.writer, m.options.file_name))) {
    m.setFailure(*error);
  }
}

bool RecorderNode::failed() const {
  std::lock_guard<std::mutex> lock(impl_->failure_mutex);
  return !impl_->failure.empty();
}

std::string RecorderNode::failure() const {
  std::lock_guard<std::mutex> lock(impl_->failure_mutex);
  return impl_->failure;
}

std::string RecorderNode::summary() const {
  const Impl& m = *impl_;
  return "trustfly-record: received=" + std::to_string(m.received.load()) +
         " written=" + std::to_string(m.written.load()) +
         " dropped=" + std::to_string(m.dropped.load()) +
         " lost=" + std::to_string(m.lost.load()) +
         " write_failed=" + std::to_string(m.write_failed.load()) +
         " clock_malformed=" + std::to_string(m.clock_malformed.load());
}

dds::Participant& RecorderNode::participant() { return *impl_->participant; }

double RecorderNode::simTimeS() const {
  return impl_->have_clock.load() ? static_cast<double>(impl_->clock_ns.load()) / 1e9 : -1.0;
}

std::string RecorderNode::path() const { return impl_->path; }

}  // namespace trustfly::bridge
