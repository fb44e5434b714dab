// trustfly::mcap::Reader: reads an MCAP file (format major version 0, MCAP specification,
// https://mcap.dev/spec) back, message by message in log-time order. Written from the
// specification, like the Writer; it reads any spec-following file, not only the Writer's.
//
// Opening:
//   - the leading magic and the Header record are checked;
//   - with a Footer and trailing magic, the summary section (Schema, Channel, Chunk Index and
//     Statistics records) is read and its summary_crc checked when non-zero; the chunks are then
//     found through their Chunk Indexes without reading the data section;
//   - otherwise (summary_start 0, no Chunk Index in the summary, or no footer at all because the
//     writer was killed) the data section is scanned front to back. Every chunk is decompressed
//     once there, for the Schema and Channel records inside it. A file without a footer is read
//     up to its last whole record: truncated() says so and truncation() where it stopped.
// Iterating: next() returns the messages of every chunk (and Message records outside chunks, as
// the spec allows) in log-time order, ties in file order. Chunks are decompressed (zstd, lz4
// frame, none) when the merge reaches their message_start_time and their uncompressed_crc is
// checked when non-zero. Memory: the chunks whose time ranges overlap the current log time.
//
// Errors: nothing throws. open() returns a message naming the file and the offset of the bad
// record (a bad magic, a record overrunning its section, a length that does not add up, a CRC
// mismatch, an undecodable chunk, an unknown channel id); next() returns false at the end or on
// such an error, with the message in error(). After an error the reader stays failed until the
// next open(). Not checked: data_section_crc (the chunk CRCs cover the records), Message Index
// records (the merge does not need them); Attachment and Metadata records are skipped.
//
// Thread safety: none; one thread uses a Reader at a time.
#pragma once

#include "trustfly/mcap/writer.hpp"

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace trustfly::mcap {

struct ReaderOptions {
  // Check each chunk's uncompressed_crc (when non-zero) and the summary_crc (when non-zero).
  bool check_crcs = true;
  // Read the summary when the file has one; false scans the data section always.
  bool use_summary = true;
  // A chunk whose uncompressed_size is larger is an error (a corrupt length would otherwise
  // allocate it). Bytes.
  std::uint64_t max_chunk_bytes = std::uint64_t{1} << 30;
};

struct SchemaRecord {
  std::uint16_t id = 0;
  std::string name;      // e.g. "nav_msgs/msg/Odometry"
  std::string encoding;  // e.g. "ros2msg"
  std::string data;      // the schema text or bytes
};

// The Statistics record of the summary.
struct FileStatistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

// One message as next() returns it. topic and schema_name view the reader's channel and schema
// tables: valid until the next open() or close().
struct MessageRecord {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::string_view topic;
  std::string_view schema_name;    // "" for a channel without a schema (schema_id 0)
  std::vector<std::uint8_t> data;  // the payload (for cdr: encapsulation header included)
};

class Reader {
 public:
  Reader();
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // Opens path and reads its header and summary (or scans it, see the top of this file).
  // std::nullopt on success, else the reason ("cannot open '<path>': ...", "'<path>': not an
  // MCAP file (bad magic at offset 0)", "...: record at offset N ..."). Closes a file already
  // open first.
  std::optional<std::string> open(const std::string& path, const ReaderOptions& options = {});
  void close();

  // The next message in log-time order into message (its data buffer is reused). false at the
  // end of the file or on an error; error() tells them apart.
  bool next(MessageRecord& message);
  // Back to the first message (the schemas and channels stay).
  void rewind();

  bool isOpen() const;
  std::string path() const;
  // Why open() or next() failed; empty when nothing failed.
  std::string error() const;

  // The file had no footer (its writer did not close it): read up to its last whole record.
  bool truncated() const;
  // Where and why the scan of a truncated file stopped; empty when not truncated.
  std::string truncation() const;
  // The summary section was read (false: the data section was scanned).
  bool summaryRead() const;

  std::string profile() const;  // the Header's
  std::string library() const;
  const std::map<std::uint16_t, SchemaRecord>& schemas() const;
  // message_count: from the Statistics record when the summary has one, else counted by the
  // scan (0 for a summary without Statistics).
  const std::map<std::uint16_t, ChannelInfo>& channels() const;
  std::optional<FileStatistics> statistics() const;  // the summary's, when present
  // Messages in the file: the Statistics' count, else the scan's count; nullopt when unknown.
  std::optional<std::uint64_t> messageCount() const;
  std::uint64_t fileBytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trustfly::mcap
