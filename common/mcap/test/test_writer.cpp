// trustfly::mcap::Writer against the MCAP specification: exact bytes of the small records, and
// whole files parsed back by mcap_parser.hpp (an independent reader) with every offset, length,
// index and CRC checked.
#include "mcap_parser.hpp"
#include "test_files.hpp"
#include "trustfly/mcap/crc32.hpp"
#include "trustfly/mcap/writer.hpp"

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

namespace trustfly::mcap {
namespace {

using mcap_test::Bytes;
using mcap_test::Record;

const std::string kQos =
    "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: "
    "2147483647\n    nsec: 4294967295\n";
const std::map<std::string, std::string> kRos2Metadata = {{kOfferedQosProfilesKey, kQos}};
const std::string kTwistMsg = "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n";

std::uint64_t le(const Bytes& b, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= std::uint64_t{b.at(at + i)} << (8 * i);
  return v;
}

// What a full validation found in a file.
struct Parsed {
  mcap_test::Header header;
  std::map<std::uint16_t, mcap_test::Schema> schemas;    // from the chunks
  std::map<std::uint16_t, mcap_test::Channel> channels;  // from the chunks
  std::vector<mcap_test::Message> messages;              // file order
  std::vector<mcap_test::Chunk> chunks;
  std::vector<Bytes> uncompressed_chunks;
  mcap_test::Statistics statistics;
  std::vector<std::uint8_t> summary_opcodes;  // in file order
};

// Walks the whole file and checks every structural rule of the spec the writer must meet.
// Failures are reported through gtest; the returned content is what was readable.
Parsed validate(const Bytes& f) {
  using namespace mcap_test;
  Parsed out;
  EXPECT_GE(f.size(), 16u);
  if (f.size() < 16) return out;
  // Magic at both ends.
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), f.begin())) << "leading magic";
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), f.end() - 8)) << "trailing magic";

  // The whole file between the magics is a sequence of records.
  const std::vector<Record> records = walk(f.data(), 8, f.size() - 8);
  EXPECT_GE(records.size(), 3u);
  if (records.size() < 3) return out;
  EXPECT_EQ(records.front().op, 0x01) << "first record is the Header";
  out.header = parseHeader(records.front());
  const Record& footer_record = records.back();
  EXPECT_EQ(footer_record.op, 0x02) << "last record is the Footer";
  EXPECT_EQ(footer_record.length, 20u);
  const Footer footer = parseFooter(footer_record);

  // Data section: Chunk and MessageIndex records, then DataEnd.
  std::size_t i = 1;
  struct ChunkSeen {
    const Record* record;
    Chunk chunk;
    std::map<std::uint16_t, std::uint64_t> index_offsets;
    std::uint64_t index_length = 0;
  };
  std::vector<ChunkSeen> chunks;
  for (; i < records.size() && records[i].op != 0x0F; ++i) {
    const Record& r = records[i];
    if (r.op == 0x06) {
      ChunkSeen seen{&r, parseChunk(r), {}, 0};
      const Bytes plain = decompress(seen.chunk);
      EXPECT_EQ(plain.size(), seen.chunk.uncompressed_size);
      EXPECT_NE(seen.chunk.uncompressed_crc, 0u);
      EXPECT_EQ(zlibCrc(plain.data(), plain.size()), seen.chunk.uncompressed_crc)
          << "uncompressed_crc of chunk at " << r.offset;
      // Inside: Schema, Channel, Message records only.
      std::map<std::uint64_t, Message> by_offset;
      std::uint64_t t_min = ~0ull, t_max = 0;
      for (const Record& inner : walk(plain.data(), 0, plain.size())) {
        if (inner.op == 0x03) {
          const Schema s = parseSchema(inner);
          EXPECT_NE(s.id, 0) << "schema id 0 is invalid";
          EXPECT_EQ(out.schemas.count(s.id), 0u) << "schema " << s.id << " twice";
          out.schemas[s.id] = s;
        } else if (inner.op == 0x04) {
          const Channel c = parseChannel(inner);
          EXPECT_TRUE(c.schema_id == 0 || out.schemas.count(c.schema_id))
              << "channel " << c.id << " before its schema";
          out.channels[c.id] = c;
        } else if (inner.op == 0x05) {
          const Message m = parseMessage(inner);
          EXPECT_EQ(out.channels.count(m.channel_id), 1u) << "message before its channel";
          t_min = std::min(t_min, m.log_time);
          t_max = std::max(t_max, m.log_time);
          by_offset[inner.offset] = m;
          out.messages.push_back(m);
        } else {
          ADD_FAILURE() << "unexpected opcode " << int(inner.op) << " in a chunk";
        }
      }
      EXPECT_EQ(seen.chunk.message_start_time, by_offset.empty() ? 0 : t_min);
      EXPECT_EQ(seen.chunk.message_end_time, by_offset.empty() ? 0 : t_max);
      // The Message Index records right after it: one per channel with messages, each entry
      // (log_time, offset) pointing at a Message of that channel.
      std::size_t covered = 0;
      std::size_t j = i + 1;
      for (; j < records.size() && records[j].op == 0x07; ++j) {
        const MessageIndex mi = parseMessageIndex(records[j]);
        EXPECT_EQ(seen.index_offsets.count(mi.channel_id), 0u) << "two indexes for a channel";
        seen.index_offsets[mi.channel_id] = records[j].offset;
        seen.index_length += records[j].total();
        for (std::size_t e = 0; e < mi.records.size(); ++e) {
          const auto [log_time, offset] = mi.records[e];
          auto it = by_offset.find(offset);
          if (it == by_offset.end()) {
            ADD_FAILURE() << "index offset " << offset << " is not a message";
            continue;
          }
          EXPECT_EQ(it->second.channel_id, mi.channel_id);
          EXPECT_EQ(it->second.log_time, log_time);
          if (e > 0) {
            EXPECT_LE(mi.records[e - 1].first, log_time) << "index in log-time order";
          }
          ++covered;
        }
      }
      EXPECT_EQ(covered, by_offset.size()) << "every message of the chunk is indexed once";
      out.uncompressed_chunks.push_back(plain);
      out.chunks.push_back(seen.chunk);
      chunks.push_back(std::move(seen));
      i = j - 1;
    } else {
      ADD_FAILURE() << "unexpected opcode " << int(r.op) << " in the data section at " << r.offset;
    }
  }
  EXPECT_LT(i, records.size()) << "no DataEnd";
  if (i >= records.size()) return out;
  const Record& data_end = records[i];
  EXPECT_EQ(data_end.length, 4u);
  const std::uint32_t data_crc = data_end.cursor().u32();
  EXPECT_EQ(data_crc, zlibCrc(f.data(), data_end.offset)) << "data_section_crc";

  // Summary section: starts right after DataEnd, grouped by opcode, then the summary offsets.
  EXPECT_EQ(footer.summary_start, data_end.offset + data_end.total());
  std::size_t k = i + 1;
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> runs;  // op -> start, length
  std::vector<ChunkIndex> chunk_indexes;
  std::map<std::uint16_t, Bytes> summary_schema_bytes, summary_channel_bytes;
  std::uint8_t last_op = 0;
  int statistics_seen = 0;
  for (; k + 1 < records.size() && records[k].op != 0x0E; ++k) {
    const Record& r = records[k];
    if (r.op != last_op) {
      EXPECT_EQ(runs.count(r.op), 0u) << "summary opcode " << int(r.op) << " not grouped";
      runs[r.op] = {r.offset, 0};
      out.summary_opcodes.push_back(r.op);
      last_op = r.op;
    }
    runs[r.op].second += r.total();
    const Bytes raw(f.begin() + r.offset, f.begin() + r.offset + r.total());
    if (r.op == 0x03) {
      summary_schema_bytes[parseSchema(r).id] = raw;
    } else if (r.op == 0x04) {
      summary_channel_bytes[parseChannel(r).id] = raw;
      EXPECT_EQ(statistics_seen, 0) << "Channel records precede the Statistics record";
    } else if (r.op == 0x08) {
      chunk_indexes.push_back(parseChunkIndex(r));
    } else if (r.op == 0x0B) {
      ++statistics_seen;
      out.statistics = parseStatistics(r);
    } else {
      ADD_FAILURE() << "unexpected opcode " << int(r.op) << " in the summary";
    }
  }
  EXPECT_EQ(statistics_seen, 1);
  EXPECT_EQ(footer.summary_offset_start, records[k].offset);
  std::set<std::uint8_t> offset_groups;
  for (; k + 1 < records.size(); ++k) {
    EXPECT_EQ(records[k].op, 0x0E) << "only Summary Offset records before the footer";
    const SummaryOffset so = parseSummaryOffset(records[k]);
    offset_groups.insert(so.group_opcode);
    if (runs.count(so.group_opcode) == 0) {
      ADD_FAILURE() << "offset for an absent group " << int(so.group_opcode);
      continue;
    }
    EXPECT_EQ(so.group_start, runs[so.group_opcode].first) << "group " << int(so.group_opcode);
    EXPECT_EQ(so.group_length, runs[so.group_opcode].second) << "group " << int(so.group_opcode);
  }
  EXPECT_EQ(offset_groups.size(), runs.size()) << "a Summary Offset for every group";
  // summary_crc: summary start up to and including the footer's summary_offset_start.
  EXPECT_EQ(footer.summary_crc,
            zlibCrc(f.data() + footer.summary_start,
                    footer_record.offset + 1 + 8 + 8 + 8 - footer.summary_start));

  // Summary copies are identical to the records in the chunks.
  EXPECT_EQ(summary_schema_bytes.size(), out.schemas.size());
  EXPECT_EQ(summary_channel_bytes.size(), out.channels.size());
  for (const auto& [id, raw] : summary_channel_bytes) {
    const mcap_test::Channel c = parseChannel(walk(raw.data(), 0, raw.size()).at(0));
    EXPECT_EQ(c.topic, out.channels[id].topic);
    EXPECT_EQ(c.metadata, out.channels[id].metadata);
  }

  // One Chunk Index per chunk, pointing at it and at its message indexes.
  EXPECT_EQ(chunk_indexes.size(), chunks.size());
  for (std::size_t c = 0; c < std::min(chunk_indexes.size(), chunks.size()); ++c) {
    const ChunkIndex& ci = chunk_indexes[c];
    const ChunkSeen& seen = chunks[c];
    EXPECT_EQ(ci.chunk_start_offset, seen.record->offset);
    EXPECT_EQ(f.at(ci.chunk_start_offset), 0x06) << "chunk_start_offset points at a Chunk";
    EXPECT_EQ(ci.chunk_length, seen.record->total());
    EXPECT_EQ(ci.message_index_offsets, seen.index_offsets);
    for (const auto& [channel, offset] : ci.message_index_offsets) {
      EXPECT_EQ(f.at(offset), 0x07) << "message index offset of channel " << channel;
      EXPECT_EQ(le(f, offset + 9, 2), channel);
    }
    EXPECT_EQ(ci.message_index_length, seen.index_length);
    EXPECT_EQ(ci.compression, seen.chunk.compression);
    EXPECT_EQ(ci.compressed_size, seen.chunk.records.size());
    EXPECT_EQ(ci.uncompressed_size, seen.chunk.uncompressed_size);
    EXPECT_EQ(ci.message_start_time, seen.chunk.message_start_time);
    EXPECT_EQ(ci.message_end_time, seen.chunk.message_end_time);
  }

  // Statistics agree with what the file holds.
  const Statistics& s = out.statistics;
  EXPECT_EQ(s.message_count, out.messages.size());
  EXPECT_EQ(s.schema_count, out.schemas.size());
  EXPECT_EQ(s.channel_count, out.channels.size());
  EXPECT_EQ(s.attachment_count, 0u);
  EXPECT_EQ(s.metadata_count, 0u);
  EXPECT_EQ(s.chunk_count, chunks.size());
  std::map<std::uint16_t, std::uint64_t> counts;
  for (const auto& [id, c] : out.channels) counts[id] = 0;
  std::uint64_t t_min = 0, t_max = 0;
  for (std::size_t m = 0; m < out.messages.size(); ++m) {
    ++counts[out.messages[m].channel_id];
    t_min = m == 0 ? out.messages[m].log_time : std::min(t_min, out.messages[m].log_time);
    t_max = std::max(t_max, out.messages[m].log_time);
  }
  EXPECT_EQ(s.channel_message_counts, counts);
  EXPECT_EQ(s.message_start_time, t_min);
  EXPECT_EQ(s.message_end_time, t_max);
  return out;
}

Parsed validateFile(const std::string& path) {
  try {
    return validate(mcap_test::readFile(path));
  } catch (const mcap_test::ParseError& e) {
    ADD_FAILURE() << path << ": " << e.what();
  }
  return {};
}

// The failure messages validate() reports for f, intercepted (they do not fail this test).
std::vector<std::string> failuresOf(const Bytes& f) {
  ::testing::TestPartResultArray results;
  {
    ::testing::ScopedFakeTestPartResultReporter reporter(
        ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &results);
    try {
      validate(f);
    } catch (const mcap_test::ParseError& e) {
      ADD_FAILURE() << "ParseError: " << e.what();
    }
  }
  std::vector<std::string> out;
  for (int i = 0; i < results.size(); ++i) out.push_back(results.GetTestPartResult(i).message());
  return out;
}

bool mentions(const std::vector<std::string>& failures, const std::string& what) {
  return std::any_of(failures.begin(), failures.end(),
                     [&](const std::string& m) { return m.find(what) != std::string::npos; });
}

TEST(McapValidator, CatchesCorruptedOffsetsAndCrcs) {
  // GIVEN a valid uncompressed file with two chunks
  const std::string path = testPath("to_corrupt.mcap");
  WriterOptions o;
  o.compression = Compression::kNone;
  o.chunk_size_bytes = 256;
  Writer w;
  ASSERT_EQ(w.open(path, o), std::nullopt);
  const std::uint16_t c = w.addChannel(0, "/a", "cdr", kRos2Metadata);
  const Bytes payload(200, 0x42);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(w.writeNext(c, i, i, payload.data(), payload.size()));
  ASSERT_EQ(w.close(), std::nullopt);
  const Bytes good = mcap_test::readFile(path);
  ASSERT_TRUE(failuresOf(good).empty());
  const std::vector<Record> records = mcap_test::walk(good.data(), 8, good.size() - 8);
  auto first = [&](std::uint8_t op) {
    return *std::find_if(records.begin(), records.end(),
                         [&](const Record& r) { return r.op == op; });
  };
  // WHEN one byte of a payload, a chunk index, a message index or the footer changes
  Bytes f = good;
  const auto payload_at = std::search(f.begin(), f.end(), payload.begin(), payload.end());
  ++*payload_at;
  // THEN the validator reports it
  EXPECT_TRUE(mentions(failuresOf(f), "uncompressed_crc"));
  EXPECT_TRUE(mentions(failuresOf(f), "data_section_crc"));
  f = good;
  ++f[first(0x08).offset + 9 + 16];  // chunk_start_offset
  EXPECT_TRUE(mentions(failuresOf(f), "chunk_start_offset"));
  f = good;
  ++f[first(0x07).offset + 9 + 2 + 4 + 8];  // offset of the first index entry
  EXPECT_TRUE(mentions(failuresOf(f), "is not a message"));
  f = good;
  ++f[records.back().offset + 9];  // footer summary_start
  EXPECT_TRUE(mentions(failuresOf(f), "summary_start"));
  f = good;
  ++f[first(0x0E).offset + 9 + 1 + 8];  // a summary group's length
  EXPECT_TRUE(mentions(failuresOf(f), "group_length"));
}

TEST(Crc32, MatchesTheCheckValueAndZlib) {
  // GIVEN the standard check string and random buffers
  const std::string check = "123456789";
  EXPECT_EQ(crc32(check.data(), check.size()), 0xCBF43926u);
  EXPECT_EQ(crc32(nullptr, 0), 0u);
  std::mt19937 rng(7);
  for (std::size_t n : {1u, 3u, 255u, 4096u, 100000u}) {
    Bytes b(n);
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    // THEN the one-shot and the piecewise CRC equal zlib's
    const std::uint32_t z = mcap_test::zlibCrc(b.data(), b.size());
    EXPECT_EQ(crc32(b.data(), b.size()), z) << n;
    Crc32 piecewise;
    piecewise.update(b.data(), n / 3);
    piecewise.update(b.data() + n / 3, n - n / 3);
    EXPECT_EQ(piecewise.value(), z) << n;
  }
}

TEST(McapWriter, EmptyFileHasTheSpecLayoutByteForByte) {
  // GIVEN a writer opened and closed with nothing written
  const std::string path = testPath("empty.mcap");
  {
    Writer w;
    ASSERT_EQ(w.open(path, {}), std::nullopt);
    ASSERT_EQ(w.close(), std::nullopt);
  }
  const Bytes f = mcap_test::readFile(path);
  // THEN magic, Header(profile "ros2", library "trustfly"), DataEnd, Statistics, one Summary
  // Offset, Footer, magic: 8 + 29 + 13 + 55 + 26 + 29 + 8 bytes
  ASSERT_EQ(f.size(), 168u);
  // clang-format off
  const Bytes head = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n',  // magic
                      0x01, 20, 0, 0, 0, 0, 0, 0, 0,              // Header, length 20
                      4, 0, 0, 0, 'r', 'o', 's', '2',             // profile
                      8, 0, 0, 0, 't', 'r', 'u', 's', 't', 'f', 'l', 'y'};
  // clang-format on
  EXPECT_TRUE(std::equal(head.begin(), head.end(), f.begin()));
  EXPECT_EQ(f[37], 0x0F);                                     // DataEnd
  EXPECT_EQ(le(f, 38, 8), 4u);                                // its length
  EXPECT_EQ(le(f, 46, 4), mcap_test::zlibCrc(f.data(), 37));  // CRC of magic + Header
  EXPECT_EQ(f[50], 0x0B);                                     // Statistics
  EXPECT_EQ(le(f, 51, 8), 46u);
  EXPECT_EQ(f[105], 0x0E);  // Summary Offset of the Statistics group
  EXPECT_EQ(le(f, 106, 8), 17u);
  EXPECT_EQ(f[114], 0x0B);
  EXPECT_EQ(le(f, 115, 8), 50u);  // group_start
  EXPECT_EQ(le(f, 123, 8), 55u);  // group_length
  EXPECT_EQ(f[131], 0x02);        // Footer
  EXPECT_EQ(le(f, 132, 8), 20u);
  EXPECT_EQ(le(f, 140, 8), 50u);   // summary_start
  EXPECT_EQ(le(f, 148, 8), 105u);  // summary_offset_start
  EXPECT_EQ(le(f, 156, 4), mcap_test::zlibCrc(f.data() + 50, 156 - 50));
  // AND the independent reader accepts it with zero counts
  const Parsed p = validateFile(path);
  EXPECT_EQ(p.header.profile, "ros2");
  EXPECT_EQ(p.header.library, "trustfly");
  EXPECT_EQ(p.statistics.message_count, 0u);
  EXPECT_EQ(p.statistics.chunk_count, 0u);
  EXPECT_TRUE(p.statistics.channel_message_counts.empty());
}

TEST(McapWriter, SchemaChannelAndMessageRecordsHaveTheSpecBytes) {
  // GIVEN an uncompressed writer with one schema, one channel and one 3-byte message
  const std::string path = testPath("records.mcap");
  WriterOptions o;
  o.compression = Compression::kNone;
  Writer w;
  ASSERT_EQ(w.open(path, o), std::nullopt);
  const std::uint16_t schema =
      w.addSchema("std_msgs/msg/String", kSchemaEncodingRos2Msg, "string data\n");
  ASSERT_EQ(schema, 1);
  const std::uint16_t channel =
      w.addChannel(schema, "/chatter", kMessageEncodingCdr, {{kOfferedQosProfilesKey, "q"}});
  ASSERT_EQ(channel, 1);
  const std::uint8_t payload[3] = {0xAA, 0xBB, 0xCC};
  ASSERT_TRUE(w.write(channel, 0x01020304u, 0x1112131415161718ull, 0x2122232425262728ull, payload,
                      sizeof payload));
  ASSERT_EQ(w.close(), std::nullopt);

  const Parsed p = validateFile(path);
  ASSERT_EQ(p.uncompressed_chunks.size(), 1u);
  EXPECT_EQ(p.chunks[0].compression, "");
  const Bytes& c = p.uncompressed_chunks[0];
  // THEN the chunk holds Schema, Channel, Message in that order, laid out as the spec says
  // clang-format off
  const Bytes schema_bytes = {0x03, 2 + 4 + 19 + 4 + 7 + 4 + 12, 0, 0, 0, 0, 0, 0, 0,  //
                              1, 0,                                                       // id
                              19, 0, 0, 0, 's', 't', 'd', '_', 'm', 's', 'g', 's', '/', 'm',
                              's', 'g', '/', 'S', 't', 'r', 'i', 'n', 'g',                //
                              7, 0, 0, 0, 'r', 'o', 's', '2', 'm', 's', 'g',              //
                              12, 0, 0, 0, 's', 't', 'r', 'i', 'n', 'g', ' ', 'd', 'a', 't',
                              'a', '\n'};
  // clang-format on
  ASSERT_GE(c.size(), schema_bytes.size());
  EXPECT_TRUE(std::equal(schema_bytes.begin(), schema_bytes.end(), c.begin()));
  const std::size_t ch = schema_bytes.size();
  const std::string qos_key = kOfferedQosProfilesKey;  // 20 bytes
  const std::uint64_t channel_len = 2 + 2 + (4 + 8) + (4 + 3) + 4 + (4 + 20) + (4 + 1);
  EXPECT_EQ(c.at(ch), 0x04);
  EXPECT_EQ(le(c, ch + 1, 8), channel_len);
  EXPECT_EQ(le(c, ch + 9, 2), 1u);                // id
  EXPECT_EQ(le(c, ch + 11, 2), 1u);               // schema_id
  EXPECT_EQ(le(c, ch + 13, 4), 8u);               // "/chatter"
  EXPECT_EQ(le(c, ch + 25, 4), 3u);               // "cdr"
  EXPECT_EQ(le(c, ch + 32, 4), 4u + 20 + 4 + 1);  // metadata map byte length
  const std::size_t m = ch + 9 + channel_len;
  // clang-format off
  const Bytes message_bytes = {0x05, 25, 0, 0, 0, 0, 0, 0, 0,           // Message, 22 + 3
                               1, 0,                                    // channel_id
                               0x04, 0x03, 0x02, 0x01,                  // sequence
                               0x18, 0x17, 0x16, 0x15, 0x14, 0x13, 0x12, 0x11,  // log_time
                               0x28, 0x27, 0x26, 0x25, 0x24, 0x23, 0x22, 0x21,  // publish_time
                               0xAA, 0xBB, 0xCC};
  // clang-format on
  ASSERT_EQ(c.size(), m + message_bytes.size());
  EXPECT_TRUE(std::equal(message_bytes.begin(), message_bytes.end(), c.begin() + m));
  // AND the parsed content matches
  ASSERT_EQ(p.messages.size(), 1u);
  EXPECT_EQ(p.channels.at(1).metadata.at(qos_key), "q");
  EXPECT_EQ(p.schemas.at(1).encoding, "ros2msg");
}

struct Sent {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time, publish_time;
  Bytes data;
};

class McapRoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(McapRoundTrip, EveryMessageIndexAndCountReadsBack) {
  // GIVEN two schemas, three channels and 600 messages of 0..300 bytes in 4 KiB chunks
  const Compression compression = GetParam();
  const std::string path =
      testPath(std::string("roundtrip_") + compressionName(compression) + ".mcap");
  WriterOptions o;
  o.compression = compression;
  o.chunk_size_bytes = 4096;
  Writer w;
  ASSERT_EQ(w.open(path, o), std::nullopt);
  const std::uint16_t twist = w.addSchema("geometry_msgs/msg/Twist", "ros2msg", kTwistMsg);
  const std::uint16_t str = w.addSchema("std_msgs/msg/String", "ros2msg", "string data\n");
  std::vector<std::uint16_t> ch = {w.addChannel(twist, "/cmd_vel", "cdr", kRos2Metadata),
                                   w.addChannel(str, "/chatter", "cdr", kRos2Metadata),
                                   w.addChannel(twist, "/trustfly/cmd", "cdr", kRos2Metadata)};
  ASSERT_EQ(ch, (std::vector<std::uint16_t>{1, 2, 3}));
  std::mt19937 rng(42);
  std::vector<Sent> sent;
  std::vector<std::uint32_t> seq(4, 0);
  for (int i = 0; i < 600; ++i) {
    Sent s;
    s.channel = ch[rng() % 3];
    s.sequence = ++seq[s.channel];
    s.log_time = 1'700'000'000'000'000'000ull + 1'000'000ull * i + rng() % 3'000'000;  // jitter
    s.publish_time = s.log_time - 5000;
    s.data.resize(rng() % 301);
    for (auto& b : s.data) b = static_cast<std::uint8_t>(rng() % 7);  // compressible
    ASSERT_TRUE(
        w.write(s.channel, s.sequence, s.log_time, s.publish_time, s.data.data(), s.data.size()))
        << w.error();
    sent.push_back(std::move(s));
  }
  ASSERT_EQ(w.close(), std::nullopt);

  // THEN the file validates, and its messages are the ones sent, in order
  const Parsed p = validateFile(path);
  ASSERT_EQ(p.messages.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(p.messages[i].channel_id, sent[i].channel) << i;
    EXPECT_EQ(p.messages[i].sequence, sent[i].sequence) << i;
    EXPECT_EQ(p.messages[i].log_time, sent[i].log_time) << i;
    EXPECT_EQ(p.messages[i].publish_time, sent[i].publish_time) << i;
    EXPECT_EQ(p.messages[i].data, sent[i].data) << i;
  }
  EXPECT_GT(p.chunks.size(), 10u);
  for (const auto& c : p.chunks) {
    EXPECT_EQ(c.compression, compressionName(compression));
    if (compression != Compression::kNone) {
      EXPECT_LT(c.records.size(), c.uncompressed_size) << "compressible data got smaller";
    }
  }
  EXPECT_EQ(p.summary_opcodes, (std::vector<std::uint8_t>{0x03, 0x04, 0x08, 0x0B}));
  EXPECT_EQ(p.schemas.at(twist).name, "geometry_msgs/msg/Twist");
  EXPECT_EQ(p.schemas.at(twist).data, kTwistMsg);
  EXPECT_EQ(p.channels.at(3).topic, "/trustfly/cmd");
  EXPECT_EQ(p.channels.at(3).metadata, kRos2Metadata);
  EXPECT_EQ(p.statistics.channel_message_counts.at(2), seq[2]);
  // AND the writer's own statistics agree
  const WriterStats st = w.stats();
  EXPECT_EQ(st.message_count, 600u);
  EXPECT_EQ(st.chunk_count, p.chunks.size());
  EXPECT_EQ(st.message_start_time_ns, p.statistics.message_start_time);
  EXPECT_EQ(st.message_end_time_ns, p.statistics.message_end_time);
  EXPECT_EQ(st.file_bytes, std::filesystem::file_size(path));
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapRoundTrip,
                         ::testing::Values(Compression::kNone, Compression::kZstd,
                                           Compression::kLz4),
                         [](const ::testing::TestParamInfo<Compression>& param_info) {
                           const std::string n = compressionName(param_info.param);
                           return n.empty() ? std::string("none") : n;
                         });

TEST(McapWriter, ChunksCloseAtTheTargetSize) {
  // GIVEN 1000-byte chunks and 100-byte messages (131-byte records)
  const std::string path = testPath("chunking.mcap");
  WriterOptions o;
  o.chunk_size_bytes = 1000;
  Writer w;
  ASSERT_EQ(w.open(path, o), std::nullopt);
  const std::uint16_t c = w.addChannel(0, "/raw", "cdr", kRos2Metadata);
  const Bytes payload(100, 0x5A);
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(w.writeNext(c, i, i, payload.data(), payload.size()));
  // WHEN the last big message exceeds the target on its own
  const Bytes big(5000, 0x11);
  ASSERT_TRUE(w.writeNext(c, 50, 50, big.data(), big.size()));
  ASSERT_EQ(w.close(), std::nullopt);
  // THEN every chunk but the last is the first size >= 1000 (less than one record over)
  const Parsed p = validateFile(path);
  ASSERT_GE(p.chunks.size(), 6u);
  for (std::size_t i = 0; i + 1 < p.chunks.size(); ++i) {
    EXPECT_GE(p.chunks[i].uncompressed_size, 1000u) << i;
    EXPECT_LT(p.chunks[i].uncompressed_size, 1000u + 131u) << i;
  }
  EXPECT_GE(p.chunks.back().uncompressed_size, 5000u);
  // AND writeNext numbered the channel 1, 2, 3, ...
  ASSERT_EQ(p.messages.size(), 51u);
  for (std::size_t i = 0; i < p.messages.size(); ++i) EXPECT_EQ(p.messages[i].sequence, i + 1);
}

TEST(McapWriter, OutOfOrderLogTimesAreIndexedInOrderAndBoundTheStatistics) {
  const std::string path = testPath("out_of_order.mcap");
  Writer w;
  ASSERT_EQ(w.open(path, {}), std::nullopt);
  const std::uint16_t c = w.addChannel(0, "/a", "cdr", kRos2Metadata);
  // GIVEN log times 30, 10, 20 written in that order
  for (std::uint64_t t : {30u, 10u, 20u}) ASSERT_TRUE(w.writeNext(c, t, t, "x", 1));
  ASSERT_EQ(w.close(), std::nullopt);
  // THEN the index is sorted (validate() checks it) and start/end are 10 and 30
  const Parsed p = validateFile(path);
  EXPECT_EQ(p.statistics.message_start_time, 10u);
  EXPECT_EQ(p.statistics.message_end_time, 30u);
  ASSERT_EQ(p.chunks.size(), 1u);
  EXPECT_EQ(p.chunks[0].message_start_time, 10u);
  EXPECT_EQ(p.chunks[0].message_end_time, 30u);
}

TEST(McapWriter, UnwritablePathIsAClearErrorAndNothingThrows) {
  Writer w;
  // GIVEN a path in a folder that does not exist, and a folder as the path
  const auto missing = w.open("/nonexistent-trustfly-dir/x.mcap", {});
  ASSERT_TRUE(missing.has_value());
  EXPECT_NE(missing->find("/nonexistent-trustfly-dir/x.mcap"), std::string::npos) << *missing;
  EXPECT_NE(missing->find("No such file"), std::string::npos) << *missing;
  const auto dir = w.open(std::filesystem::temp_directory_path().string(), {});
  ASSERT_TRUE(dir.has_value());
  // THEN the writer stays closed and refuses everything without throwing
  EXPECT_FALSE(w.isOpen());
  EXPECT_EQ(w.addSchema("a/msg/B", "ros2msg", ""), 0);
  EXPECT_EQ(w.addChannel(0, "/t", "cdr", kRos2Metadata), 0);
  EXPECT_FALSE(w.write(1, 1, 1, 1, "x", 1));
  EXPECT_NE(w.error().find("not open"), std::string::npos);
  EXPECT_EQ(w.close(), std::nullopt);
}

TEST(McapWriter, BadOptionsAreRefusedAtOpen) {
  Writer w;
  WriterOptions o;
  o.chunk_size_bytes = 0;
  EXPECT_TRUE(w.open(testPath("bad.mcap"), o).has_value());
  o = WriterOptions{};
  o.compression_level = 99;
  EXPECT_TRUE(w.open(testPath("bad.mcap"), o).has_value());
  o.compression = Compression::kLz4;
  o.compression_level = 13;
  EXPECT_TRUE(w.open(testPath("bad.mcap"), o).has_value());
  EXPECT_FALSE(w.isOpen());
}

TEST(McapWriter, RefusedCallsLeaveTheFileValid) {
  const std::string path = testPath("refused.mcap");
  Writer w;
  ASSERT_EQ(w.open(path, {}), std::nullopt);
  // GIVEN every kind of refused call
  EXPECT_TRUE(w.open(path, {}).has_value()) << "second open";
  EXPECT_EQ(w.addSchema("", "ros2msg", ""), 0);
  EXPECT_EQ(w.addChannel(7, "/t", "cdr", kRos2Metadata), 0);
  EXPECT_NE(w.error().find("unknown schema id 7"), std::string::npos) << w.error();
  EXPECT_EQ(w.addChannel(0, "/t", "cdr", {}), 0);
  EXPECT_NE(w.error().find("offered_qos_profiles"), std::string::npos) << w.error();
  EXPECT_EQ(w.addChannel(0, "", "cdr", kRos2Metadata), 0);
  EXPECT_EQ(w.addChannel(0, "/t", "", kRos2Metadata), 0);
  EXPECT_FALSE(w.write(0, 1, 1, 1, "x", 1));
  EXPECT_FALSE(w.write(5, 1, 1, 1, "x", 1));
  EXPECT_NE(w.error().find("unknown channel id 5"), std::string::npos) << w.error();
  EXPECT_FALSE(w.writeNext(5, 1, 1, "x", 1));
  // AND identical registrations return the same ids
  const std::uint16_t s = w.addSchema("a/msg/B", "ros2msg", "int32 x\n");
  EXPECT_EQ(w.addSchema("a/msg/B", "ros2msg", "int32 x\n"), s);
  EXPECT_NE(w.addSchema("a/msg/B", "ros2msg", "int64 x\n"), s);
  const std::uint16_t c = w.addChannel(s, "/t", "cdr", kRos2Metadata);
  EXPECT_EQ(w.addChannel(s, "/t", "cdr", kRos2Metadata), c);
  EXPECT_TRUE(w.write(c, 1, 5, 5, nullptr, 0)) << "empty payload";
  ASSERT_EQ(w.close(), std::nullopt);
  // THEN the file holds only what was accepted
  const Parsed p = validateFile(path);
  EXPECT_EQ(p.schemas.size(), 2u);
  EXPECT_EQ(p.channels.size(), 1u);
  ASSERT_EQ(p.messages.size(), 1u);
  EXPECT_TRUE(p.messages[0].data.empty());
}

TEST(McapWriter, OtherProfilesNeedNoQosKey) {
  const std::string path = testPath("profile.mcap");
  WriterOptions o;
  o.profile = "";
  o.library = "test";
  Writer w;
  ASSERT_EQ(w.open(path, o), std::nullopt);
  EXPECT_EQ(w.addChannel(0, "/json", "json", {}), 1);
  ASSERT_TRUE(w.writeNext(1, 1, 1, "{}", 2));
  ASSERT_EQ(w.close(), std::nullopt);
  const Parsed p = validateFile(path);
  EXPECT_EQ(p.header.profile, "");
  EXPECT_EQ(p.header.library, "test");
}

TEST(McapWriter, ChannelsWithoutMessagesStillReachTheFile) {
  // GIVEN a channel registered after the last chunk was written, and never written to
  const std::string path = testPath("late_channel.mcap");
  WriterOptions o;
  o.chunk_size_bytes = 64;
  Writer w;
  ASSERT_EQ(w.open(path, o), std::nullopt);
  const std::uint16_t a = w.addChannel(0, "/a", "cdr", kRos2Metadata);
  const Bytes payload(100, 1);
  ASSERT_TRUE(w.writeNext(a, 1, 1, payload.data(), payload.size()));  // flushes a chunk
  w.addChannel(0, "/b", "cdr", kRos2Metadata);
  ASSERT_EQ(w.close(), std::nullopt);
  // THEN a second chunk without messages carries it, with zero times and no indexes
  const Parsed p = validateFile(path);
  ASSERT_EQ(p.chunks.size(), 2u);
  EXPECT_EQ(p.chunks[1].message_start_time, 0u);
  EXPECT_EQ(p.chunks[1].message_end_time, 0u);
  EXPECT_EQ(p.channels.size(), 2u);
  EXPECT_EQ(p.statistics.channel_message_counts.at(2), 0u);
}

TEST(McapWriter, ConcurrentWritersFromFourThreads) {
  // GIVEN four threads, each writing 2000 messages on a channel of its own, as DDS listeners do
  const std::string path = testPath("threads.mcap");
  WriterOptions o;
  o.chunk_size_bytes = 16 * 1024;
  Writer w;
  ASSERT_EQ(w.open(path, o), std::nullopt);
  std::vector<std::uint16_t> channels;
  for (int t = 0; t < 4; ++t) {
    channels.push_back(w.addChannel(0, "/t" + std::to_string(t), "cdr", kRos2Metadata));
  }
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 2000; ++i) {
        const std::uint64_t stamp = 1000u * i + t;
        const std::uint32_t value = static_cast<std::uint32_t>(i);
        if (!w.writeNext(channels[t], stamp, stamp, &value, sizeof value)) ++failures;
        if (i % 500 == 0) (void)w.stats();
      }
    });
  }
  for (auto& th : threads) th.join();
  ASSERT_EQ(w.close(), std::nullopt);
  EXPECT_EQ(failures.load(), 0);
  // THEN all 8000 are there, and each channel's sequences are 1..2000 in write order
  const Parsed p = validateFile(path);
  ASSERT_EQ(p.messages.size(), 8000u);
  std::map<std::uint16_t, std::uint32_t> last;
  for (const auto& m : p.messages) {
    EXPECT_EQ(m.sequence, last[m.channel_id] + 1);
    last[m.channel_id] = m.sequence;
    std::uint32_t value = 0;
    ASSERT_EQ(m.data.size(), sizeof value);
    std::memcpy(&value, m.data.data(), sizeof value);
    EXPECT_EQ(value + 1, m.sequence);
  }
  for (std::uint16_t c : channels) EXPECT_EQ(p.statistics.channel_message_counts.at(c), 2000u);
}

TEST(McapWriter, DestructorClosesTheFile) {
  const std::string path = testPath("destructor.mcap");
  {
    Writer w;
    ASSERT_EQ(w.open(path, {}), std::nullopt);
    const std::uint16_t c = w.addChannel(0, "/a", "cdr", kRos2Metadata);
    ASSERT_TRUE(w.writeNext(c, 1, 1, "abc", 3));
  }
  const Parsed p = validateFile(path);
  EXPECT_EQ(p.messages.size(), 1u);
}

TEST(McapWriter, ReopeningStartsAFreshFile) {
  const std::string first = testPath("first.mcap");
  const std::string second = testPath("second.mcap");
  Writer w;
  ASSERT_EQ(w.open(first, {}), std::nullopt);
  w.writeNext(w.addChannel(0, "/a", "cdr", kRos2Metadata), 1, 1, "a", 1);
  ASSERT_EQ(w.close(), std::nullopt);
  EXPECT_EQ(w.channels().size(), 1u) << "kept after close";
  ASSERT_EQ(w.open(second, {}), std::nullopt);
  EXPECT_TRUE(w.channels().empty());
  EXPECT_EQ(w.stats().message_count, 0u);
  ASSERT_EQ(w.close(), std::nullopt);
  EXPECT_EQ(validateFile(first).messages.size(), 1u);
  EXPECT_EQ(validateFile(second).messages.size(), 0u);
}

}  // namespace
}  // namespace trustfly::mcap
