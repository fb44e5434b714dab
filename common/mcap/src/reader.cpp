// MCAP reader: record layouts as in the MCAP specification (https://mcap.dev/spec, major
// version 0), as writer.cpp writes them. All integers little-endian; String = uint32 byte length
// + UTF-8 bytes; Map/Array = uint32 byte length of the entries + entries. Every length read from
// the file is checked against what is left of its record, section or file before it is used.
#include "trustfly/mcap/reader.hpp"

#include "trustfly/mcap/crc32.hpp"

#include <fcntl.h>
#include <lz4frame.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <queue>
#include <utility>

namespace trustfly::mcap {
namespace {

using Bytes = std::vector<std::uint8_t>;

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr std::uint64_t kMagicBytes = sizeof kMagic;
constexpr std::uint64_t kPrefixBytes = 1 + 8;             // opcode + uint64 content length
constexpr std::uint64_t kFooterContentBytes = 8 + 8 + 4;  // summary_start, ..._offset_start, crc
constexpr std::uint64_t kMessageFixedBytes = 2 + 4 + 8 + 8;

// Record opcodes (spec: "Records").
enum Op : std::uint8_t {
  kOpHeader = 0x01,
  kOpFooter = 0x02,
  kOpSchema = 0x03,
  kOpChannel = 0x04,
  kOpMessage = 0x05,
  kOpChunk = 0x06,
  kOpChunkIndex = 0x08,
  kOpStatistics = 0x0B,
  kOpDataEnd = 0x0F,
};

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

std::string opName(std::uint8_t op) {
  static const char* const kNames[] = {"",           "Header",           "Footer",
                                       "Schema",     "Channel",          "Message",
                                       "Chunk",      "Message Index",    "Chunk Index",
                                       "Attachment", "Attachment Index", "Statistics",
                                       "Metadata",   "Metadata Index",   "Summary Offset",
                                       "Data End"};
  if (op >= 1 && op <= 0x0F) return kNames[op];
  char buf[24];
  std::snprintf(buf, sizeof buf, "opcode 0x%02x", op);
  return buf;
}

// Little-endian reads over one record's content. A read past the end returns zeros and marks
// the cursor bad; the caller checks ok() once after the fields it needed.
class Cursor {
 public:
  Cursor(const std::uint8_t* p, std::uint64_t n) : p_(p), n_(n) {}
  std::uint64_t le(int bytes) {
    if (!need(static_cast<std::uint64_t>(bytes))) return 0;
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= std::uint64_t{p_[pos_ + i]} << (8 * i);
    pos_ += static_cast<std::uint64_t>(bytes);
    return v;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  std::string string() {
    const std::uint32_t n = u32();
    if (!need(n)) return {};
    std::string s(reinterpret_cast<const char*>(p_ + pos_), n);
    pos_ += n;
    return s;
  }
  std::map<std::string, std::string> stringMap() {
    std::map<std::string, std::string> m;
    const std::uint32_t n = u32();
    if (!need(n)) return m;
    Cursor entries(p_ + pos_, n);
    while (entries.ok_ && entries.remaining() > 0) {
      std::string key = entries.string();
      std::string value = entries.string();
      if (entries.ok_) m[std::move(key)] = std::move(value);
    }
    if (!entries.ok_) ok_ = false;
    pos_ += n;
    return m;
  }
  // Map<uint16, uint64> (Statistics' channel_message_counts).
  std::map<std::uint16_t, std::uint64_t> countMap() {
    std::map<std::uint16_t, std::uint64_t> m;
    const std::uint32_t n = u32();
    if (!need(n) || n % 10 != 0) {
      ok_ = false;
      return m;
    }
    for (std::uint32_t i = 0; i < n / 10; ++i) {
      const std::uint16_t key = u16();
      m[key] = u64();
    }
    return m;
  }
  bool skip(std::uint64_t n) {
    if (!need(n)) return false;
    pos_ += n;
    return true;
  }
  bool ok() const { return ok_; }
  std::uint64_t pos() const { return pos_; }
  std::uint64_t remaining() const { return n_ - pos_; }
  const std::uint8_t* here() const { return p_ + pos_; }

 private:
  bool need(std::uint64_t k) {
    if (!ok_ || k > n_ - pos_) {
      ok_ = false;
      return false;
    }
    return true;
  }
  const std::uint8_t* p_;
  std::uint64_t n_;
  std::uint64_t pos_ = 0;
  bool ok_ = true;
};

bool parseSchema(const std::uint8_t* p, std::uint64_t n, SchemaRecord& s) {
  Cursor c(p, n);
  s.id = c.u16();
  s.name = c.string();
  s.encoding = c.string();
  s.data = c.string();  // uint32 length-prefixed bytes
  return c.ok();
}

bool parseChannel(const std::uint8_t* p, std::uint64_t n, ChannelInfo& ch) {
  Cursor c(p, n);
  ch.id = c.u16();
  ch.schema_id = c.u16();
  ch.topic = c.string();
  ch.message_encoding = c.string();
  ch.metadata = c.stringMap();
  return c.ok();
}

bool parseStatistics(const std::uint8_t* p, std::uint64_t n, FileStatistics& s) {
  Cursor c(p, n);
  s.message_count = c.u64();
  s.schema_count = c.u16();
  s.channel_count = c.u32();
  s.attachment_count = c.u32();
  s.metadata_count = c.u32();
  s.chunk_count = c.u32();
  s.message_start_time_ns = c.u64();
  s.message_end_time_ns = c.u64();
  s.channel_message_counts = c.countMap();
  return c.ok();
}

// A chunk's fields before its records, and where the records are in its content.
struct ChunkHead {
  std::uint64_t message_start_time = 0, message_end_time = 0, uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string compression;
  std::uint64_t records_at = 0, records_size = 0;  // within the record content
};

// Chunk: message_start_time, message_end_time, uncompressed_size, uncompressed_crc,
// compression, records (uint64 length-prefixed).
bool parseChunkHead(const std::uint8_t* p, std::uint64_t n, ChunkHead& h) {
  Cursor c(p, n);
  h.message_start_time = c.u64();
  h.message_end_time = c.u64();
  h.uncompressed_size = c.u64();
  h.uncompressed_crc = c.u32();
  h.compression = c.string();
  h.records_size = c.u64();
  h.records_at = c.pos();
  return c.ok() && h.records_size <= c.remaining();
}

// A chunk of the file: where its record is and which log times it holds.
struct ChunkRef {
  std::uint64_t offset = 0;  // of the opcode
  std::uint64_t length = 0;  // the whole record, prefix included
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
};

// A message waiting in the merge: in a loaded chunk (slot >= 0, at = offset of the record
// content in the uncompressed chunk) or a Message record of the data section (slot < 0, at =
// file offset of its content).
struct Pending {
  std::uint64_t log_time = 0;
  std::uint64_t file_pos = 0;   // the chunk's (or the record's) file offset: ties in file order
  std::uint64_t chunk_pos = 0;  // offset in the uncompressed chunk; 0 outside chunks
  int slot = -1;
  std::uint64_t at = 0;
  std::uint64_t length = 0;  // record content length
};

struct Later {
  bool operator()(const Pending& a, const Pending& b) const {
    if (a.log_time != b.log_time) return a.log_time > b.log_time;
    if (a.file_pos != b.file_pos) return a.file_pos > b.file_pos;
    return a.chunk_pos > b.chunk_pos;
  }
};

}  // namespace

struct Reader::Impl {
  std::string path;
  ReaderOptions options;
  int fd = -1;
  std::uint64_t file_size = 0;
  ZSTD_DCtx* zstd = nullptr;

  std::string error;  // sticky until the next open()
  bool truncated = false;
  std::string truncation;
  bool summary_read = false;
  std::string profile, library;
  std::map<std::uint16_t, SchemaRecord> schemas;
  std::map<std::uint16_t, ChannelInfo> channels;
  std::optional<FileStatistics> statistics;
  std::optional<std::uint64_t> scanned_messages;
  std::map<std::uint16_t, std::uint64_t> scanned_channel_counts;

  std::vector<ChunkRef> chunks;         // (message_start_time, offset) order
  std::vector<Pending> loose_messages;  // Message records outside chunks
  std::size_t next_chunk = 0;
  std::priority_queue<Pending, std::vector<Pending>, Later> pending;
  struct Slot {
    Bytes data;
    std::size_t remaining = 0;
  };
  std::vector<Slot> slots;
  std::vector<int> free_slots;
  Bytes scratch;

  ~Impl() {
    closeFile();
    ZSTD_freeDCtx(zstd);
  }

  void closeFile() {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }

  bool fail(const std::string& what) {
    if (error.empty()) error = "'" + path + "': " + what;
    return false;
  }

  void reset() {
    closeFile();
    path.clear();
    file_size = 0;
    error.clear();
    truncated = false;
    truncation.clear();
    summary_read = false;
    profile.clear();
    library.clear();
    schemas.clear();
    channels.clear();
    statistics.reset();
    scanned_messages.reset();
    scanned_channel_counts.clear();
    chunks.clear();
    loose_messages.clear();
    clearMerge();
  }

  void clearMerge() {
    next_chunk = 0;
    pending = decltype(pending)();
    slots.clear();
    free_slots.clear();
  }

  // Reads n bytes at offset (both checked against the file size by the caller).
  bool readAt(std::uint64_t offset, std::uint64_t n, Bytes& out) {
    if (offset > file_size || n > file_size - offset) {
      return fail("read of " + std::to_string(n) + " bytes at offset " + std::to_string(offset) +
                  " passes the end of the file (" + std::to_string(file_size) + " bytes)");
    }
    out.resize(static_cast<std::size_t>(n));
    std::uint64_t done = 0;
    while (done < n) {
      const ssize_t r = ::pread(fd, out.data() + done, static_cast<std::size_t>(n - done),
                                static_cast<off_t>(offset + done));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) {
        return fail("read at offset " + std::to_string(offset + done) +
                    " failed: " + (r < 0 ? std::strerror(errno) : "unexpected end of file"));
      }
      done += static_cast<std::uint64_t>(r);
    }
    return true;
  }

  void addSchema(SchemaRecord s) {
    if (s.id != 0 && schemas.count(s.id) == 0) schemas.emplace(s.id, std::move(s));
  }
  void addChannel(ChannelInfo c) {
    if (channels.count(c.id) == 0) channels.emplace(c.id, std::move(c));
  }

  // ---- chunks ---------------------------------------------------------------------------------
  bool decompress(const ChunkHead& h, const std::uint8_t* src, std::uint64_t n, Bytes& out,
                  const std::string& where) {
    if (h.uncompressed_size > options.max_chunk_bytes) {
      return fail(where + ": uncompressed_size " + std::to_string(h.uncompressed_size) +
                  " exceeds the reader's limit of " + std::to_string(options.max_chunk_bytes) +
                  " bytes");
    }
    const std::size_t size = static_cast<std::size_t>(h.uncompressed_size);
    if (h.compression.empty()) {
      if (n != h.uncompressed_size) {
        return fail(where + ": uncompressed chunk of " + std::to_string(n) +
                    " bytes but uncompressed_size " + std::to_string(h.uncompressed_size));
      }
      out.assign(src, src + n);
      return true;
    }
    if (h.compression == "zstd") {
      // The frame states its content size (the Writer's always does): a corrupt
      // uncompressed_size is caught before it is allocated.
      const unsigned long long frame_size =
          ZSTD_getFrameContentSize(src, static_cast<std::size_t>(n));
      if (frame_size == ZSTD_CONTENTSIZE_ERROR) return fail(where + ": not a zstd frame");
      if (frame_size != ZSTD_CONTENTSIZE_UNKNOWN && frame_size != h.uncompressed_size) {
        return fail(where + ": zstd frame of " + std::to_string(frame_size) +
                    " bytes but uncompressed_size " + std::to_string(h.uncompressed_size));
      }
      out.resize(size);
      if (zstd == nullptr) zstd = ZSTD_createDCtx();
      if (zstd == nullptr) return fail(where + ": cannot create a zstd context");
      const std::size_t got =
          ZSTD_decompressDCtx(zstd, out.data(), out.size(), src, static_cast<std::size_t>(n));
      if (ZSTD_isError(got)) {
        return fail(where + ": zstd: " + ZSTD_getErrorName(got));
      }
      if (got != size) {
        return fail(where + ": zstd data decompresses to " + std::to_string(got) +
                    " bytes, not its uncompressed_size " + std::to_string(size));
      }
      return true;
    }
    if (h.compression == "lz4") {
      LZ4F_dctx* dctx = nullptr;
      if (LZ4F_isError(LZ4F_createDecompressionContext(&dctx, LZ4F_VERSION))) {
        return fail(where + ": cannot create an lz4 context");
      }
      std::size_t in_pos = static_cast<std::size_t>(n), out_pos = 0, hint = 1;
      std::string why;
      LZ4F_frameInfo_t info{};
      hint = LZ4F_getFrameInfo(dctx, &info, src, &in_pos);  // in_pos: the header's bytes
      if (LZ4F_isError(hint)) {
        why = std::string("lz4: ") + LZ4F_getErrorName(hint);
      } else if (info.contentSize != 0 && info.contentSize != h.uncompressed_size) {
        why = "lz4 frame of " + std::to_string(info.contentSize) + " bytes but uncompressed_size " +
              std::to_string(h.uncompressed_size);
      } else {
        out.resize(size);
      }
      while (why.empty() && hint != 0) {
        std::size_t dst = out.size() - out_pos, src_left = static_cast<std::size_t>(n) - in_pos;
        hint = LZ4F_decompress(dctx, out.data() + out_pos, &dst, src + in_pos, &src_left, nullptr);
        if (LZ4F_isError(hint)) {
          why = std::string("lz4: ") + LZ4F_getErrorName(hint);
          break;
        }
        in_pos += src_left;
        out_pos += dst;
        if (dst == 0 && src_left == 0) break;  // no progress: input or output exhausted
      }
      LZ4F_freeDecompressionContext(dctx);
      if (!why.empty()) return fail(where + ": " + why);
      if (hint != 0 || out_pos != size || in_pos != n) {
        return fail(where + ": lz4 frame does not decompress to its uncompressed_size " +
                    std::to_string(size) + " (" + std::to_string(out_pos) + " bytes from " +
                    std::to_string(in_pos) + " of " + std::to_string(n) + ")");
      }
      return true;
    }
    return fail(where + ": unknown compression '" + h.compression + "'");
  }

  // The records of the chunk record `content` (at file offset `offset`), decompressed and
  // checked against its CRC, into plain.
  bool unpackChunk(const Bytes& record, std::uint64_t offset, Bytes& plain) {
    const std::string where = "chunk at offset " + std::to_string(offset);
    ChunkHead h;
    if (!parseChunkHead(record.data() + kPrefixBytes, record.size() - kPrefixBytes, h)) {
      return fail(where + ": its fields overrun the record (length " +
                  std::to_string(record.size() - kPrefixBytes) + ")");
    }
    if (!decompress(h, record.data() + kPrefixBytes + h.records_at, h.records_size, plain, where)) {
      return false;
    }
    if (options.check_crcs && h.uncompressed_crc != 0) {
      const std::uint32_t crc = crc32(plain.data(), plain.size());
      if (crc != h.uncompressed_crc) {
        return fail(where + ": uncompressed_crc mismatch (stored " + hex32(h.uncompressed_crc) +
                    ", computed " + hex32(crc) + ")");
      }
    }
    return true;
  }

  // Calls on_message(content_at, content_length, log_time) for every Message record in a
  // decompressed chunk; registers its Schema and Channel records.
  template <typename OnMessage>
  bool walkChunk(const Bytes& plain, std::uint64_t chunk_offset, OnMessage&& on_message) {
    std::uint64_t pos = 0;
    const std::uint64_t end = plain.size();
    while (pos < end) {
      auto where = [&] {
        return "chunk at offset " + std::to_string(chunk_offset) +
               ", record at uncompressed offset " + std::to_string(pos);
      };
      if (end - pos < kPrefixBytes) {
        return fail(where() + ": " + std::to_string(end - pos) + " bytes left, less than a record");
      }
      Cursor prefix(plain.data() + pos, kPrefixBytes);
      const std::uint8_t op = prefix.u8();
      const std::uint64_t length = prefix.u64();
      if (length > end - pos - kPrefixBytes) {
        return fail(where() + " (" + opName(op) + "): length " + std::to_string(length) +
                    " overruns the chunk (" + std::to_string(end - pos - kPrefixBytes) +
                    " bytes left)");
      }
      const std::uint8_t* content = plain.data() + pos + kPrefixBytes;
      if (op == kOpSchema) {
        SchemaRecord s;
        if (!parseSchema(content, length, s)) return fail(where() + ": Schema fields overrun it");
        addSchema(std::move(s));
      } else if (op == kOpChannel) {
        ChannelInfo c;
        if (!parseChannel(content, length, c)) return fail(where() + ": Channel fields overrun it");
        addChannel(std::move(c));
      } else if (op == kOpMessage) {
        if (length < kMessageFixedBytes) {
          return fail(where() + ": Message of " + std::to_string(length) + " bytes, less than " +
                      std::to_string(kMessageFixedBytes));
        }
        Cursor c(content, length);
        c.u16();
        c.u32();
        on_message(pos + kPrefixBytes, length, c.u64());
      }  // other records in a chunk are not for this reader
      pos += kPrefixBytes + length;
    }
    return true;
  }

  // Reads a chunk record at ref.offset (from a Chunk Index: checked to be a Chunk of that length).
  bool readChunkRecord(const ChunkRef& ref, Bytes& record) {
    const std::string where = "chunk at offset " + std::to_string(ref.offset);
    if (!readAt(ref.offset, ref.length, record)) return false;
    Cursor prefix(record.data(), record.size());
    const std::uint8_t op = prefix.u8();
    const std::uint64_t length = prefix.u64();
    if (op != kOpChunk) {
      return fail(where + ": the chunk index points at a " + opName(op) + " record, not a Chunk");
    }
    if (length != ref.length - kPrefixBytes) {
      return fail(where + ": record length " + std::to_string(length) +
                  " does not match the chunk index's chunk_length " + std::to_string(ref.length));
    }
    return true;
  }

  // Decompresses the chunk and queues its messages for the merge.
  bool loadChunk(const ChunkRef& ref) {
    Bytes record;
    if (!readChunkRecord(ref, record)) return false;
    int slot;
    if (!free_slots.empty()) {
      slot = free_slots.back();
      free_slots.pop_back();
    } else {
      slot = static_cast<int>(slots.size());
      slots.emplace_back();
    }
    Slot& s = slots[static_cast<std::size_t>(slot)];
    if (!unpackChunk(record, ref.offset, s.data)) return false;
    s.remaining = 0;
    const bool ok = walkChunk(s.data, ref.offset,
                              [&](std::uint64_t at, std::uint64_t length, std::uint64_t log_time) {
                                pending.push({log_time, ref.offset, at, slot, at, length});
                                ++s.remaining;
                              });
    if (!ok) return false;
    if (s.remaining == 0) releaseSlot(slot);
    return true;
  }

  void releaseSlot(int slot) {
    Bytes().swap(slots[static_cast<std::size_t>(slot)].data);
    free_slots.push_back(slot);
  }

  // ---- opening --------------------------------------------------------------------------------
  // The Header at offset 8; returns the offset after it (0 on failure).
  std::uint64_t readHeader() {
    if (file_size < kMagicBytes + kPrefixBytes) {
      fail("no Header record: the file ends at offset " + std::to_string(file_size));
      return 0;
    }
    Bytes prefix;
    if (!readAt(kMagicBytes, kPrefixBytes, prefix)) return 0;
    Cursor c(prefix.data(), prefix.size());
    const std::uint8_t op = c.u8();
    const std::uint64_t length = c.u64();
    if (op != kOpHeader) {
      fail("the first record (offset 8) is a " + opName(op) + " record, not the Header");
      return 0;
    }
    if (length > file_size - kMagicBytes - kPrefixBytes) {
      fail("Header at offset 8: length " + std::to_string(length) + " overruns the file (" +
           std::to_string(file_size) + " bytes)");
      return 0;
    }
    Bytes content;
    if (!readAt(kMagicBytes + kPrefixBytes, length, content)) return 0;
    Cursor h(content.data(), content.size());
    profile = h.string();
    library = h.string();
    if (!h.ok()) {
      fail("Header at offset 8: its fields overrun the record (length " + std::to_string(length) +
           ")");
      return 0;
    }
    return kMagicBytes + kPrefixBytes + length;
  }

  // Walks the records of [begin, end). bounded: end is a known section end (a record that
  // overruns it is an error); otherwise end is the end of the file of a writer that did not
  // close it, and the scan stops at the first record that is cut off (truncated).
  bool scan(std::uint64_t begin, std::uint64_t end, bool bounded) {
    std::uint64_t pos = begin;
    std::uint64_t count = 0;
    bool after_data_end = false;
    Bytes record, plain;
    auto stopTruncated = [&](const std::string& why) {
      truncated = true;
      truncation = why;
    };
    while (true) {
      if (pos == end) {
        if (!bounded) {
          stopTruncated("the file ends at offset " + std::to_string(pos) + " without a footer");
        }
        break;
      }
      const std::uint64_t left = end - pos;
      if (left < kPrefixBytes) {
        if (bounded) {
          return fail("record at offset " + std::to_string(pos) + ": " + std::to_string(left) +
                      " bytes left before offset " + std::to_string(end) + ", less than a record");
        }
        stopTruncated("a record prefix at offset " + std::to_string(pos) + " is cut off (" +
                      std::to_string(left) + " bytes): read up to offset " + std::to_string(pos));
        break;
      }
      if (!readAt(pos, kPrefixBytes, record)) return false;
      Cursor prefix(record.data(), record.size());
      const std::uint8_t op = prefix.u8();
      const std::uint64_t length = prefix.u64();
      if (length > left - kPrefixBytes) {
        const std::string what = opName(op) + " record at offset " + std::to_string(pos) +
                                 " has length " + std::to_string(length) + " but " +
                                 std::to_string(left - kPrefixBytes) + " bytes follow";
        if (bounded) return fail(what + " before offset " + std::to_string(end));
        stopTruncated(what + " (cut off): read up to offset " + std::to_string(pos));
        break;
      }
      const std::string where = opName(op) + " record at offset " + std::to_string(pos);
      const std::uint64_t total = kPrefixBytes + length;
      if (op == kOpHeader) {
        return fail(where + ": a second Header");
      } else if (op == kOpFooter) {
        if (bounded) return fail(where + ": a Footer before the end of the file");
        stopTruncated("Footer at offset " + std::to_string(pos) +
                      " without the trailing magic: read up to offset " + std::to_string(pos));
        break;
      } else if (op == kOpSchema || op == kOpChannel || op == kOpStatistics) {
        if (!readAt(pos, total, record)) return false;
        const std::uint8_t* content = record.data() + kPrefixBytes;
        if (op == kOpSchema) {
          SchemaRecord s;
          if (!parseSchema(content, length, s)) return fail(where + ": fields overrun it");
          addSchema(std::move(s));
        } else if (op == kOpChannel) {
          ChannelInfo c;
          if (!parseChannel(content, length, c)) return fail(where + ": fields overrun it");
          addChannel(std::move(c));
        } else {
          FileStatistics s;
          if (!parseStatistics(content, length, s)) return fail(where + ": fields overrun it");
          statistics = std::move(s);
        }
      } else if (op == kOpMessage) {
        if (after_data_end) return fail(where + ": after the Data End record");
        if (length < kMessageFixedBytes) {
          return fail(where + ": " + std::to_string(length) + " bytes, less than " +
                      std::to_string(kMessageFixedBytes));
        }
        if (!readAt(pos + kPrefixBytes, kMessageFixedBytes, record)) return false;
        Cursor c(record.data(), record.size());
        const std::uint16_t channel = c.u16();
        c.u32();
        const std::uint64_t log_time = c.u64();
        loose_messages.push_back({log_time, pos, 0, -1, pos + kPrefixBytes, length});
        ++scanned_channel_counts[channel];
        ++count;
      } else if (op == kOpChunk) {
        if (after_data_end) return fail(where + ": after the Data End record");
        if (!readAt(pos, total, record)) return false;
        if (!unpackChunk(record, pos, plain)) return false;
        ChunkRef ref{pos, total, ~std::uint64_t{0}, 0};
        std::uint64_t in_chunk = 0;
        const bool ok =
            walkChunk(plain, pos, [&](std::uint64_t at, std::uint64_t, std::uint64_t log_time) {
              ref.message_start_time = std::min(ref.message_start_time, log_time);
              ref.message_end_time = std::max(ref.message_end_time, log_time);
              Cursor c(plain.data() + at, kMessageFixedBytes);
              ++scanned_channel_counts[c.u16()];
              ++in_chunk;
            });
        if (!ok) return false;
        if (in_chunk > 0) chunks.push_back(ref);  // a chunk without messages adds nothing
        count += in_chunk;
      } else if (op == kOpDataEnd) {
        after_data_end = true;
      }  // Message Index, Chunk Index, Attachment, Metadata, Summary Offset: not needed here
      pos += total;
    }
    scanned_messages = count;
    return true;
  }

  // Footer and summary. Returns false on an error; sets `scan_from`/`scan_to` when the data
  // section must be scanned (no summary, or no Chunk Index in it).
  bool readSummary(std::uint64_t header_end, bool& needs_scan, std::uint64_t& scan_end) {
    const std::uint64_t footer_offset =
        file_size - kMagicBytes - kPrefixBytes - kFooterContentBytes;
    Bytes footer;
    if (!readAt(footer_offset, kPrefixBytes + kFooterContentBytes, footer)) return false;
    Cursor c(footer.data(), footer.size());
    const std::uint8_t op = c.u8();
    const std::uint64_t length = c.u64();
    const std::uint64_t summary_start = c.u64();
    const std::uint64_t summary_offset_start = c.u64();
    const std::uint32_t summary_crc = c.u32();
    const std::string where = "Footer at offset " + std::to_string(footer_offset);
    if (op != kOpFooter || length != kFooterContentBytes) {
      return fail("the trailing magic is not preceded by a Footer record (offset " +
                  std::to_string(footer_offset) + ": " + opName(op) + ", length " +
                  std::to_string(length) + ")");
    }
    if (summary_start == 0 || !options.use_summary) {
      needs_scan = true;
      scan_end = footer_offset;
      return true;
    }
    if (summary_start < header_end || summary_start > footer_offset) {
      return fail(where + ": summary_start " + std::to_string(summary_start) + " lies outside [" +
                  std::to_string(header_end) + ", " + std::to_string(footer_offset) + "]");
    }
    if (summary_offset_start != 0 &&
        (summary_offset_start < summary_start || summary_offset_start > footer_offset)) {
      return fail(where + ": summary_offset_start " + std::to_string(summary_offset_start) +
                  " lies outside [" + std::to_string(summary_start) + ", " +
                  std::to_string(footer_offset) + "]");
    }
    // summary_crc covers the summary start up to and including the footer's summary_offset_start.
    Bytes summary;
    if (!readAt(summary_start, footer_offset + kPrefixBytes + 16 - summary_start, summary)) {
      return false;
    }
    if (options.check_crcs && summary_crc != 0) {
      const std::uint32_t crc = crc32(summary.data(), summary.size());
      if (crc != summary_crc) {
        return fail("summary_crc mismatch over the summary at offset " +
                    std::to_string(summary_start) + " (stored " + hex32(summary_crc) +
                    ", computed " + hex32(crc) + ")");
      }
    }
    const std::uint64_t end =
        (summary_offset_start != 0 ? summary_offset_start : footer_offset) - summary_start;
    std::uint64_t pos = 0;
    bool have_chunk_index = false;
    while (pos < end) {
      const std::uint64_t at = summary_start + pos;
      if (end - pos < kPrefixBytes) {
        return fail("summary record at offset " + std::to_string(at) + ": " +
                    std::to_string(end - pos) + " bytes left, less than a record");
      }
      Cursor p(summary.data() + pos, kPrefixBytes);
      const std::uint8_t rop = p.u8();
      const std::uint64_t rlen = p.u64();
      const std::string rwhere = opName(rop) + " record at offset " + std::to_string(at);
      if (rlen > end - pos - kPrefixBytes) {
        return fail(rwhere + ": length " + std::to_string(rlen) + " overruns the summary (" +
                    std::to_string(end - pos - kPrefixBytes) + " bytes left)");
      }
      const std::uint8_t* content = summary.data() + pos + kPrefixBytes;
      if (rop == kOpSchema) {
        SchemaRecord s;
        if (!parseSchema(content, rlen, s)) return fail(rwhere + ": fields overrun it");
        addSchema(std::move(s));
      } else if (rop == kOpChannel) {
        ChannelInfo ch;
        if (!parseChannel(content, rlen, ch)) return fail(rwhere + ": fields overrun it");
        addChannel(std::move(ch));
      } else if (rop == kOpStatistics) {
        FileStatistics s;
        if (!parseStatistics(content, rlen, s)) return fail(rwhere + ": fields overrun it");
        statistics = std::move(s);
      } else if (rop == kOpChunkIndex) {
        // Chunk Index: message_start_time, message_end_time, chunk_start_offset, chunk_length,
        // message_index_offsets, message_index_length, compression, compressed_size,
        // uncompressed_size (only the first four are needed).
        Cursor ci(content, rlen);
        ChunkRef ref;
        ref.message_start_time = ci.u64();
        ref.message_end_time = ci.u64();
        ref.offset = ci.u64();
        ref.length = ci.u64();
        if (!ci.ok()) return fail(rwhere + ": fields overrun it");
        if (ref.offset < header_end || ref.length < kPrefixBytes || ref.offset > summary_start ||
            ref.length > summary_start - ref.offset) {
          return fail(rwhere + ": chunk_start_offset " + std::to_string(ref.offset) +
                      " with chunk_length " + std::to_string(ref.length) +
                      " lies outside the data section [" + std::to_string(header_end) + ", " +
                      std::to_string(summary_start) + ")");
        }
        chunks.push_back(ref);
        have_chunk_index = true;
      }  // Attachment Index, Metadata Index: not needed here
      pos += kPrefixBytes + rlen;
    }
    summary_read = true;
    if (!have_chunk_index && (!statistics || statistics->message_count > 0)) {
      needs_scan = true;  // an unchunked file (or one indexed otherwise): find the messages
      scan_end = summary_start;
    }
    return true;
  }

  bool openFile(const std::string& file_path) {
    path = file_path;
    fd = ::open(file_path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      error = "cannot open '" + file_path + "': " + std::strerror(errno);
      return false;
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0) return fail(std::string("cannot stat: ") + std::strerror(errno));
    if (!S_ISREG(st.st_mode)) return fail("not a regular file");
    file_size = static_cast<std::uint64_t>(st.st_size);
    Bytes magic;
    if (file_size < kMagicBytes) {
      return fail("not an MCAP file (" + std::to_string(file_size) +
                  " bytes, less than the magic)");
    }
    if (!readAt(0, kMagicBytes, magic)) return false;
    if (!std::equal(magic.begin(), magic.end(), kMagic)) {
      return fail("not an MCAP file (bad magic at offset 0)");
    }
    const std::uint64_t header_end = readHeader();
    if (header_end == 0) return false;

    bool closed = false;  // a footer and the trailing magic
    const std::uint64_t tail_bytes = kPrefixBytes + kFooterContentBytes + kMagicBytes;
    if (file_size >= header_end + tail_bytes) {
      if (!readAt(file_size - kMagicBytes, kMagicBytes, magic)) return false;
      closed = std::equal(magic.begin(), magic.end(), kMagic);
    }
    bool needs_scan = !closed;
    std::uint64_t scan_end = file_size;
    if (closed && !readSummary(header_end, needs_scan, scan_end)) return false;
    if (needs_scan && !scan(header_end, scan_end, closed)) return false;
    std::sort(chunks.begin(), chunks.end(), [](const ChunkRef& a, const ChunkRef& b) {
      return a.message_start_time != b.message_start_time
                 ? a.message_start_time < b.message_start_time
                 : a.offset < b.offset;
    });
    const std::map<std::uint16_t, std::uint64_t>& counts =
        statistics ? statistics->channel_message_counts : scanned_channel_counts;
    for (auto& [id, channel] : channels) {
      const auto it = counts.find(id);
      channel.message_count = it == counts.end() ? 0 : it->second;
    }
    rewindMerge();
    return true;
  }

  void rewindMerge() {
    clearMerge();
    for (const Pending& p : loose_messages) pending.push(p);
  }

  // ---- iterating ------------------------------------------------------------------------------
  bool nextMessage(MessageRecord& message) {
    // Every chunk that may hold a message at or before the earliest pending one is loaded
    // first: chunks are sorted by message_start_time.
    while (next_chunk < chunks.size() &&
           (pending.empty() || chunks[next_chunk].message_start_time <= pending.top().log_time)) {
      if (!loadChunk(chunks[next_chunk++])) return false;
    }
    if (pending.empty()) return false;
    const Pending p = pending.top();
    pending.pop();
    const std::uint8_t* content = nullptr;
    if (p.slot >= 0) {
      content = slots[static_cast<std::size_t>(p.slot)].data.data() + p.at;
    } else {
      if (!readAt(p.at, p.length, scratch)) return false;
      content = scratch.data();
    }
    auto where = [&p] {
      return p.slot >= 0
                 ? "Message at uncompressed offset " + std::to_string(p.chunk_pos - kPrefixBytes) +
                       " of the chunk at offset " + std::to_string(p.file_pos)
                 : "Message record at offset " + std::to_string(p.file_pos);
    };
    Cursor c(content, p.length);
    message.channel_id = c.u16();
    message.sequence = c.u32();
    message.log_time_ns = c.u64();
    message.publish_time_ns = c.u64();
    message.data.assign(c.here(), c.here() + c.remaining());
    if (p.slot >= 0) {
      Slot& s = slots[static_cast<std::size_t>(p.slot)];
      if (--s.remaining == 0) releaseSlot(p.slot);
    }
    const auto channel = channels.find(message.channel_id);
    if (channel == channels.end()) {
      return fail(where() + ": channel " + std::to_string(message.channel_id) +
                  " has no Channel record");
    }
    message.topic = channel->second.topic;
    message.schema_name = {};
    if (channel->second.schema_id != 0) {
      const auto schema = schemas.find(channel->second.schema_id);
      if (schema == schemas.end()) {
        return fail(where() + ": channel " + std::to_string(message.channel_id) + " names schema " +
                    std::to_string(channel->second.schema_id) + ", which has no Schema record");
      }
      message.schema_name = schema->second.name;
    }
    return true;
  }
};

Reader::Reader() : impl_(std::make_unique<Impl>()) {}
Reader::~Reader() = default;

std::optional<std::string> Reader::open(const std::string& path, const ReaderOptions& options) {
  Impl& m = *impl_;
  m.reset();
  m.options = options;
  try {
    if (m.openFile(path)) return std::nullopt;
  } catch (const std::exception& e) {  // bad_alloc on a huge (but in-file) record
    m.fail(std::string("reading failed: ") + e.what());
  }
  // Nothing of a file that failed stays readable; path() and error() still tell what failed.
  const std::string error = m.error;
  m.reset();
  m.path = path;
  m.error = error;
  return error;
}

void Reader::close() { impl_->reset(); }

bool Reader::next(MessageRecord& message) {
  Impl& m = *impl_;
  if (m.fd < 0 || !m.error.empty()) return false;
  try {
    return m.nextMessage(message);
  } catch (const std::exception& e) {
    return m.fail(std::string("reading failed: ") + e.what());
  }
}

void Reader::rewind() {
  if (impl_->fd >= 0 && impl_->error.empty()) impl_->rewindMerge();
}

bool Reader::isOpen() const { return impl_->fd >= 0; }
std::string Reader::path() const { return impl_->path; }
std::string Reader::error() const { return impl_->error; }
bool Reader::truncated() const { return impl_->truncated; }
std::string Reader::truncation() const { return impl_->truncation; }
bool Reader::summaryRead() const { return impl_->summary_read; }
std::string Reader::profile() const { return impl_->profile; }
std::string Reader::library() const { return impl_->library; }
const std::map<std::uint16_t, SchemaRecord>& Reader::schemas() const { return impl_->schemas; }
const std::map<std::uint16_t, ChannelInfo>& Reader::channels() const { return impl_->channels; }
std::optional<FileStatistics> Reader::statistics() const { return impl_->statistics; }
std::uint64_t Reader::fileBytes() const { return impl_->file_size; }

std::optional<std::uint64_t> Reader::messageCount() const {
  if (impl_->statistics) return impl_->statistics->message_count;
  return impl_->scanned_messages;
}

}  // namespace trustfly::mcap
