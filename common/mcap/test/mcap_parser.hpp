// A minimal MCAP reader for the tests, written from the specification alone (shares no code
// with the writer): walks records, decodes the ones the writer emits, decompresses chunks with
// libzstd / liblz4 and checks CRCs with zlib's crc32. Malformed input throws ParseError.
#pragma once

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace mcap_test {

using Bytes = std::vector<std::uint8_t>;

struct ParseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline const Bytes kMagic = {0x89, 0x4D, 0x43, 0x41, 0x50, 0x30, 0x0D, 0x0A};

inline Bytes readFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ParseError("cannot open " + path);
  return Bytes(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

inline std::uint32_t zlibCrc(const std::uint8_t* p, std::size_t n) {
  return static_cast<std::uint32_t>(::crc32(0L, p, static_cast<uInt>(n)));
}

// Little-endian reads with bounds checks.
class Cursor {
 public:
  Cursor(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  std::uint64_t le(int bytes) {
    need(static_cast<std::size_t>(bytes));
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= std::uint64_t{p_[pos_ + i]} << (8 * i);
    pos_ += static_cast<std::size_t>(bytes);
    return v;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  std::string string() {
    const std::uint32_t n = u32();
    need(n);
    std::string s(reinterpret_cast<const char*>(p_ + pos_), n);
    pos_ += n;
    return s;
  }
  Bytes bytes(std::size_t n) {
    need(n);
    Bytes b(p_ + pos_, p_ + pos_ + n);
    pos_ += n;
    return b;
  }
  Bytes rest() { return bytes(n_ - pos_); }
  std::size_t pos() const { return pos_; }
  std::size_t remaining() const { return n_ - pos_; }
  void expectEnd(const char* what) const {
    if (pos_ != n_) {
      throw ParseError(std::string(what) + ": " + std::to_string(n_ - pos_) + " bytes left over");
    }
  }

 private:
  void need(std::size_t k) const {
    if (k > n_ - pos_) throw ParseError("record truncated");
  }
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_ = 0;
};

struct Record {
  std::uint8_t op = 0;
  std::uint64_t offset = 0;  // of the opcode, from the start of the buffer walked
  std::uint64_t length = 0;  // content length
  const std::uint8_t* content = nullptr;
  std::uint64_t total() const { return 1 + 8 + length; }
  Cursor cursor() const { return Cursor(content, static_cast<std::size_t>(length)); }
};

// <opcode u8><length u64><content> ... over [begin, end) of buf.
inline std::vector<Record> walk(const std::uint8_t* buf, std::size_t begin, std::size_t end) {
  std::vector<Record> out;
  std::size_t pos = begin;
  while (pos < end) {
    if (end - pos < 9) throw ParseError("record prefix truncated at " + std::to_string(pos));
    Record r;
    r.op = buf[pos];
    r.offset = pos;
    Cursor c(buf + pos + 1, 8);
    r.length = c.u64();
    if (r.length > end - pos - 9) throw ParseError("record overruns at " + std::to_string(pos));
    r.content = buf + pos + 9;
    out.push_back(r);
    pos += static_cast<std::size_t>(r.total());
  }
  return out;
}

struct Header {
  std::string profile, library;
};
inline Header parseHeader(const Record& r) {
  Cursor c = r.cursor();
  Header h{c.string(), c.string()};
  c.expectEnd("Header");
  return h;
}

struct Schema {
  std::uint16_t id = 0;
  std::string name, encoding, data;
};
inline Schema parseSchema(const Record& r) {
  Cursor c = r.cursor();
  Schema s;
  s.id = c.u16();
  s.name = c.string();
  s.encoding = c.string();
  s.data = c.string();  // uint32 length-prefixed bytes
  c.expectEnd("Schema");
  return s;
}

struct Channel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};
inline Channel parseChannel(const Record& r) {
  Cursor c = r.cursor();
  Channel ch;
  ch.id = c.u16();
  ch.schema_id = c.u16();
  ch.topic = c.string();
  ch.message_encoding = c.string();
  const std::uint32_t map_bytes = c.u32();
  const std::size_t end = c.pos() + map_bytes;
  while (c.pos() < end) {
    std::string k = c.string();
    ch.metadata[k] = c.string();
  }
  if (c.pos() != end) throw ParseError("Channel metadata overruns its length");
  c.expectEnd("Channel");
  return ch;
}

struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  Bytes data;
};
inline Message parseMessage(const Record& r) {
  Cursor c = r.cursor();
  Message m;
  m.channel_id = c.u16();
  m.sequence = c.u32();
  m.log_time = c.u64();
  m.publish_time = c.u64();
  m.data = c.rest();
  return m;
}

struct Chunk {
  std::uint64_t message_start_time = 0, message_end_time = 0, uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string compression;
  Bytes records;  // as stored (compressed)
};
inline Chunk parseChunk(const Record& r) {
  Cursor c = r.cursor();
  Chunk k;
  k.message_start_time = c.u64();
  k.message_end_time = c.u64();
  k.uncompressed_size = c.u64();
  k.uncompressed_crc = c.u32();
  k.compression = c.string();
  const std::uint64_t n = c.u64();
  if (n != c.remaining()) throw ParseError("Chunk records length does not match the record");
  k.records = c.rest();
  return k;
}

inline Bytes decompress(const Chunk& k) {
  const std::size_t size = static_cast<std::size_t>(k.uncompressed_size);
  if (k.compression.empty()) return k.records;
  Bytes out(size);
  if (k.compression == "zstd") {
    const std::size_t n =
        ZSTD_decompress(out.data(), out.size(), k.records.data(), k.records.size());
    if (ZSTD_isError(n) || n != size) {
      throw ParseError("zstd chunk does not decompress to its size");
    }
    return out;
  }
  if (k.compression == "lz4") {
    LZ4F_dctx* dctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&dctx, LZ4F_VERSION))) {
      throw ParseError("lz4 context");
    }
    std::size_t in_pos = 0, out_pos = 0, hint = 1;
    while (hint != 0 && in_pos < k.records.size()) {
      std::size_t dst = out.size() - out_pos, src = k.records.size() - in_pos;
      hint = LZ4F_decompress(dctx, out.data() + out_pos, &dst, k.records.data() + in_pos, &src,
                             nullptr);
      if (LZ4F_isError(hint)) {
        LZ4F_freeDecompressionContext(dctx);
        throw ParseError(std::string("lz4: ") + LZ4F_getErrorName(hint));
      }
      in_pos += src;
      out_pos += dst;
      if (dst == 0 && src == 0) break;
    }
    LZ4F_freeDecompressionContext(dctx);
    if (hint != 0 || out_pos != size || in_pos != k.records.size()) {
      throw ParseError("lz4 chunk does not decompress to its size");
    }
    return out;
  }
  throw ParseError("unknown compression " + k.compression);
}

struct MessageIndex {
  std::uint16_t channel_id = 0;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> records;  // (log_time, offset)
};
inline MessageIndex parseMessageIndex(const Record& r) {
  Cursor c = r.cursor();
  MessageIndex m;
  m.channel_id = c.u16();
  const std::uint32_t n = c.u32();
  if (n % 16 != 0) throw ParseError("MessageIndex array length not a multiple of 16");
  for (std::uint32_t i = 0; i < n / 16; ++i) {
    const std::uint64_t t = c.u64();
    m.records.emplace_back(t, c.u64());
  }
  c.expectEnd("MessageIndex");
  return m;
}

struct ChunkIndex {
  std::uint64_t message_start_time = 0, message_end_time = 0, chunk_start_offset = 0,
                chunk_length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};
inline ChunkIndex parseChunkIndex(const Record& r) {
  Cursor c = r.cursor();
  ChunkIndex k;
  k.message_start_time = c.u64();
  k.message_end_time = c.u64();
  k.chunk_start_offset = c.u64();
  k.chunk_length = c.u64();
  const std::uint32_t n = c.u32();
  if (n % 10 != 0) throw ParseError("message_index_offsets length not a multiple of 10");
  for (std::uint32_t i = 0; i < n / 10; ++i) {
    const std::uint16_t ch = c.u16();
    k.message_index_offsets[ch] = c.u64();
  }
  k.message_index_length = c.u64();
  k.compression = c.string();
  k.compressed_size = c.u64();
  k.uncompressed_size = c.u64();
  c.expectEnd("ChunkIndex");
  return k;
}

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};
inline Statistics parseStatistics(const Record& r) {
  Cursor c = r.cursor();
  Statistics s;
  s.message_count = c.u64();
  s.schema_count = c.u16();
  s.channel_count = c.u32();
  s.attachment_count = c.u32();
  s.metadata_count = c.u32();
  s.chunk_count = c.u32();
  s.message_start_time = c.u64();
  s.message_end_time = c.u64();
  const std::uint32_t n = c.u32();
  if (n % 10 != 0) throw ParseError("channel_message_counts length not a multiple of 10");
  for (std::uint32_t i = 0; i < n / 10; ++i) {
    const std::uint16_t ch = c.u16();
    s.channel_message_counts[ch] = c.u64();
  }
  c.expectEnd("Statistics");
  return s;
}

struct SummaryOffset {
  std::uint8_t group_opcode = 0;
  std::uint64_t group_start = 0, group_length = 0;
};
inline SummaryOffset parseSummaryOffset(const Record& r) {
  Cursor c = r.cursor();
  SummaryOffset s;
  s.group_opcode = c.u8();
  s.group_start = c.u64();
  s.group_length = c.u64();
  c.expectEnd("SummaryOffset");
  return s;
}

struct Footer {
  std::uint64_t summary_start = 0, summary_offset_start = 0;
  std::uint32_t summary_crc = 0;
};
inline Footer parseFooter(const Record& r) {
  Cursor c = r.cursor();
  Footer f;
  f.summary_start = c.u64();
  f.summary_offset_start = c.u64();
  f.summary_crc = c.u32();
  c.expectEnd("Footer");
  return f;
}

}  // namespace mcap_test
