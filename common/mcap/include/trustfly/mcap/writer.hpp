// trustfly::mcap::Writer: an MCAP file writer (format major version 0, magic "\x89MCAP0\r\n";
// MCAP specification, https://mcap.dev/spec) for ROS 2 recordings (profile "ros2": schemas
// "ros2msg", messages "cdr", channel metadata "offered_qos_profiles").
//
// File layout written:
//   Magic Header
//   { Chunk(Schema* Channel* Message*) MessageIndex* }*        data section
//   DataEnd(data_section_crc)
//   Schema* Channel* ChunkIndex* Statistics                    summary section, grouped by opcode
//   SummaryOffset*                                             one per summary group
//   Footer(summary_start, summary_offset_start, summary_crc) Magic
// Schema and Channel records go into the chunk that is open when they are added, so every
// chunk is readable front to back; their copies in the summary serve indexed readers.
//
// Errors: no member function throws. open() and close() return std::nullopt on success and a
// message otherwise; addSchema()/addChannel() return 0 (never a valid id here) and write()
// returns false when refused, with the reason in error(). A refused call (unknown channel id,
// bad argument) leaves the file intact. A failed file operation (disk full, I/O error) is
// sticky: every later write() is refused, and close() returns that error.
//
// Thread safety: every member function may be called from any thread at any time; one mutex
// inside serialises them. write() copies the payload into the open chunk; the call that fills
// the chunk (WriterOptions::chunk_size_bytes) also compresses it, checksums it and writes it to
// the file while holding the lock (5-15 ms for a 1 MiB chunk, README.md), so concurrent writers
// wait that long once per chunk. A recorder that must never block a DDS listener for that long
// hands samples to a thread of its own that calls write().
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace trustfly::mcap {

inline constexpr char kProfileRos2[] = "ros2";
inline constexpr char kSchemaEncodingRos2Msg[] = "ros2msg";
inline constexpr char kMessageEncodingCdr[] = "cdr";
// Channel metadata key the ros2 profile requires: the publisher's QoS as rosbag2 writes it
// (a YAML list of profiles, one string).
inline constexpr char kOfferedQosProfilesKey[] = "offered_qos_profiles";

enum class Compression {
  kNone,  // chunk records stored as they are (compression "")
  kZstd,  // a Zstandard frame (compression "zstd")
  kLz4,   // an LZ4 frame, the LZ4 frame format (compression "lz4")
};

// The Chunk record's compression string: "", "zstd" or "lz4".
const char* compressionName(Compression compression);

struct WriterOptions {
  Compression compression = Compression::kZstd;
  // 0: the library's default (zstd 3, lz4 fast mode). zstd: 1..22; lz4: 1..12 (3+ is LZ4 HC).
  int compression_level = 0;
  // A chunk is closed and written once its uncompressed records reach this many bytes
  // (a larger single message makes a chunk of its own). Must be > 0.
  std::size_t chunk_size_bytes = 1u << 20;
  std::string profile = kProfileRos2;
  std::string library = "trustfly";
};

// What has been written so far (or, after close(), in the whole file).
struct WriterStats {
  std::uint64_t message_count = 0;
  std::uint32_t chunk_count = 0;            // chunks already in the file
  std::uint64_t message_start_time_ns = 0;  // earliest log time; 0 without messages
  std::uint64_t message_end_time_ns = 0;    // latest log time; 0 without messages
  std::uint64_t file_bytes = 0;             // bytes in the file (the open chunk not included)
};

struct SchemaInfo {
  std::uint16_t id = 0;
  std::string name;      // e.g. "geometry_msgs/msg/Twist"
  std::string encoding;  // e.g. "ros2msg"
};

struct ChannelInfo {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  // 0: no schema
  std::string topic;
  std::string message_encoding;  // e.g. "cdr"
  std::map<std::string, std::string> metadata;
  std::uint64_t message_count = 0;
};

class Writer {
 public:
  Writer();
  ~Writer();  // close(); its error, if any, is lost: call close() yourself to see it
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Creates (truncates) the file at path and writes the magic and the Header record. Errors:
  // the file cannot be created ("cannot open '<path>' for writing: <reason>"), options invalid,
  // or this writer is already open. Clears the schemas, channels and counts of a previous file.
  std::optional<std::string> open(const std::string& path, const WriterOptions& options = {});

  // Registers a schema; returns its id (1, 2, ...), or 0 when refused (not open, empty name,
  // ids exhausted). An identical schema (name, encoding and data) returns the existing id.
  std::uint16_t addSchema(const std::string& name, const std::string& encoding,
                          const std::string& data);

  // Registers a channel on a registered schema (or schema_id 0: none); returns its id
  // (1, 2, ...), or 0 when refused (not open, unknown schema, empty topic or encoding, ids
  // exhausted, or, under the ros2 profile, no "offered_qos_profiles" key in metadata).
  // An identical channel returns the existing id.
  std::uint16_t addChannel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding,
                           const std::map<std::string, std::string>& metadata);

  // Appends one Message record: sequence is the per-channel counter (the publisher's, or the
  // recorder's), log_time_ns when it was received, publish_time_ns when it was sent (the log
  // time when unknown); both ns since the same epoch, as the reader understands it.
  // data may be null when size is 0. false when refused (see error()).
  bool write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, const void* data, std::size_t size);

  // write() with the writer's own per-channel sequence: 1, 2, 3, ... for each channel.
  bool writeNext(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                 const void* data, std::size_t size);

  // Writes the open chunk, DataEnd, the summary, the summary offsets, the footer and the
  // closing magic, and closes the file. std::nullopt on success (also when not open); the
  // first failure otherwise. Schemas, channels and stats stay readable until the next open().
  std::optional<std::string> close();

  bool isOpen() const;
  std::string path() const;
  // Why the last refused call was refused, or the sticky file error; empty when none.
  std::string error() const;
  WriterStats stats() const;
  std::vector<SchemaInfo> schemas() const;
  std::vector<ChannelInfo> channels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trustfly::mcap
