// Typed DDS endpoints over trustfly::dds::Participant.
//   Writer<PubSubT>: write() copies; loan()/publish() is the zero-copy path for plain, un-keyed
//                    types declared zero_copy in the topic registry (refused otherwise, loudly).
//   Reader<PubSubT>: the listener only hands data over: copy topics keep the latest sample and
//                    an optional callback; zero-copy topics are read in place with takeLoaned().
#pragma once

#include "trustfly/dds/participant.hpp"
#include "trustfly/dds/topics.hpp"

#include <fastdds/dds/core/LoanableSequence.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>
#include <thread>

namespace trustfly::dds {

namespace detail {
// Zero-copy (data sharing + loans) needs an un-keyed plain type (PLATFORM.md: Fast DDS 2.9
// silently falls back to copying for keyed types). Throws DdsError naming topic and type.
void checkZeroCopyCapable(const std::string& topic, eprosima::fastdds::dds::TopicDataType* type);
bool waitUntil(const std::function<bool()>& done, double timeout_s);
}  // namespace detail

// The type support every Writer / Reader registers: the generated one, except that a payload
// Fast CDR cannot decode is a dropped sample (false) instead of an exception. The generated
// deserialize catches only NotEnoughMemoryException; a bad encapsulation byte throws
// BadParamException, which would escape into the caller of take() (a listener thread) and end
// the process. Found by tests/fuzz/fuzz_messages.
template <typename PubSubT>
class CheckedType : public PubSubT {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      return PubSubT::deserialize(payload, data);
    } catch (const std::exception&) {  // eprosima::fastcdr::exception::Exception and the like
      return false;
    }
  }
};

// Every writer and reader of the participant with its number of matched remote endpoints, as
// ("pub <topic>" | "sub <topic>", count), sorted: the `matched` member of a service's status.
std::vector<std::pair<std::string, std::uint64_t>> matchedEndpoints(const Participant& participant);

template <typename PubSubT>
class Writer {
 public:
  using Message = typename PubSubT::type;

  // `profile` overrides the registry's "<intent>_writer" (e.g. the benchmark's copy modes).
  Writer(Participant& participant, const TopicSpec<PubSubT>& spec, std::string profile = "")
      : spec_(spec) {
    auto* type = new CheckedType<PubSubT>();
    if (spec.zero_copy) {
      detail::checkZeroCopyCapable(spec.ddsName(), type);
    }
    topic_ = participant.topic(spec.ddsName(), type);
    if (profile.empty()) {
      profile = std::string(spec.intent) + "_writer";
    }
    writer_ = participant.publisher()->create_datawriter(topic_, participant.writerQos(profile));
    if (writer_ == nullptr) {
      throw DdsError("cannot create writer on '" + spec.ddsName() + "' with profile '" + profile +
                     "'");
    }
    publisher_ = participant.publisher();
  }
  ~Writer() {
    if (writer_ != nullptr) {
      publisher_->delete_datawriter(writer_);
    }
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  bool write(const Message& message) {
    return writer_->write(const_cast<Message*>(&message));
  }

  // Zero-copy: a sample from the writer's shared pool (not zeroed), or nullptr when the pool is
  // exhausted. Only for zero_copy topics (checked at construction).
  Message* loan() {
    if (!spec_.zero_copy) {
      return nullptr;
    }
    void* sample = nullptr;
    if (writer_->loan_sample(sample, eprosima::fastdds::dds::DataWriter::LoanInitializationKind::
                                         NO_LOAN_INITIALIZATION) != ReturnCode_t::RETCODE_OK) {
      return nullptr;
    }
    return static_cast<Message*>(sample);
  }
  // Publishes a loaned sample; the loan ends either way.
  bool publish(Message* loaned) {
    if (writer_->write(loaned)) {
      return true;
    }
    discard(loaned);
    return false;
  }
  void discard(Message* loaned) {
    void* sample = loaned;
    writer_->discard_loan(sample);
  }

  size_t matched() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return static_cast<size_t>(status.current_count);
  }
  bool waitForMatched(size_t count, double timeout_s) const {
    return detail::waitUntil([&] { return matched() >= count; }, timeout_s);
  }
  // Blocks until every matched reliable reader has acknowledged what was written, at most
  // timeout_s: a process that exits right after its last write would otherwise take the
  // unacknowledged samples with it.
  bool waitForAcknowledgments(double timeout_s) const {
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(timeout_s)) ==
           ReturnCode_t::RETCODE_OK;
  }
  eprosima::fastdds::dds::DataWriter* raw() const { return writer_; }

 private:
  TopicSpec<PubSubT> spec_;
  eprosima::fastdds::dds::Topic* topic_{nullptr};
  eprosima::fastdds::dds::Publisher* publisher_{nullptr};
  eprosima::fastdds::dds::DataWriter* writer_{nullptr};
};

// How a Reader's listener hands data over.
enum class ReadMode {
  kDefault,  // kLoaned for zero-copy topics, kLatest otherwise
  kLatest,   // the listener takes each sample: latest() and the callback see a copy
  kLoaned,   // the listener only counts; the owner reads in place with takeLoaned()
};

template <typename PubSubT>
class Reader : public eprosima::fastdds::dds::DataReaderListener {
 public:
  using Message = typename PubSubT::type;
  using Callback = std::function<void(const Message&)>;

  // on_sample runs on the DDS thread (kLatest mode): it must only hand the data over.
  Reader(Participant& participant, const TopicSpec<PubSubT>& spec, Callback on_sample = {},
         std::string profile = "", ReadMode mode = ReadMode::kDefault)
      : spec_(spec), on_sample_(std::move(on_sample)) {
    auto* type = new CheckedType<PubSubT>();
    if (spec.zero_copy) {
      detail::checkZeroCopyCapable(spec.ddsName(), type);
    }
    loaned_ = mode == ReadMode::kLoaned || (mode == ReadMode::kDefault && spec.zero_copy);
    if (!loaned_) {
      scratch_ = std::make_unique<Message>();
    }
    topic_ = participant.topic(spec.ddsName(), type);
    if (profile.empty()) {
      profile = std::string(spec.intent) + "_reader";
    }
    subscriber_ = participant.subscriber();
    reader_ = subscriber_->create_datareader(
        topic_, participant.readerQos(profile), this,
        eprosima::fastdds::dds::StatusMask::data_available() <<
            eprosima::fastdds::dds::StatusMask::subscription_matched());
    if (reader_ == nullptr) {
      throw DdsError("cannot create reader on '" + spec.ddsName() + "' with profile '" + profile +
                     "'");
    }
  }
  ~Reader() override {
    if (reader_ != nullptr) {
      reader_->set_listener(nullptr);
      subscriber_->delete_datareader(reader_);
    }
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // Copy topics: the newest sample received, if any.
  std::optional<Message> latest() const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!latest_) {
      return std::nullopt;
    }
    return *latest_;
  }

  // kLoaned mode: calls fn(const Message&) on every valid sample available, in place (in the
  // writer's shared pool over data sharing, else in the reader's history), then returns the loan. Returns the number of samples passed to fn.
  template <typename F>
  size_t takeLoaned(F&& fn) {
    eprosima::fastdds::dds::LoanableSequence<Message> data;
    eprosima::fastdds::dds::SampleInfoSeq infos;
    size_t n = 0;
    while (reader_->take(data, infos) == ReturnCode_t::RETCODE_OK) {
      for (eprosima::fastdds::dds::LoanableCollection::size_type i = 0; i < infos.length(); ++i) {
        // Over data sharing the writer may recycle a sample a slow reader still holds: skip one
        // already overwritten, and count one overwritten while fn read it (its result is suspect).
        if (infos[i].valid_data && reader_->is_sample_valid(&data[i], &infos[i])) {
          fn(data[i]);
          ++n;
          if (!reader_->is_sample_valid(&data[i], &infos[i])) {
            overwritten_.fetch_add(1);
          }
        } else if (infos[i].valid_data) {
          overwritten_.fetch_add(1);
        }
      }
      reader_->return_loan(data, infos);
    }
    return n;
  }

  // kLoaned mode: takes at most ONE sample and calls fn on it in place (same validity rules as
  // takeLoaned). Returns false when no sample was available. For a consumer that stops at the
  // sample it waits for: samples that arrive meanwhile stay in the reader for the next call
  // (takeLoaned would drain and lose them — e.g. the next tick's ESDF published while the
  // lockstep planner still held this tick's).
  template <typename F>
  bool takeOneLoaned(F&& fn) {
    eprosima::fastdds::dds::LoanableSequence<Message> data;
    eprosima::fastdds::dds::SampleInfoSeq infos;
    if (reader_->take(data, infos, 1) != ReturnCode_t::RETCODE_OK) {
      return false;
    }
    for (eprosima::fastdds::dds::LoanableCollection::size_type i = 0; i < infos.length(); ++i) {
      if (infos[i].valid_data && reader_->is_sample_valid(&data[i], &infos[i])) {
        fn(data[i]);
        if (!reader_->is_sample_valid(&data[i], &infos[i])) {
          overwritten_.fetch_add(1);
        }
      } else if (infos[i].valid_data) {
        overwritten_.fetch_add(1);
      }
    }
    reader_->return_loan(data, infos);
    return true;
  }

  // Samples announced by the middleware so far (data_available events for zero-copy topics).
  uint64_t received() const { return received_.load(); }
  // Blocks until received() > after or the timeout passes; true if data arrived.
  bool waitForData(uint64_t after, double timeout_s) const {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                        [&] { return received_.load() > after; });
  }
  size_t matched() const { return static_cast<size_t>(matched_.load()); }
  bool waitForMatched(size_t count, double timeout_s) const {
    return detail::waitUntil([&] { return matched() >= count; }, timeout_s);
  }
  // Loaned samples the writer recycled before or while they were read (takeLoaned).
  uint64_t overwritten() const { return overwritten_.load(); }
  eprosima::fastdds::dds::DataReader* raw() const { return reader_; }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    if (loaned_) {
      std::lock_guard<std::mutex> lock(mutex_);
      received_.fetch_add(1);
      cv_.notify_all();
      return;
    }
    eprosima::fastdds::dds::SampleInfo info;
    while (reader->take_next_sample(scratch_.get(), &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) {
        continue;
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!latest_) {
          latest_ = std::make_unique<Message>(*scratch_);
        } else {
          *latest_ = *scratch_;
        }
        received_.fetch_add(1);
      }
      cv_.notify_all();
      if (on_sample_) {
        on_sample_(*scratch_);
      }
    }
  }
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
    matched_.store(s.current_count);
  }

 private:
  TopicSpec<PubSubT> spec_;
  Callback on_sample_;
  bool loaned_{false};
  eprosima::fastdds::dds::Topic* topic_{nullptr};
  eprosima::fastdds::dds::Subscriber* subscriber_{nullptr};
  eprosima::fastdds::dds::DataReader* reader_{nullptr};
  std::unique_ptr<Message> scratch_;
  std::unique_ptr<Message> latest_;
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::atomic<uint64_t> received_{0};
  std::atomic<uint64_t> overwritten_{0};
  std::atomic<int> matched_{0};
};

}  // namespace trustfly::dds
