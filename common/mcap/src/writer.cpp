// MCAP writer: record layouts as in the MCAP specification (https://mcap.dev/spec, major
// version 0). All integers little-endian; String = uint32 byte length + UTF-8 bytes;
// Map/Array = uint32 byte length of the entries + entries.
#include "trustfly/mcap/writer.hpp"

#include "trustfly/mcap/crc32.hpp"

#include <lz4frame.h>
#include <lz4hc.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <mutex>
#include <utility>

namespace trustfly::mcap {
namespace {

using Bytes = std::vector<std::uint8_t>;

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

// Record opcodes (spec: "Records").
enum Op : std::uint8_t {
  kOpHeader = 0x01,
  kOpFooter = 0x02,
  kOpSchema = 0x03,
  kOpChannel = 0x04,
  kOpMessage = 0x05,
  kOpChunk = 0x06,
  kOpMessageIndex = 0x07,
  kOpChunkIndex = 0x08,
  kOpStatistics = 0x0B,
  kOpSummaryOffset = 0x0E,
  kOpDataEnd = 0x0F,
};

// Message record fields before the data: channel_id u16, sequence u32, log_time u64,
// publish_time u64.
constexpr std::size_t kMessageFixedBytes = 2 + 4 + 8 + 8;
constexpr std::size_t kRecordPrefixBytes = 1 + 8;  // opcode + uint64 content length

void putU8(Bytes& b, std::uint8_t v) { b.push_back(v); }
void putU16(Bytes& b, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putU32(Bytes& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putU64(Bytes& b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putRaw(Bytes& b, const void* data, std::size_t size) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  b.insert(b.end(), p, p + size);
}
// String, and uint32 length-prefixed Bytes (the same layout).
void putString(Bytes& b, const std::string& s) {
  putU32(b, static_cast<std::uint32_t>(s.size()));
  putRaw(b, s.data(), s.size());
}
void putStringMap(Bytes& b, const std::map<std::string, std::string>& m) {
  Bytes entries;
  for (const auto& [key, value] : m) {
    putString(entries, key);
    putString(entries, value);
  }
  putU32(b, static_cast<std::uint32_t>(entries.size()));
  putRaw(b, entries.data(), entries.size());
}
Bytes record(std::uint8_t op, const Bytes& content) {
  Bytes r;
  r.reserve(kRecordPrefixBytes + content.size());
  putU8(r, op);
  putU64(r, content.size());
  putRaw(r, content.data(), content.size());
  return r;
}

struct StoredSchema {
  SchemaInfo info;
  std::string data;
  Bytes record;  // the whole Schema record, for the chunk and the summary
};

struct StoredChannel {
  ChannelInfo info;
  std::uint32_t next_sequence = 1;  // writeNext()
  Bytes record;
};

struct ChunkIndexEntry {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;  // the whole record, opcode and length included
  std::vector<std::pair<std::uint16_t, std::uint64_t>> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

template <typename T>
void growFor(std::vector<T>& v, std::size_t extra) {
  // Geometric growth done up front, so the appends after it cannot throw.
  const std::size_t need = v.size() + extra;
  if (v.capacity() < need) v.reserve(std::max(need, 2 * v.capacity()));
}

}  // namespace

const char* compressionName(Compression compression) {
  switch (compression) {
    case Compression::kZstd:
      return "zstd";
    case Compression::kLz4:
      return "lz4";
    case Compression::kNone:
      break;
  }
  return "";
}

struct Writer::Impl {
  enum class Section { kNone, kData, kSummary };

  mutable std::mutex mutex;
  std::FILE* file = nullptr;
  std::string path;
  WriterOptions options;
  ZSTD_CCtx* zstd = nullptr;

  std::uint64_t offset = 0;
  Section section = Section::kNone;
  Crc32 data_crc;     // magic, header and data section up to (not including) DataEnd
  Crc32 summary_crc;  // summary start up to the footer's summary_crc field

  bool failed = false;  // a file operation failed: sticky
  std::string error;

  std::vector<StoredSchema> schemas;    // id = index + 1
  std::vector<StoredChannel> channels;  // id = index + 1

  // The open chunk: uncompressed records and, per channel, (log_time, offset in chunk).
  Bytes chunk;
  bool chunk_has_messages = false;
  std::uint64_t chunk_start_ns = 0;
  std::uint64_t chunk_end_ns = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_messages;
  Bytes compressed;

  std::vector<ChunkIndexEntry> chunk_indexes;
  WriterStats stats;

  ~Impl() { ZSTD_freeCCtx(zstd); }

  bool refuse(std::string message) {
    if (!failed) error = std::move(message);
    return false;
  }
  std::uint16_t refuseId(std::string message) {
    refuse(std::move(message));
    return 0;
  }

  void fail(std::string message) {
    if (!failed) {
      failed = true;
      error = std::move(message);
    }
  }

  bool emit(const void* data, std::size_t size) {
    if (failed) return false;
    if (size > 0 && std::fwrite(data, 1, size, file) != size) {
      fail("writing '" + path + "' failed: " + std::strerror(errno));
      return false;
    }
    if (section == Section::kData) data_crc.update(data, size);
    if (section == Section::kSummary) summary_crc.update(data, size);
    offset += size;
    stats.file_bytes = offset;
    return true;
  }
  bool emit(const Bytes& b) { return emit(b.data(), b.size()); }

  // Compresses chunk into compressed; returns the records to store and their size.
  bool compressChunk(const std::uint8_t*& records, std::size_t& records_size) {
    if (options.compression == Compression::kNone) {
      records = chunk.data();
      records_size = chunk.size();
      return true;
    }
    if (options.compression == Compression::kZstd) {
      const std::size_t bound = ZSTD_compressBound(chunk.size());
      if (compressed.size() < bound) compressed.resize(bound);
      const int level =
          options.compression_level == 0 ? ZSTD_CLEVEL_DEFAULT : options.compression_level;
      const std::size_t n = ZSTD_compressCCtx(zstd, compressed.data(), compressed.size(),
                                              chunk.data(), chunk.size(), level);
      if (ZSTD_isError(n)) {
        fail(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
        return false;
      }
      records = compressed.data();
      records_size = n;
      return true;
    }
    LZ4F_preferences_t prefs{};
    prefs.frameInfo.contentSize = chunk.size();  // lets readers size their buffer
    prefs.compressionLevel = options.compression_level;
    const std::size_t bound = LZ4F_compressFrameBound(chunk.size(), &prefs);
    if (compressed.size() < bound) compressed.resize(bound);
    const std::size_t n = LZ4F_compressFrame(compressed.data(), compressed.size(), chunk.data(),
                                             chunk.size(), &prefs);
    if (LZ4F_isError(n)) {
      fail(std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
      return false;
    }
    records = compressed.data();
    records_size = n;
    return true;
  }

  // Writes the open chunk and its Message Index records, and indexes them.
  bool flushChunk() {
    if (chunk.empty() || failed) return !failed;
    const std::uint32_t uncompressed_crc = crc32(chunk.data(), chunk.size());
    const std::uint8_t* records = nullptr;
    std::size_t records_size = 0;
    if (!compressChunk(records, records_size)) return false;

    ChunkIndexEntry index;
    index.message_start_time = chunk_has_messages ? chunk_start_ns : 0;
    index.message_end_time = chunk_has_messages ? chunk_end_ns : 0;
    index.compressed_size = records_size;
    index.uncompressed_size = chunk.size();

    // Chunk: message_start_time, message_end_time, uncompressed_size, uncompressed_crc,
    // compression, records (uint64 length-prefixed).
    Bytes head;
    putU64(head, index.message_start_time);
    putU64(head, index.message_end_time);
    putU64(head, index.uncompressed_size);
    putU32(head, uncompressed_crc);
    putString(head, compressionName(options.compression));
    putU64(head, records_size);
    Bytes prefix;
    putU8(prefix, kOpChunk);
    putU64(prefix, head.size() + records_size);

    index.chunk_start_offset = offset;
    if (!emit(prefix) || !emit(head) || !emit(records, records_size)) return false;
    index.chunk_length = offset - index.chunk_start_offset;

    // Message Index: channel_id, Array<Tuple<log_time, offset>>, one per channel in the chunk,
    // entries in log-time order (ties in write order).
    for (auto& [channel_id, entries] : chunk_messages) {
      if (entries.empty()) continue;
      std::stable_sort(entries.begin(), entries.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      Bytes content;
      content.reserve(2 + 4 + 16 * entries.size());
      putU16(content, channel_id);
      putU32(content, static_cast<std::uint32_t>(16 * entries.size()));
      for (const auto& [log_time, chunk_offset] : entries) {
        putU64(content, log_time);
        putU64(content, chunk_offset);
      }
      index.message_index_offsets.emplace_back(channel_id, offset);
      if (!emit(record(kOpMessageIndex, content))) return false;
    }
    index.message_index_length = offset - (index.chunk_start_offset + index.chunk_length);
    chunk_indexes.push_back(std::move(index));
    ++stats.chunk_count;

    // Complete chunks reach the disk as they are made: a crash loses the open chunk only.
    if (std::fflush(file) != 0) {
      fail("writing '" + path + "' failed: " + std::strerror(errno));
      return false;
    }
    chunk.clear();
    chunk_messages.clear();
    chunk_has_messages = false;
    chunk_start_ns = chunk_end_ns = 0;
    return true;
  }

  bool flushChunkOrFail() {
    try {
      return flushChunk();
    } catch (const std::exception& e) {
      fail(std::string("writing a chunk failed: ") + e.what());
    }
    return false;
  }

  Bytes chunkIndexContent(const ChunkIndexEntry& c) const {
    // Chunk Index: message_start_time, message_end_time, chunk_start_offset, chunk_length,
    // message_index_offsets Map<uint16, uint64>, message_index_length, compression,
    // compressed_size, uncompressed_size.
    Bytes b;
    putU64(b, c.message_start_time);
    putU64(b, c.message_end_time);
    putU64(b, c.chunk_start_offset);
    putU64(b, c.chunk_length);
    putU32(b, static_cast<std::uint32_t>(10 * c.message_index_offsets.size()));
    for (const auto& [channel_id, index_offset] : c.message_index_offsets) {
      putU16(b, channel_id);
      putU64(b, index_offset);
    }
    putU64(b, c.message_index_length);
    putString(b, compressionName(options.compression));
    putU64(b, c.compressed_size);
    putU64(b, c.uncompressed_size);
    return b;
  }

  Bytes statisticsContent() const {
    // Statistics: message_count u64, schema_count u16, channel_count u32, attachment_count u32,
    // metadata_count u32, chunk_count u32, message_start_time, message_end_time,
    // channel_message_counts Map<uint16, uint64>.
    Bytes b;
    putU64(b, stats.message_count);
    putU16(b, static_cast<std::uint16_t>(schemas.size()));
    putU32(b, static_cast<std::uint32_t>(channels.size()));
    putU32(b, 0);
    putU32(b, 0);
    putU32(b, stats.chunk_count);
    putU64(b, stats.message_start_time_ns);
    putU64(b, stats.message_end_time_ns);
    putU32(b, static_cast<std::uint32_t>(10 * channels.size()));
    for (const StoredChannel& c : channels) {
      putU16(b, c.info.id);
      putU64(b, c.info.message_count);
    }
    return b;
  }

  // The last chunk, DataEnd, summary, summary offsets, footer, magic.
  void finish() {
    if (!flushChunk()) return;
    // Data End: data_section_crc over every byte before it, magic and header included (as
    // the reference writers compute it).
    section = Section::kNone;
    Bytes data_end;
    putU32(data_end, data_crc.value());
    if (!emit(record(kOpDataEnd, data_end))) return;

    const std::uint64_t summary_start = offset;
    section = Section::kSummary;
    summary_crc.reset();
    struct Group {
      std::uint8_t op;
      std::uint64_t start;
      std::uint64_t length;
    };
    std::vector<Group> groups;
    auto group = [&](std::uint8_t op, std::uint64_t start) {
      if (offset > start) groups.push_back({op, start, offset - start});
    };
    std::uint64_t start = offset;
    for (const StoredSchema& s : schemas) emit(s.record);
    group(kOpSchema, start);
    start = offset;
    for (const StoredChannel& c : channels) emit(c.record);
    group(kOpChannel, start);
    start = offset;
    for (const ChunkIndexEntry& c : chunk_indexes) {
      emit(record(kOpChunkIndex, chunkIndexContent(c)));
    }
    group(kOpChunkIndex, start);
    start = offset;
    emit(record(kOpStatistics, statisticsContent()));
    group(kOpStatistics, start);

    const std::uint64_t summary_offset_start = offset;
    for (const Group& g : groups) {
      // Summary Offset: group_opcode u8, group_start u64, group_length u64.
      Bytes b;
      putU8(b, g.op);
      putU64(b, g.start);
      putU64(b, g.length);
      emit(record(kOpSummaryOffset, b));
    }
    // Footer: summary_start, summary_offset_start, summary_crc. The CRC covers the summary and
    // summary offset sections and the footer up to (not including) summary_crc.
    Bytes footer;
    putU8(footer, kOpFooter);
    putU64(footer, 8 + 8 + 4);
    putU64(footer, summary_start);
    putU64(footer, summary_offset_start);
    emit(footer);
    section = Section::kNone;
    Bytes crc;
    putU32(crc, summary_crc.value());
    emit(crc);
    emit(kMagic, sizeof kMagic);
  }

  // One Message record into the open chunk (mutex held). sequence null: the channel's own
  // counter.
  bool writeMessage(std::uint16_t channel_id, const std::uint32_t* sequence,
                    std::uint64_t log_time_ns, std::uint64_t publish_time_ns, const void* data,
                    std::size_t size) {
    try {
      if (!file) return refuse("write: not open");
      if (failed) return false;
      if (channel_id == 0 || channel_id > channels.size()) {
        return refuse("write: unknown channel id " + std::to_string(channel_id));
      }
      if (data == nullptr && size > 0) return refuse("write: null data of size > 0");
      // Reserve everything first: after this block nothing allocates, so a bad_alloc leaves
      // the chunk as it was.
      const std::size_t content_size = kMessageFixedBytes + size;
      growFor(chunk, kRecordPrefixBytes + content_size);
      auto& entries = chunk_messages[channel_id];
      growFor(entries, 1);

      StoredChannel& channel = channels[channel_id - 1];
      const std::uint32_t seq = sequence ? *sequence : channel.next_sequence++;
      // Message: channel_id u16, sequence u32, log_time, publish_time, data (to record end).
      entries.emplace_back(log_time_ns, chunk.size());
      putU8(chunk, kOpMessage);
      putU64(chunk, content_size);
      putU16(chunk, channel_id);
      putU32(chunk, seq);
      putU64(chunk, log_time_ns);
      putU64(chunk, publish_time_ns);
      if (size > 0) putRaw(chunk, data, size);

      if (!chunk_has_messages) {
        chunk_start_ns = chunk_end_ns = log_time_ns;
        chunk_has_messages = true;
      } else {
        chunk_start_ns = std::min(chunk_start_ns, log_time_ns);
        chunk_end_ns = std::max(chunk_end_ns, log_time_ns);
      }
      if (stats.message_count == 0) {
        stats.message_start_time_ns = stats.message_end_time_ns = log_time_ns;
      } else {
        stats.message_start_time_ns = std::min(stats.message_start_time_ns, log_time_ns);
        stats.message_end_time_ns = std::max(stats.message_end_time_ns, log_time_ns);
      }
      ++stats.message_count;
      ++channel.info.message_count;
    } catch (const std::exception& e) {
      return refuse(std::string("write: ") + e.what());
    }
    if (chunk.size() >= options.chunk_size_bytes) return flushChunkOrFail();
    return true;
  }

  void reset() {
    offset = 0;
    section = Section::kNone;
    data_crc.reset();
    summary_crc.reset();
    failed = false;
    error.clear();
    schemas.clear();
    channels.clear();
    chunk.clear();
    chunk_messages.clear();
    chunk_has_messages = false;
    chunk_start_ns = chunk_end_ns = 0;
    chunk_indexes.clear();
    stats = WriterStats{};
  }
};

Writer::Writer() : impl_(std::make_unique<Impl>()) {}

Writer::~Writer() { close(); }

std::optional<std::string> Writer::open(const std::string& path, const WriterOptions& options) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.mutex);
  try {
    if (m.file) return "already open: '" + m.path + "' (close() it first)";
    if (options.chunk_size_bytes == 0) return std::string("chunk_size_bytes must be > 0");
    if (options.compression == Compression::kZstd &&
        (options.compression_level < 0 || options.compression_level > ZSTD_maxCLevel())) {
      return "compression_level " + std::to_string(options.compression_level) +
             " out of range for zstd (0 = default, 1.." + std::to_string(ZSTD_maxCLevel()) + ")";
    }
    if (options.compression == Compression::kLz4 &&
        (options.compression_level < 0 || options.compression_level > LZ4HC_CLEVEL_MAX)) {
      return "compression_level " + std::to_string(options.compression_level) +
             " out of range for lz4 (0 = default, 1.." + std::to_string(LZ4HC_CLEVEL_MAX) + ")";
    }
    if (options.compression == Compression::kZstd && !m.zstd) {
      m.zstd = ZSTD_createCCtx();
      if (!m.zstd) return std::string("cannot create a zstd compression context");
    }
    m.reset();
    m.options = options;
    m.path = path;
    errno = 0;
    m.file = std::fopen(path.c_str(), "wb");
    if (!m.file) {
      return "cannot open '" + path +
             "' for writing: " + (errno != 0 ? std::strerror(errno) : "unknown error");
    }
    // Magic, then Header: profile, library.
    m.section = Impl::Section::kData;
    Bytes header;
    putString(header, options.profile);
    putString(header, options.library);
    if (m.emit(kMagic, sizeof kMagic) && m.emit(record(kOpHeader, header))) return std::nullopt;
  } catch (const std::exception& e) {
    m.fail(std::string("open failed: ") + e.what());
  }
  const std::string error = m.error;
  if (m.file) {
    std::fclose(m.file);
    m.file = nullptr;
  }
  return error;
}

std::uint16_t Writer::addSchema(const std::string& name, const std::string& encoding,
                                const std::string& data) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.mutex);
  try {
    if (!m.file) return m.refuseId("addSchema: not open");
    if (m.failed) return 0;
    if (name.empty()) return m.refuseId("addSchema: empty schema name");
    for (const StoredSchema& s : m.schemas) {
      if (s.info.name == name && s.info.encoding == encoding && s.data == data) return s.info.id;
    }
    if (m.schemas.size() >= 0xFFFF) return m.refuseId("addSchema: 65535 schemas already");
    StoredSchema s;
    s.info.id = static_cast<std::uint16_t>(m.schemas.size() + 1);
    s.info.name = name;
    s.info.encoding = encoding;
    s.data = data;
    // Schema: id u16, name, encoding, data (uint32 length-prefixed).
    Bytes content;
    putU16(content, s.info.id);
    putString(content, name);
    putString(content, encoding);
    putString(content, data);
    s.record = record(kOpSchema, content);
    growFor(m.chunk, s.record.size());
    growFor(m.schemas, 1);
    putRaw(m.chunk, s.record.data(), s.record.size());
    m.schemas.push_back(std::move(s));
    return m.schemas.back().info.id;
  } catch (const std::exception& e) {
    m.refuse(std::string("addSchema: ") + e.what());
  }
  return 0;
}

std::uint16_t Writer::addChannel(std::uint16_t schema_id, const std::string& topic,
                                 const std::string& message_encoding,
                                 const std::map<std::string, std::string>& metadata) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.mutex);
  try {
    if (!m.file) return m.refuseId("addChannel: not open");
    if (m.failed) return 0;
    if (schema_id > m.schemas.size()) {
      return m.refuseId("addChannel " + topic + ": unknown schema id " + std::to_string(schema_id));
    }
    if (topic.empty()) return m.refuseId("addChannel: empty topic");
    if (message_encoding.empty()) return m.refuseId("addChannel " + topic + ": empty encoding");
    if (m.options.profile == kProfileRos2 && metadata.count(kOfferedQosProfilesKey) == 0) {
      return m.refuseId("addChannel " + topic + ": the ros2 profile requires metadata key '" +
                        kOfferedQosProfilesKey + "'");
    }
    for (const StoredChannel& c : m.channels) {
      if (c.info.schema_id == schema_id && c.info.topic == topic &&
          c.info.message_encoding == message_encoding && c.info.metadata == metadata) {
        return c.info.id;
      }
    }
    if (m.channels.size() >= 0xFFFF) return m.refuseId("addChannel: 65535 channels already");
    StoredChannel c;
    c.info.id = static_cast<std::uint16_t>(m.channels.size() + 1);
    c.info.schema_id = schema_id;
    c.info.topic = topic;
    c.info.message_encoding = message_encoding;
    c.info.metadata = metadata;
    // Channel: id u16, schema_id u16, topic, message_encoding, metadata Map<string, string>.
    Bytes content;
    putU16(content, c.info.id);
    putU16(content, schema_id);
    putString(content, topic);
    putString(content, message_encoding);
    putStringMap(content, metadata);
    c.record = record(kOpChannel, content);
    growFor(m.chunk, c.record.size());
    growFor(m.channels, 1);
    putRaw(m.chunk, c.record.data(), c.record.size());
    m.channels.push_back(std::move(c));
    return m.channels.back().info.id;
  } catch (const std::exception& e) {
    m.refuse(std::string("addChannel: ") + e.what());
  }
  return 0;
}

bool Writer::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                   std::uint64_t publish_time_ns, const void* data, std::size_t size) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->writeMessage(channel_id, &sequence, log_time_ns, publish_time_ns, data, size);
}

bool Writer::writeNext(std::uint16_t channel_id, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, const void* data, std::size_t size) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->writeMessage(channel_id, nullptr, log_time_ns, publish_time_ns, data, size);
}

std::optional<std::string> Writer::close() {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.mutex);
  if (!m.file) return std::nullopt;
  try {
    if (!m.failed) m.finish();
  } catch (const std::exception& e) {
    m.fail(std::string("close failed: ") + e.what());
  }
  if (std::fclose(m.file) != 0) m.fail("closing '" + m.path + "' failed: " + std::strerror(errno));
  m.file = nullptr;
  m.section = Impl::Section::kNone;
  if (m.failed) return m.error;
  return std::nullopt;
}

bool Writer::isOpen() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->file != nullptr;
}

std::string Writer::path() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->path;
}

std::string Writer::error() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->error;
}

WriterStats Writer::stats() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->stats;
}

std::vector<SchemaInfo> Writer::schemas() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::vector<SchemaInfo> out;
  for (const StoredSchema& s : impl_->schemas) out.push_back(s.info);
  return out;
}

std::vector<ChannelInfo> Writer::channels() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::vector<ChannelInfo> out;
  for (const StoredChannel& c : impl_->channels) out.push_back(c.info);
  return out;
}

}  // namespace trustfly::mcap
